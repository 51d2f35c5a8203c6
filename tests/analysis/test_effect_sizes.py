"""Effect sizes APA style: d_z with its noncentral-t CI, the bootstrap CI of eta squared, odds
ratios with profile CIs, the omnibus LRT of an ordinal model, APA p values, and the listing of
every post hoc comparison."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from analysis.anova import rm_anova_matrix
from analysis.effect_sizes import CHUNK, dz_ci, ges_bootstrap_ci
from analysis.ordinal import fit_report
from analysis.pipeline import run_analysis
from analysis.posthoc import pairwise_paired_t
from analysis.simulate import simulate_study
from analysis.tables import apa_p, fmt_p
from tests.analysis.test_ordinal import WINE

SLEEP1 = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0]
SLEEP2 = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4]


def test_dz_and_its_ci_equal_r_noncentral_t():
    """d_z of R's sleep data and its 95 % CI by inverting the noncentral t (the method of
    MBESS::ci.sm and effectsize::cohens_d(paired = TRUE), neither installed: R's pt instead)."""
    df = pd.DataFrame({"participant": list(range(10)) * 2, "drug": ["d1"] * 10 + ["d2"] * 10,
                       "extra": SLEEP1 + SLEEP2})
    (res,) = pairwise_paired_t(df, "extra", "drug", levels=("d1", "d2"))
    # R: d <- sleep$extra[1:10] - sleep$extra[11:20]; n <- 10; t <- mean(d) / sd(d) * sqrt(n)
    #    uniroot(function(ncp) pt(t, n - 1, ncp) - 0.975, c(-50, 50), tol = 1e-12)$root / sqrt(n)
    #    uniroot(function(ncp) pt(t, n - 1, ncp) - 0.025, c(-50, 50), tol = 1e-12)$root / sqrt(n)
    assert_allclose(res["d_z"], -1.28455756259, rtol=1e-10)
    assert_allclose([res["d_z_conf_low"], res["d_z_conf_high"]], [-2.11801651398, -0.41462775638],
                    rtol=1e-7)
    # the mean difference keeps t.test's CI
    assert_allclose([res["conf_low"], res["conf_high"]], [-2.4598858, -0.7001142], atol=5e-8)


def test_dz_ci_is_none_without_a_finite_t():
    """No interval from an infinite t or a single pair."""
    assert dz_ci(np.inf, 10) == (None, None)
    assert dz_ci(2.0, 1) == (None, None)


def test_ges_bootstrap_is_the_percentile_of_resampled_anovas():
    """The eta squared CI is the 2.5 % and 97.5 % quantiles (type 7) of the eta squared of
    rm_anova_matrix on participant resamples drawn from default_rng(seed), reproducible from
    the seed, and it covers the point estimate."""
    rng = np.random.default_rng(3)
    x = rng.normal(size=(15, 3)) + np.array([0.0, 0.4, 0.8]) + rng.normal(size=(15, 1))
    ci = ges_bootstrap_ci(x, draws=300, seed=7)
    ref_rng, ges = np.random.default_rng(7), []
    for start in range(0, 300, CHUNK):
        for idx in ref_rng.integers(0, 15, size=(min(CHUNK, 300 - start), 15)):
            ges.append(rm_anova_matrix(x[idx])["ges"])
    assert_allclose([ci["conf_low"], ci["conf_high"]], np.quantile(ges, [0.025, 0.975]), rtol=1e-12)
    assert ci == ges_bootstrap_ci(x, draws=300, seed=7)
    assert ci != ges_bootstrap_ci(x, draws=300, seed=8)
    assert ci["conf_low"] < rm_anova_matrix(x)["ges"] < ci["conf_high"]
    with pytest.raises(ValueError, match="at least 1"):
        ges_bootstrap_ci(x, draws=0)


