"""The mixed models on many seeded synthetic studies against lme4/lmerTest/emmeans and
ordinal::clmm (issue 22).

The reference studies and R numbers are described in ``tests/analysis/mixed_reference.py``; the R
calls are in ``tests/analysis/data/mixed_studies_reference.R``; the tolerances in
``tests/analysis/mixed_compare.py``. The suite checks a subset (the fits are cheap, the
simulations not); ``bench/mixed_vs_r.py`` checks every study, the 2,000-participant one included.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from analysis.clmm import clmm, clmm_report
from analysis.data import GROUPS
from analysis.lmm import BOUNDARY_PROBES, lmer, reml_deviance
from analysis.mixed import LEVELS
from tests.analysis.mixed_compare import compare_clmm, compare_lmm, compare_lmm_slopes
from tests.analysis.mixed_reference import DATA, SIZES, VARIANTS, key, study

LMM_SEEDS = (101, 102, 103, 104)
CLMM_SEEDS = (101, 102)


@pytest.mark.slow
def test_lmm_equals_lme4_on_reference_studies():
    """On 24 reference studies (4 seeds x 12/24/60 participants x balanced/unbalanced, 72 fits):
    the REML logLik is never more than 1e-6 below lme4's; estimates and SEs (fixed effects,
    EMM contrasts) agree to 1e-6 relative, the Satterthwaite df of every t and F test to 1e-5
    relative and every p to 1e-5 (lmerTest, emmeans with lmer.df = "satterthwaite"), except
    in fits with a relative SD in (0, 0.1), where the df are ill-conditioned and held to 1e-3
    relative (mixed_compare.NEAR_BOUNDARY)."""
    studies = [key(s, n, v) for s in LMM_SEEDS for n in SIZES for v in VARIANTS]
    summary = compare_lmm(studies)
    assert summary["fits"] == 72
    assert summary["agree"] == summary["fits"], (summary["failures"], summary["worst"])


SLOPES_SEEDS = (101,)


# One test per study, so that pytest-xdist spreads them over its workers (together they take minutes).
SLOPES_STUDIES = ([key(s, n, v) for s in SLOPES_SEEDS for n in SIZES for v in VARIANTS]
                  + [key(102, 12, v) for v in VARIANTS]        # the rule's third step in R
                  + [key(106, 12, "unbalanced")])              # a local optimum from T = I (valence)


@pytest.mark.slow
@pytest.mark.parametrize("study_key", SLOPES_STUDIES)
def test_lmm_random_slopes_equal_lme4_on_reference_studies(study_key):
    """On 9 reference studies (seed 101 x 12/24/60 participants x balanced/unbalanced, seed 102 x 12
    participants, where R drops a zero-variance slope, and s106_n12_unbalanced, where the search
    from T = I stopped at a local optimum): the
    fallback rule takes lme4's path (correlated slopes, uncorrelated, zero-variance slopes
    dropped, intercepts) and makes R's choice for every rating; every model on R's path has a
    REML logLik never more than 1e-6 below lme4's, estimates and SEs (fixed effects, EMM
    contrasts) to 1e-6 relative, F to 2e-6 (mixed_compare.F_REL_SLOPES), df to 2e-5 relative (mixed_compare.DF_REL_SLOPES; 1e-3 near
    the boundary) and p to 1e-5, the variances and covariances to 1e-5 of the residual variance
    (mixed_compare.VAR_REL_SLOPES). R: tests/analysis/data/lmm_slopes_reference.R."""
    summary = compare_lmm_slopes([study_key])
    assert summary["decisions"] == 3  # valence, arousal, dominance
    assert summary["decisions_agree"] == summary["decisions"], summary["failures"]
    assert summary["agree"] == summary["fits"], (summary["failures"], summary["worst"])


@pytest.mark.slow
def test_clmm_fits_what_r_fits_on_reference_studies():
    """On 6 balanced reference studies (2 seeds x 12/24/60 participants): the Likert CLMMs
    (Laplace) and the Godspeed group CLMMs (Laplace and AGQ-10), 36 fits: every model R's
    clmm fits cleanly with tight control is fitted and its logLik is no more than 1e-6 below R's
    (and no more than 1e-5 above it); where R stops short, ours is at least R's."""
    studies = [key(s, n, "balanced") for s in CLMM_SEEDS for n in SIZES]
    summary = compare_clmm(studies)
    assert summary["fits"] == 36
    assert summary["agree"] == summary["fits"], (summary["failures"], summary["worst"])
    assert summary["worst"].get("logLik above R's (R fitted; absolute)", 0.0) < 1e-5


