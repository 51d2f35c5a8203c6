"""The repeated-measures ANOVA of analysis.anova against rstatix/car (via pingouin's pinned R
values) and pingouin."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pingouin as pg
import pytest
from numpy.testing import assert_allclose

from analysis.anova import rm_anova, rm_anova_matrix

LEVELS = ("Before", "1 week", "2 week", "3 week")


@pytest.fixture(scope="module")
def rm_wide() -> pd.DataFrame:
    """pingouin's rm_anova example data: 12 subjects, 4 times, 3 subjects with a missing value."""
    data = pg.read_dataset("rm_anova_wide")
    return data.assign(subject=[f"s{i}" for i in range(len(data))])


@pytest.fixture(scope="module")
def rm_long(rm_wide) -> pd.DataFrame:
    return rm_wide.melt(id_vars="subject", var_name="time", value_name="score").dropna()


def test_rm_anova_equals_r(rm_long):
    """F, generalised eta squared, GG epsilon, Mauchly's W and p, and the GG-corrected p equal
    R's for the complete cases (9 subjects)."""
    res = rm_anova(rm_long, "score", "time", "subject", levels=LEVELS)
    # R: anova_test(df, dv = score, wid = subject, within = time) (car::Anova underneath)
    assert (res["df1"], res["df2"], res["n"]) == (3, 24, 9)
    assert_allclose(res["F"], 5.200652, rtol=1e-6)
    assert_allclose(res["ges"], 0.346392, rtol=2e-6)
    assert_allclose(res["gg_epsilon"], 0.694329, rtol=2e-6)
    # R: mauchly.test / the "Mauchly's Test for Sphericity" table
    assert_allclose(res["W"], 0.3067837, rtol=1e-6)
    assert_allclose(res["mauchly_p"], 0.1633649, rtol=1e-6)
    # R: get_anova_table(res, correction = "GG")
    assert_allclose(res["gg_p"], 0.0166993, rtol=1e-5)
    assert_allclose(res["gg_df1"], 3 * 0.694329, rtol=2e-6)
    # sphericity not violated: "auto" reports the uncorrected test
    assert not res["sphericity_violated"] and res["correction"] == "none"
    assert res["p_used"] == res["p"]


def test_incomplete_subjects_are_named(rm_long):
    """Subjects missing a level are dropped from the ANOVA and named with the reason."""
    res = rm_anova(rm_long, "score", "time", "subject", levels=LEVELS)
    dropped = {d["participant"]: d["reason"] for d in res["dropped"]}
    assert set(dropped) == {"s2", "s6", "s10"}
    assert "3 week" in dropped["s2"] and "complete cases" in dropped["s2"]


def test_matches_pingouin_on_random_data():
    """On random 3-level data, F, p, ges, epsilon and Mauchly equal pingouin.rm_anova."""
    rng = np.random.default_rng(7)
    x = rng.normal(size=(15, 3)) + rng.normal(size=(15, 1)) + [0, 0.4, 0.9]
    x[:, 2] += rng.normal(scale=1.5, size=15)
    res = rm_anova_matrix(x)
    df = pd.DataFrame(x, columns=["a", "b", "c"])
    ref = pg.rm_anova(df, correction=True)
    assert_allclose(res["F"], ref["F"].iloc[0], rtol=1e-10)
    assert_allclose(res["p"], ref["p_unc"].iloc[0], rtol=1e-10)
    assert_allclose(res["ges"], ref["ng2"].iloc[0], rtol=1e-10)
    assert_allclose(res["gg_epsilon"], ref["eps"].iloc[0], rtol=1e-10)
    assert_allclose(res["mauchly_p"], ref["p_spher"].iloc[0], rtol=1e-10)
    assert_allclose(res["gg_p"], ref["p_GG_corr"].iloc[0], rtol=1e-10)


def test_violated_sphericity_applies_greenhouse_geisser():
    """When Mauchly's p <= .05, get_anova_table(correction = "auto") reports GG df and p."""
    rng = np.random.default_rng(0)
    base = rng.normal(size=(20, 1))
    x = np.hstack([base + rng.normal(scale=0.1, size=(20, 1)),
                   base + rng.normal(scale=0.1, size=(20, 1)),
                   rng.normal(scale=2.0, size=(20, 1)) + 1.0])
    res = rm_anova_matrix(x)
    assert res["mauchly_p"] <= 0.05 and res["sphericity_violated"]
    assert res["correction"] == "GG"
    assert_allclose([res["df1_used"], res["df2_used"], res["p_used"]],
                    [2 * res["gg_epsilon"], 38 * res["gg_epsilon"], res["gg_p"]])
    assert res["gg_p"] > res["p"]


def test_two_levels_have_no_mauchly():
    """With two levels sphericity holds trivially: no Mauchly test, epsilon 1."""
    rng = np.random.default_rng(1)
    res = rm_anova_matrix(rng.normal(size=(10, 2)))
    assert res["W"] is None and res["mauchly_p"] is None
    assert_allclose(res["gg_epsilon"], 1.0)


def test_bad_input_is_a_clear_error(rm_long):
    """Too few complete participants, duplicated subject/level rows and a missing column are
    ValueErrors naming the problem."""
    with pytest.raises(ValueError, match="at least 3 complete participants"):
        rm_anova_matrix(np.ones((2, 3)))
    with pytest.raises(ValueError, match="more than one"):
        rm_anova(pd.concat([rm_long, rm_long.head(1)]), "score", "time", "subject")
    with pytest.raises(ValueError, match="no column 'rating'"):
        rm_anova(rm_long, "rating", "time", "subject")


def test_shapiro_and_qq_points_as_r():
    """Shapiro-Wilk per level is scipy's (R's algorithm) and untestable levels say why; QQ
    positions are R's ppoints: ppoints(5) = 0.1190476 0.3095238 0.5 0.6904762 0.8809524."""
    from scipy import stats

    from analysis.normality import qq_points, shapiro_by_level
    rng = np.random.default_rng(2)
    df = pd.DataFrame({"level": ["a"] * 12 + ["b"] * 2, "y": np.r_[rng.normal(size=12), 1, 2]})
    recs = {r["level"]: r for r in shapiro_by_level(df, "y", "level")}
    assert_allclose(recs["a"]["p"], stats.shapiro(df.y[:12]).pvalue, rtol=1e-12)
    assert recs["b"]["p"] is None and "fewer than 3" in recs["b"]["note"]
    theo, sample = qq_points(np.array([5.0, 1, 4, 2, 3]))
    # R: ppoints(5)
    assert_allclose(stats.norm.cdf(theo), [0.1190476, 0.3095238, 0.5, 0.6904762, 0.8809524], atol=5e-8)
    assert sample.tolist() == [1, 2, 3, 4, 5]
    # R: ppoints(20)[1] = (1 - 0.5) / 20
    assert_allclose(stats.norm.cdf(qq_points(np.arange(20.0))[0][0]), 0.025, rtol=1e-12)