@pytest.fixture(scope="module")
def wine() -> pd.DataFrame:
    rows = [{"temp": t, "contact": c, "rating": r + 1}
            for (t, c), counts in WINE.items() for r, k in enumerate(counts) for _ in range(k)]
    return pd.DataFrame(rows)


def test_odds_ratio_and_profile_ci_equal_r(wine):
    """The odds ratio of temp and its profile CI are exp of clm's coefficient and confint (R
    interpolates its profile by spline: the limits agree within 1e-4 on the log-odds scale, as
    test_ordinal's, hence 1e-4 relative on the odds ratio)."""
    rep = fit_report(wine, "rating", "temp")
    (c,) = rep["coefficients"]
    # R: m <- clm(rating ~ temp, data = wine); exp(coef(m)["tempwarm"]); exp(confint(m))
    assert_allclose(c["odds_ratio"], 9.84345872632, rtol=1e-8)
    assert_allclose([c["or_conf_low"], c["or_conf_high"]], [3.74787878519, 28.3743962651], rtol=1e-4)
    assert_allclose(np.log([c["or_conf_low"], c["or_conf_high"]]), [c["conf_low"], c["conf_high"]], rtol=1e-12)


def test_omnibus_lrt_equals_r(wine):
    """The omnibus test of an ordinal model is R's anova(clm(y ~ 1), clm(y ~ x))."""
    om = fit_report(wine, "rating", "temp")["omnibus"]
    # R: anova(clm(rating ~ 1, data = wine), clm(rating ~ temp, data = wine)); logLik(m0)
    assert_allclose(om["loglik_null"], -103.7190762037, rtol=1e-10)
    assert_allclose(om["lrt"], 2 * (-92.0134255224 + 103.7190762037), rtol=1e-8)
    assert om["df"] == 1 and om["p"] < 1.4e-6 and om["significant"]


def test_apa_p_values():
    """p values APA style: no leading zero, "< .001" below, "> .999" above, never 0 or 1."""
    assert [fmt_p(p) for p in (0.0391, 0.0004, 0.05, 0.99996, None)] == [".039", "< .001", ".050",
                                                                        "> .999", "—"]
    assert apa_p(0.0391) == "p = .039" and apa_p(1e-9) == "p < .001"


def test_every_posthoc_pair_is_listed_with_its_omnibus_flag():
    """results.json's posthoc_comparisons has the three pairs of each of the six ANOVAs (run
    by the paper's rule or not) and every Tukey contrast of every ordinal model, each flagged by
    whether its omnibus test was significant, and whether the report shows it."""
    res = run_analysis(simulate_study(10, seed=2), ci="wald", boot_draws=50)
    listing = res["posthoc_comparisons"]
    vad = [c for c in listing if c["family"] == "vad"]
    assert len(vad) == 18
    for c in vad:
        a = res["vad"]["analyses"][c["analysis"]]
        assert c["omnibus_significant"] == a["anova"]["significant"]
        assert c["reported"] == a["posthoc_run"]
    assert {c["reported"] for c in vad} == {True, False}      # this seed has both kinds
    likert = [c for c in listing if c["family"] == "likert"]
    assert len(likert) == 4 * 3
    m = res["likert"]["attention"]["v_cond"]
    assert all(c["omnibus_significant"] == m["omnibus"]["significant"]
               for c in likert if c["analysis"] == m["formula"])
    assert len([c for c in listing if c["family"] == "godspeed"]) == 2 * (6 + 1 + 1)


def test_hypothesis_statements_write_p_apa_style():
    """The H1-H3 statements (running text) write p APA style: no leading zero, no stars."""
    import re
    res = run_analysis(simulate_study(20, seed=5), ci="wald", boot_draws=20)
    text = " ".join(res["hypotheses"][h]["statement"] for h in ("H1", "H2", "H3"))
    assert re.search(r"adjusted p (=|<|>) \.\d{3}", text)
    assert not re.search(r"p (=|<) 0\.", text) and "*" not in text
