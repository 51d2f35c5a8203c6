"""The crossed cumulative link mixed models against ``ordinal::clmm`` with tight control (issue
22, deliverable 3). R's numbers are pinned in ``tests/analysis/data/crossed_clmm_reference.csv.gz``
by ``tests/analysis/data/crossed_clmm_reference.R`` on the studies of
``tests/analysis/crossed_reference.py``; the tolerances are in ``tests/analysis/crossed_compare.py``.

R's crossed fits stop at |gradient| ~2e-4: clmm cannot use ucminf with more than one
random-effect term and nlminb differentiates the Laplace likelihood numerically. R's estimates
are therefore uncertain at about 2e-5 relative (H^-1 g), which bounds the agreement: the logLik
is held to 1e-6 (never below R's), SDs to 1e-4 of max(SD, 0.1), estimates to 1e-5 of max(|estimate|,
SE) plus 2 |R's gradient| SE^2, SEs to 2e-3 where R's Hessian is that of its optimum (R's SEs are second differences of a
likelihood whose conditional modes are converged only to its inner gradTol, and are 2-12 % off
in some fits; see tests/analysis/crossed_compare.py). The issue asks 1e-5
for estimates and SEs; docs/analysis-matched-to-r.md states what is reached.
"""
from __future__ import annotations

from numpy.testing import assert_allclose

import pytest

from analysis.clmm import clmm_report
from analysis.mixed import LEVELS
from tests.analysis.crossed_compare import compare_crossed
from tests.analysis.mixed_reference import study

# R: d <- simulate_study(12, 101) ratings (tests/analysis/mixed_reference.study(101, 12, "balanced"))
#    m <- clmm(factor(attention, ordered = TRUE) ~ v_cond + a_cond + (1 | participant) + (1 | animation),
#              data = d, link = "logit", control = clmm.control(method = "nlminb", rel.tol = 1e-14,
#              x.tol = 1e-14, eval.max = 1e5, iter.max = 1e4, gradTol = 1e-10, maxLineIter = 200,
#              maxIter = 1000))
#    logLik(m); VarCorr(m); coef(summary(m)); max(abs(m$gradient))   # 2.03e-4
SIMULATED_101_12 = {
    "loglik": -308.989894782554,
    "sd": {"participant": 0.5274921, "animation": 0.0},
    "estimate": {"1|2": -3.0183724132545, "2|3": -1.0930161837944, "3|4": 0.0768827241214,
                 "4|5": 2.0308931077106, "v_condneutral": -0.7248057452623, "v_condpositive": 0.1158952514590,
                 "a_condmedium": 0.0572070073074, "a_condhigh": 0.6744668066262},
    "se": {"1|2": 0.424521884013, "2|3": 0.335068454570, "3|4": 0.324192417470, "4|5": 0.359430052654,
           "v_condneutral": 0.306300974354, "v_condpositive": 0.302315867912, "a_condmedium": 0.298668017939,
           "a_condhigh": 0.310888326981},
}


def test_crossed_likert_equals_clmm_at_the_boundary():
    """simulate_study(12, 101)'s attention (no animation effect simulated): R and this fit put the
    animation SD at 0; the logLik is R's within 1e-6 and not below it, the participant SD within
    1e-5 relative, SEs within 1e-5 relative, estimates within 5e-5 of max(|estimate|, SE)."""
    ratings, _ = study(101, 12, "balanced")
    rep = clmm_report(ratings, "attention", ["v_cond", "a_cond"], ["participant", "animation"], levels=LEVELS,
                      response_levels=[1, 2, 3, 4, 5])
    ref = SIMULATED_101_12
    assert ref["loglik"] - 1e-9 <= rep["loglik"] <= ref["loglik"] + 1e-6
    sds = {e["group"]: e["sd"] for e in rep["random_effects"]}
    assert sds["animation"] == 0.0
    assert_allclose(sds["participant"], ref["sd"]["participant"], rtol=1e-5)
    for c in rep["coefficients"] + rep["thresholds"]:
        scale = max(abs(ref["estimate"][c["name"]]), ref["se"][c["name"]])
        assert abs(c["estimate"] - ref["estimate"][c["name"]]) <= 5e-5 * scale, c["name"]
        assert_allclose(c["se"], ref["se"][c["name"]], rtol=1e-5, err_msg=c["name"])


@pytest.mark.slow
def test_crossed_models_equal_clmm_on_reference_studies():
    """On every pinned crossed reference study (Likert with animation intercepts, Godspeed items
    with item intercepts; seeded animation and item shifts): every model R fits is fitted, its
    logLik within 1e-6 of R's and never more than 1e-6 below, estimates, SDs and SEs within the
    tolerances of crossed_compare."""
    summary = compare_crossed()
    assert summary["fits"] >= 24
    assert summary["agree"] == summary["fits"], (summary["failures"], summary["worst"])
