"""The cumulative link mixed model with two crossed random intercepts (analysis.clmm_crossed):
its Laplace likelihood, gradient and conditional modes against direct computation, the fit's
boundaries (singular fits, separation), and the Godspeed item models in the analysis. The R
comparison on the reference studies is in test_clmm_crossed_vs_r.py."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from analysis.clmm import clmm, clmm_report
from analysis.clmm_crossed import CrossedLaplace
from analysis.clmm_rows import cells, clmm_data
from analysis.data import GROUPS
from analysis.godspeed_items import item_models
from analysis.mixed import LEVELS, h3_mixed
from tests.analysis.crossed_reference import study


@pytest.fixture(scope="module")
def small() -> tuple[pd.DataFrame, pd.DataFrame]:
    """A 12-participant study with animation and item shifts (seed 4: not a reference seed)."""
    return study(4, 12, "unbalanced")


def _likelihood(ratings: pd.DataFrame):
    d, _, _ = clmm_data(ratings, "attention", ["v_cond", "a_cond"], ["participant", "animation"], LEVELS,
                        [1, 2, 3, 4, 5])
    return d, CrossedLaplace(d)


def _psi(d) -> np.ndarray:
    rng = np.random.default_rng(0)
    return np.concatenate([np.sort(rng.normal(0, 1, d.n_cuts)), rng.normal(0, 0.3, d.X.shape[1]),
                           [np.log(1.3), np.log(0.6)]])


def _dense(d, lik: CrossedLaplace, psi: np.ndarray) -> tuple[float, np.ndarray]:
    """The Laplace logLik with the full (G1 + G2)-square Hessian, at the likelihood's modes;
    and the v-gradient of h there."""
    n, (G1, G2) = len(d.y), d.n_levels
    sd = np.exp(psi[-2:])
    Z = np.zeros((n, G1 + G2))
    Z[np.arange(n), d.codes[0]] = sd[0]
    Z[np.arange(n), G1 + d.codes[1]] = sd[1]
    modes = {lik.a: lik.va, lik.b: lik.vb}
    v = np.concatenate([modes[0], modes[1]])
    r = cells(d, psi, Z @ v, 2)
    H = np.eye(G1 + G2) + Z.T @ (-r["G2"][:, None] * Z)
    return r["logP"].sum() - 0.5 * v @ v - 0.5 * np.linalg.slogdet(H)[1], -Z.T @ r["G1"] - v


def test_laplace_loglik_equals_the_dense_computation(small):
    """The block-eliminated log-likelihood (Schur complement on the animations) equals h(v^) -
    log det(-H) / 2 with the dense Hessian, and v^ is the mode (gradient of h below 1e-9)."""
    d, lik = _likelihood(small[0])
    psi = _psi(d)
    value = lik.value_grad(psi, grad=False)
    ll, grad_v = _dense(d, lik, psi)
    assert np.max(np.abs(grad_v)) < 1e-9
    assert_allclose(-value, ll, rtol=0, atol=1e-9)


def test_analytic_gradient_equals_central_differences(small):
    """The analytic gradient (with the modes' and the log-determinant's movement) equals central
    differences of the log-likelihood to 1e-6 relative, also with one SD fixed at 0."""
    d, lik = _likelihood(small[0])
    psi = _psi(d)
    for zero in ((False, False), (False, True)):
        lik.zero[:] = zero
        _, g = lik.value_grad(psi)
        fd = np.zeros_like(psi)
        for k in range(len(psi)):
            e = np.zeros_like(psi)
            e[k] = 1e-6
            fd[k] = (lik.value_grad(psi + e, grad=False) - lik.value_grad(psi - e, grad=False)) / 2e-6
        assert_allclose(g, fd, rtol=1e-6, atol=1e-5)
        if zero[1]:
            assert g[-1] == 0.0


def test_modes_are_found_from_far_away(small):
    """Started 40 SDs away, the damped Newton steps reach the same joint mode as from 0
    (undamped steps from there overshoot the flat tails of the logistic)."""
    d, lik = _likelihood(small[0])
    psi = _psi(d)
    near = lik.value_grad(psi, grad=False)
    va, vb = lik.va.copy(), lik.vb.copy()
    lik.va[:] = 40.0
    lik.vb[:] = -40.0
    assert_allclose(lik.value_grad(psi, grad=False), near, rtol=0, atol=1e-9)
    assert_allclose(lik.va, va, atol=1e-8)
    assert_allclose(lik.vb, vb, atol=1e-8)


def test_nagq_above_one_refused_for_crossed_effects(small):
    """nAGQ > 1 with two grouping factors is refused, saying why (clmm refuses it too)."""
    with pytest.raises(ValueError, match="single grouping factor"):
        clmm(small[0], "attention", ["v_cond", "a_cond"], ["participant", "animation"], levels=LEVELS, nagq=10)


def test_singular_item_sd_fixed_at_zero_and_flagged():
    """On simulate_study's answers (no item effect) the item SD's optimum is the boundary: it
    is reported as exactly 0 with a singular-fit warning naming the item intercept, and the fit
    equals the one-factor Laplace model (logLik 1e-8, estimates 1e-6)."""
    from analysis.godspeed import with_groups
    from analysis.simulate import simulate_study
    items = with_groups(simulate_study(12, 5).godspeed)
    rows = items[items["scale"] == "animacy"]
    kw = dict(levels={"group": list(GROUPS)}, response_levels=sorted(rows["score"].unique()))
    crossed = clmm_report(rows, "score", ["group"], ["participant", "item"], **kw)
    one = clmm_report(rows, "score", ["group"], "participant", **kw)
    assert crossed["random_effects"][1]["group"] == "item"
    assert crossed["random_effects"][1]["sd"] == 0.0
    assert "item random-intercept SD" in crossed["warning"]
    assert_allclose(crossed["loglik"], one["loglik"], rtol=0, atol=1e-8)
    assert_allclose([c["estimate"] for c in crossed["coefficients"]],
                    [c["estimate"] for c in one["coefficients"]], rtol=1e-6, atol=1e-7)


def test_separation_is_still_reported_as_separation(small):
    """A group whose answers are all the top score makes its log odds infinite: the crossed
    model is reported as separation (not fitted, not 'did not converge')."""
    items = small[1]
    rows = items[items["scale"] == "anthropomorphism"].copy()
    rows.loc[rows["group"] == "designed_post", "score"] = 5
    rep = clmm_report(rows, "score", ["group"], ["participant", "item"], levels={"group": list(GROUPS)},
                      response_levels=[1, 2, 3, 4, 5])
    assert rep["estimable"] is False
    assert "separation" in rep["error"], rep["error"]


def test_item_models_missing_group_not_estimable_rest_runs(small):
    """Godspeed answers with no generated_post questionnaire on animacy: that scale's item
    model is not estimable naming the group, anthropomorphism's is fitted; H3 then uses the
    median model for animacy and says why the item model was not used."""
    from analysis.simulate import simulate_study
    godspeed = simulate_study(12, 4).godspeed
    cut = godspeed[~((godspeed["scale"] == "animacy") & (godspeed["part"] == "C")
                     & (godspeed["set"] == "generated"))]
    models, log = item_models(cut)
    assert models["animacy"]["estimable"] is False and "generated_post" in models["animacy"]["error"]
    assert not models["anthropomorphism"].get("error")
    assert any("animacy (item level)" in e["target"] for e in log)
    median = {"formula": "median ~ group + (1 | participant)", "error": "not estimable: test"}
    mixed = {"clmm": {"godspeed": {"anthropomorphism": median, "animacy": median},
                      "godspeed_items": models},
             "equivalence": {"statement": "", "bound": 0.5, "verdict": "not tested"}}
    h3 = h3_mixed(mixed, {})
    assert h3["models"]["anthropomorphism"]["model"].startswith("item-level")
    assert h3["models"]["animacy"]["model"].startswith("median")
    assert "generated_post" in h3["models"]["animacy"]["item_model_not_used"]
    anth = [c for c in h3["contrasts"] if c["scale"] == "anthropomorphism"]
    assert all(c.get("z") is not None for c in anth)