@pytest.mark.parametrize("seed", [201, 202, 203])
def test_lmm_optimum_is_not_left_along_a_zero_component(seed):
    """Where the fit puts a relative SD at 0, no step along that component lowers the REML
    criterion (the defect of issue 22: L-BFGS-B stopped at theta = 0, where the gradient of a
    criterion even in theta is exactly 0); and the criterion is at most lme4's deviance at
    the fit's own optimum, i.e. a local minimum in every direction tried."""
    ratings, _ = study(seed, 24, "balanced")
    for dv in ("valence", "arousal", "dominance"):
        fit = lmer(ratings, dv, ["v_cond", "a_cond"], ["participant", "animation"], levels=LEVELS,
                   interaction=("v_cond", "a_cond"))
        theta = fit.params
        f0 = reml_deviance(fit.cross, theta)
        for i in range(len(theta)):
            for t in (*BOUNDARY_PROBES, 1e-4):
                probe = theta.copy()
                probe[i] = theta[i] + t if theta[i] > 0 else t
                assert reml_deviance(fit.cross, probe) >= f0 - 1e-9
                if theta[i] > 0:
                    probe[i] = max(theta[i] - t, 0.0)
                    assert reml_deviance(fit.cross, probe) >= f0 - 1e-9


CYCLING = {
    # R: clmm(factor(median, levels = sort(unique(median)), ordered = TRUE) ~ group + (1 | participant),
    #         data = x, link = "logit", nAGQ = q, control = clmm.control(method = "ucminf",
    #         grtol = 1e-10, xtol = 1e-14, maxeval = 10000, gradTol = 1e-10, maxLineIter = 200, maxIter = 500))
    1: {"beta": [-0.570794949699678, 1.182672061775470, 0.138427774709830],
        "theta": [-3.230760367239971, -0.270112775668402, 2.618968122856851],
        "sd": 2.24532485450076, "loglik": -53.6889681674312},    # R's max|gradient| 2.2e-5
    10: {"beta": [-0.566693291963619, 1.184244896408458, 0.147234926772151],
         "theta": [-3.226587288006491, -0.268298117779642, 2.619411642023472],
         "sd": 2.2689497404007, "loglik": -53.5082355441143,      # R's max|gradient| 1.2e-8
         "se": [1.102454640344805, 0.944690132432090, 1.048520128020669, 0.843702087021346,
                0.878950548933933, 0.851890649168773]},
}


@pytest.mark.parametrize("nagq", [1, 10])
def test_clmm_fits_where_the_conditional_modes_cycled(nagq):
    """The anthropomorphism medians of simulate_study(12, seed = 1), where undamped Newton steps
    for a conditional mode cycled and the model was reported "not estimable": it is fitted,
    with R's estimates (1e-5 relative; SEs 1e-4 at AGQ-10), and a logLik equal to R's (AGQ-10,
    1e-9) or not below it (Laplace, where R's inner loop stops at |gradient| 2e-5)."""
    x = pd.read_csv(DATA / "clmm_cycling_medians.csv")
    fit = clmm(x, "median", ["group"], "participant", levels={"group": list(GROUPS)},
               response_levels=sorted(x["median"].unique()), nagq=nagq)
    ref = CYCLING[nagq]
    assert_allclose(fit.beta, ref["beta"], rtol=1e-5, atol=1e-5)
    assert_allclose(fit.theta, ref["theta"], rtol=1e-5, atol=1e-5)
    assert_allclose(fit.sigma, ref["sd"], rtol=1e-5)
    if nagq == 10:
        assert_allclose(fit.loglik, ref["loglik"], rtol=0, atol=1e-9)
        assert_allclose(fit.se(), ref["se"], rtol=1e-4)
    else:
        assert ref["loglik"] - 1e-9 <= fit.loglik < ref["loglik"] + 1e-6


def test_clmm_separation_is_still_reported():
    """Where a group's medians are all in the top category (the log odds are infinite), the
    model is reported as separation, not fitted and not 'did not converge'."""
    rng = np.random.default_rng(7)
    rows = []
    for p in range(16):
        for g in GROUPS:
            top = g == "designed_post"
            rows.append({"participant": f"P{p}", "group": g, "median": 5 if top else int(rng.integers(1, 5))})
    rep = clmm_report(pd.DataFrame(rows), "median", ["group"], "participant", levels={"group": list(GROUPS)},
                      response_levels=[1, 2, 3, 4, 5], nagq=1)
    assert rep["error"].startswith("not estimable") and "separation" in rep["error"]
