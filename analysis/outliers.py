"""Outliers by the boxplot method, as ``rstatix::identify_outliers``.

rstatix: ``is.outlier`` when a value lies below Q1 - 1.5 IQR or above Q3 + 1.5 IQR,
``is.extreme`` beyond 3 IQR; Q1 and Q3 from R's ``quantile(type = 7)`` (numpy's default
"linear" method is the same definition).
"""
from __future__ import annotations

import numpy as np
import pandas as pd


def boxplot_flags(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(is_outlier, is_extreme)`` boolean arrays for ``values`` (NaN is never flagged). A 2-D
    array is taken column by column (one group per column)."""
    x = np.asarray(values, dtype=float)
    q1, q3 = np.nanquantile(x, [0.25, 0.75], axis=0, method="linear")  # R quantile type 7
    iqr = q3 - q1
    outlier = (x < q1 - 1.5 * iqr) | (x > q3 + 1.5 * iqr)
    extreme = (x < q1 - 3.0 * iqr) | (x > q3 + 3.0 * iqr)
    return outlier, extreme


def identify_outliers(df: pd.DataFrame, value: str, by: str | None = None) -> pd.DataFrame:
    """The rows of ``df`` that are outliers of ``value`` (within each level of ``by`` when
    given), with columns ``is_outlier`` and ``is_extreme`` added, as
    ``df %>% group_by(by) %>% identify_outliers(value)``."""
    if value not in df.columns:
        raise ValueError(f"identify_outliers: no column {value!r}")
    flagged = df.copy()
    flagged["is_outlier"] = False
    flagged["is_extreme"] = False
    groups = [(None, flagged.index)] if by is None else flagged.groupby(by, observed=True).groups.items()
    for _, index in groups:
        outlier, extreme = boxplot_flags(flagged.loc[index, value].to_numpy())
        flagged.loc[index, "is_outlier"] = outlier
        flagged.loc[index, "is_extreme"] = extreme
    return flagged[flagged["is_outlier"]]
