"""Boxplot outliers as rstatix::identify_outliers (R's quantile type 7)."""
from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.testing import assert_array_equal

from analysis.outliers import boxplot_flags, identify_outliers


def test_fences_use_r_quantile_type_7():
    """R: quantile(c(1, 2, 3, 4, 100), type = 7) gives Q1 = 2, Q3 = 4 (IQR 2): 100 lies
    beyond 4 + 3 * 2 = 10, so it is an outlier and extreme; nothing else is."""
    outlier, extreme = boxplot_flags(np.array([1, 2, 3, 4, 100.0]))
    assert_array_equal(outlier, [False, False, False, False, True])
    assert_array_equal(extreme, [False, False, False, False, True])


def test_outlier_but_not_extreme():
    """R: quantile(c(1:8, 13), type = 7) gives Q1 = 3, Q3 = 7 (IQR 4): the upper fences are
    13 and 19. 13 is not beyond 13 (strict, as rstatix); 14 is an outlier, not extreme."""
    x = np.array([1, 2, 3, 4, 5, 6, 7, 8, 13.0])
    assert tuple(np.quantile(x, [0.25, 0.75])) == (3.0, 7.0)
    outlier, extreme = boxplot_flags(x)
    assert not outlier.any() and not extreme.any()
    outlier, extreme = boxplot_flags(np.append(x[:-1], 14.0))
    assert_array_equal(outlier, [False] * 8 + [True])
    assert not extreme.any()


def test_identify_outliers_by_group_returns_flagged_rows():
    """Grouped, only each group's own outliers come back, with is_outlier and is_extreme."""
    df = pd.DataFrame({"g": ["a"] * 5 + ["b"] * 5,
                       "v": [1, 2, 3, 4, 100, 101, 102, 103, 104, 105.0]})
    out = identify_outliers(df, "v", by="g")
    assert out["v"].tolist() == [100.0]
    assert out["is_extreme"].tolist() == [True]
    # pooled, the spread of the two groups hides it: Q1 = 3.25, Q3 = 102.75
    assert identify_outliers(df, "v").empty
