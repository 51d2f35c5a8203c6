"""Paired t-tests, Bonferroni-adjusted, paired by participant, and the paper's post hoc rule."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pingouin as pg
from numpy.testing import assert_allclose
from scipy import stats

from analysis.posthoc import pairwise_paired_t, posthoc_decision

# R's `sleep` data: extra hours of sleep of 10 patients under two drugs
SLEEP1 = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0]
SLEEP2 = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4]


def test_paired_t_equals_r_sleep():
    """R: t.test(sleep$extra[1:10], sleep$extra[11:20], paired = TRUE): t = -4.0621, df = 9,
    p = 0.002833, mean difference -1.58, 95 % CI -2.4598858 to -0.7001142."""
    df = pd.DataFrame({"participant": list(range(10)) * 2, "drug": ["d1"] * 10 + ["d2"] * 10,
                       "extra": SLEEP1 + SLEEP2})
    (res,) = pairwise_paired_t(df, "extra", "drug", levels=("d1", "d2"))
    assert_allclose(res["t"], -4.0621, atol=5e-5)
    assert res["df"] == 9
    assert_allclose(res["p"], 0.002833, atol=5e-7)
    assert_allclose(res["estimate"], -1.58, rtol=1e-12)
    assert_allclose([res["conf_low"], res["conf_high"]], [-2.4598858, -0.7001142], atol=5e-8)
    assert res["p_adj"] == res["p"]  # one pair: Bonferroni changes nothing


def test_pairs_by_participant_not_row_order():
    """Shuffling the rows (so each level lists participants in a different order) gives the
    same tests as the sorted data: pairing is by participant id."""
    rng = np.random.default_rng(5)
    n = 12
    base = rng.normal(size=n)
    df = pd.DataFrame({"participant": np.tile([f"p{i}" for i in range(n)], 3),
                       "level": np.repeat(["neg", "neu", "pos"], n),
                       "y": np.concatenate([base, base + 0.3 + rng.normal(0, .2, n),
                                            base + 0.6 + rng.normal(0, .2, n)])})
    levels = ("neg", "neu", "pos")
    sorted_res = pairwise_paired_t(df, "y", "level", levels=levels)
    shuffled = pairwise_paired_t(df.sample(frac=1, random_state=1), "y", "level", levels=levels)
    assert_allclose([r["t"] for r in shuffled], [r["t"] for r in sorted_res], rtol=1e-12)
    ref = stats.ttest_rel(df.y[df.level == "neg"], df.y[df.level == "neu"])
    assert_allclose(sorted_res[0]["t"], ref.statistic, rtol=1e-12)
    # Bonferroni over three pairs, as p.adjust(p, "bonferroni") and pingouin's "bonf"
    ph = pg.pairwise_tests(data=df, dv="y", within="level", subject="participant", padjust="bonf")
    assert_allclose([r["p_adj"] for r in sorted_res], ph["p_corr"], rtol=1e-10)
    assert all(r["p_adj"] == min(1.0, 3 * r["p"]) for r in sorted_res)


def test_posthoc_rule():
    """Post hoc tests run only for a significant ANOVA with normality not violated; otherwise
    the reason says which condition failed."""
    sig, nonsig = {"significant": True, "p_used": 0.001}, {"significant": False, "p_used": 0.38}
    normal = [{"level": "low", "normal": True}, {"level": "high", "normal": True}]
    skewed = [{"level": "low", "normal": True}, {"level": "medium", "normal": False}]
    assert posthoc_decision(sig, normal)[0] is True
    run, reason = posthoc_decision(nonsig, normal)
    assert not run and "not significant" in reason
    run, reason = posthoc_decision(sig, skewed)
    assert not run and "normality violated" in reason and "medium" in reason
