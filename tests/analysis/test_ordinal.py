"""The ordered logit of analysis.ordinal against ordinal::clm, MASS::polr and statsmodels."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import statsmodels
from numpy.testing import assert_allclose
from scipy import special, stats

from analysis.ordinal import (OrdinalFitError, clm, coefficient_table, emmeans_table, fit_report,
                              nominal_test, probabilities_table, threshold_table, tukey_p)

# ordinal's `wine` data as counts: rows temp/contact, columns rating 1-5
WINE = {("cold", "no"): [4, 9, 5, 0, 0], ("cold", "yes"): [1, 7, 8, 2, 0],
        ("warm", "no"): [0, 5, 8, 3, 2], ("warm", "yes"): [0, 1, 5, 7, 5]}
UCLA = Path(statsmodels.__file__).parent / "miscmodels" / "tests" / "results" / "ologit_ucla.csv"
UCLA_LEVELS = ["unlikely", "somewhat likely", "very likely"]


@pytest.fixture(scope="module")
def wine() -> pd.DataFrame:
    rows = [{"temp": t, "contact": c, "rating": r + 1, "judge": f"j{i % 9}"}
            for (t, c), counts in WINE.items() for r, k in enumerate(counts) for i in range(k)]
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def wine_fit(wine):
    return clm(wine, "rating", ["temp", "contact"])


def test_wine_coefficients_equal_clm(wine_fit):
    """Coefficients, SEs, z, thresholds and logLik equal clm(rating ~ temp + contact)."""
    table = {r["name"]: r for r in coefficient_table(wine_fit, ci="wald")}
    # R: summary(clm(rating ~ temp + contact, data = wine))
    assert_allclose(table["tempwarm"]["estimate"], 2.50310200790, rtol=1e-6)
    assert_allclose(table["contactyes"]["estimate"], 1.52779765810, rtol=1e-6)
    assert_allclose(table["tempwarm"]["se"], 0.5287, atol=5e-5)
    assert_allclose(table["contactyes"]["se"], 0.4766, atol=5e-5)
    # R: z values 4.735 and 3.205 (printed to 3 decimals)
    assert_allclose(table["tempwarm"]["z"], 4.735, atol=5e-4)
    assert_allclose(table["contactyes"]["z"], 3.205, atol=5e-4)
    # R: Pr(>|z|) 2.19e-06 and 0.00135
    assert_allclose(table["tempwarm"]["p"], 2.19e-06, atol=5e-9)
    assert_allclose(table["contactyes"]["p"], 0.00135, atol=5e-6)
    thresholds = [r["estimate"] for r in threshold_table(wine_fit)]
    assert [r["name"] for r in threshold_table(wine_fit)] == ["1|2", "2|3", "3|4", "4|5"]
    assert_allclose(thresholds, [-1.3444, 1.2508, 3.4669, 5.0064], atol=5e-5)
    # R: logLik(fm1)
    assert_allclose(wine_fit.loglik, -86.4919233656, rtol=1e-9)
    # R: AIC(fm1) = -2 logLik + 2 * 6
    assert_allclose(wine_fit.aic, 184.9838467312, rtol=1e-9)


def test_wine_profile_ci_equals_confint(wine_fit):
    """Profile-likelihood 95 % limits equal confint(clm) within 1e-4."""
    table = {r["name"]: r for r in coefficient_table(wine_fit, ci="profile")}
    # R: confint(fm1)
    assert_allclose([table["tempwarm"]["conf_low"], table["tempwarm"]["conf_high"]],
                    [1.5097627, 3.595225], atol=1e-4)
    assert_allclose([table["contactyes"]["conf_low"], table["contactyes"]["conf_high"]],
                    [0.6157925, 2.492404], atol=1e-4)
    assert table["tempwarm"]["ci_method"] == "profile"


def test_wald_ci_is_estimate_plus_minus_z_se(wine_fit):
    """Wald limits (confint(fm1, type = "Wald")) are estimate -/+ qnorm(.975) SE."""
    for rec in coefficient_table(wine_fit, ci="wald"):
        half = stats.norm.ppf(0.975) * rec["se"]
        assert_allclose([rec["conf_low"], rec["conf_high"]],
                        [rec["estimate"] - half, rec["estimate"] + half], rtol=1e-12)
        assert rec["ci_method"] == "wald"


def test_wine_nominal_test_equals_ordinal(wine, wine_fit):
    """The LRT of each term made nominal equals ordinal::nominal_test."""
    rows = {r["term"]: r for r in nominal_test(wine, "rating", ["temp", "contact"], fit=wine_fit)}
    # R: nominal_test(clm(rating ~ temp + contact, data = wine))
    assert rows["temp"]["df"] == 3 and rows["contact"]["df"] == 3
    assert_allclose(rows["temp"]["lrt"], 3.1750, atol=5e-5)
    assert_allclose(rows["temp"]["p"], 0.3654, atol=5e-5)
    assert_allclose(rows["contact"]["lrt"], 0.5667, atol=5e-5)
    assert_allclose(rows["contact"]["p"], 0.9040, atol=5e-5)
    assert_allclose(rows["<none>"]["loglik"], -86.4919233656, rtol=1e-9)
    # R: the logLik and AIC columns of the same table (printed to 3 and 2 decimals)
    assert_allclose([rows["temp"]["loglik"], rows["contact"]["loglik"]], [-84.904, -86.209], atol=5e-4)
    assert_allclose([rows["<none>"]["aic"], rows["temp"]["aic"], rows["contact"]["aic"]],
                    [184.98, 187.81, 190.42], atol=5e-3)
    # cold wines were never rated 5: the nominal temp fit is at a boundary, and says so
    assert "boundary" in rows["temp"]["warning"]
    assert "warning" not in rows["contact"]


def test_ucla_equals_polr_within_its_early_stop():
    """apply ~ pared + public + gpa equals MASS::polr's printed values (polr stops its BFGS
    early, so coefficients agree to 1e-3 and SEs to their 4 printed decimals)."""
    df = pd.read_csv(UCLA)
    fit = clm(df, "apply", ["pared", "public", "gpa"], response_levels=UCLA_LEVELS)
    # R: polr(apply ~ pared + public + gpa, data = ologit_ucla, Hess = TRUE)
    assert_allclose(fit.beta, [1.04769, -0.05879, 0.61594], atol=1e-3)
    assert_allclose(fit.se()[2:], [0.2658, 0.2979, 0.2606], atol=6e-5)
    assert_allclose(fit.theta, [2.203915, 4.299363], atol=2e-3)
    # the exact optimum: the gradient is zero where polr's is not
    assert fit.info["max_abs_gradient"] < 1e-8


@pytest.mark.filterwarnings("ignore::statsmodels.tools.sm_exceptions.ConvergenceWarning")
def test_agrees_with_statsmodels_orderedmodel():
    """statsmodels' OrderedModel (same sign convention, cut points as log increments) reaches
    the same coefficients and cluster-robust SEs, up to its BFGS tolerance."""
    from statsmodels.miscmodels.ordinal_model import OrderedModel
    df = pd.read_csv(UCLA)
    fit = clm(df, "apply", ["pared", "public", "gpa"], response_levels=UCLA_LEVELS)
    endog = pd.Series(pd.Categorical(df["apply"], categories=UCLA_LEVELS, ordered=True))
    groups = np.arange(len(df)) % 40
    res = OrderedModel(endog, df[["pared", "public", "gpa"]], distr="logit").fit(
        method="bfgs", disp=False, maxiter=1000, gtol=1e-10, cov_type="cluster",
        cov_kwds={"groups": groups, "use_correction": False})
    assert_allclose(fit.beta, res.params.to_numpy()[:3], rtol=1e-5)
    cuts = res.params.to_numpy()[3:]
    assert_allclose(fit.theta, [cuts[0], cuts[0] + np.exp(cuts[1])], rtol=1e-5)
    clustered = np.sqrt(np.diag(fit.cluster_vcov(groups)))[2:]
    # ours carries G/(G-1); statsmodels without its correction does not
    assert_allclose(clustered, res.bse.to_numpy()[:3] * np.sqrt(40 / 39), rtol=1e-4)


def test_emmeans_latent_scale_and_tukey(wine_fit):
    """emmeans for clm: x'beta - mean(theta) per level (averaged over the other factor); the
    pairwise contrast of two levels is minus the coefficient, with its SE and z, and Tukey's
    p for two means is the two-sided normal p."""
    means, contrasts = emmeans_table(wine_fit, "temp")
    theta_bar = wine_fit.theta.mean()
    b_temp, b_contact = wine_fit.beta
    assert_allclose([m["emmean"] for m in means],
                    [0.5 * b_contact - theta_bar, b_temp + 0.5 * b_contact - theta_bar], rtol=1e-12)
    (c,) = contrasts
    table = {r["name"]: r for r in coefficient_table(wine_fit, ci="wald")}
    assert c["contrast"] == "cold - warm"
    assert_allclose(c["estimate"], -b_temp, rtol=1e-12)
    assert_allclose(c["se"], table["tempwarm"]["se"], rtol=1e-10)
    assert_allclose(c["p_adj"], table["tempwarm"]["p"], rtol=1e-6)


def test_tukey_p_for_three_levels_uses_studentized_range():
    """With three levels, each Tukey p is ptukey(sqrt(2)|z|, 3, Inf, lower = FALSE), larger
    than the unadjusted p; the emmeans SEs come from the full covariance."""
    rng = np.random.default_rng(3)
    x = np.repeat(["a", "b", "c"], 60)
    latent = np.select([x == "b", x == "c"], [0.8, 1.6], 0.0) + rng.logistic(size=x.size)
    y = np.digitize(latent, [-0.5, 0.7, 1.8]) + 1
    df = pd.DataFrame({"x": x, "y": y})
    fit = clm(df, "y", ["x"])
    _, contrasts = emmeans_table(fit, "x")
    assert [c["contrast"] for c in contrasts] == ["a - b", "a - c", "b - c"]
    for c in contrasts:
        expected = stats.studentized_range.sf(np.sqrt(2) * abs(c["z"]), 3, np.inf)
        assert_allclose(c["p_adj"], expected, rtol=1e-9)
        assert c["p_adj"] > 2 * stats.norm.sf(abs(c["z"]))
    assert_allclose(contrasts[2]["estimate"], fit.beta[0] - fit.beta[1], rtol=1e-12)


def test_predicted_probabilities(wine_fit):
    """Predicted probabilities per level sum to 1 and equal the model's cumulative logits
    averaged over the other factor (as emmeans mode = "prob")."""
    probs = pd.DataFrame(probabilities_table(wine_fit, "temp"))
    assert_allclose(probs.groupby("level")["prob"].sum(), 1.0, rtol=1e-12)
    theta = np.concatenate([[-np.inf], wine_fit.theta, [np.inf]])
    lin = np.array([0.0, wine_fit.beta[1]])      # cold, contact no / yes
    expected = np.mean([np.diff(special.expit(theta - v)) for v in lin], axis=0)
    assert_allclose(probs[probs["level"] == "cold"]["prob"], expected, rtol=1e-10)
    assert (probs["se"] > 0).all()


def test_half_point_levels_are_ordered_levels():
    """A response with half points (3.5) is fitted with 3.5 as its own level between 3 and 4."""
    rng = np.random.default_rng(1)
    g = np.repeat(["p", "q"], 40)
    y = rng.choice([2, 2.5, 3, 3.5, 4], size=80)
    fit = clm(pd.DataFrame({"y": y, "g": g}), "y", ["g"])
    assert fit.response_levels == [2, 2.5, 3, 3.5, 4]
    assert fit.threshold_names == ["2|2.5", "2.5|3", "3|3.5", "3.5|4"]


def test_bad_input_is_a_clear_error(wine):
    """An unknown predictor level, an unknown response value, a missing column or a
    single-level response raise errors naming what is wrong."""
    with pytest.raises(ValueError, match="unknown level"):
        clm(wine, "rating", ["temp"], levels={"temp": ["cold"]})
    with pytest.raises(ValueError, match="not among the levels"):
        clm(wine, "rating", ["temp"], response_levels=[1, 2, 3])
    with pytest.raises(ValueError, match="missing column"):
        clm(wine, "rating", ["colour"])
    with pytest.raises(OrdinalFitError, match="observed level"):
        clm(wine.assign(rating=3), "rating", ["temp"])
    assert "error" in fit_report(wine.assign(rating=3), "rating", "temp")


def test_fit_report_clustered(wine):
    """fit_report with a cluster column adds clustered SEs (different from the naive ones)
    with Wald CIs, and keeps the naive table as clm's."""
    rep = fit_report(wine, "rating", "temp", ci="wald", cluster="judge")
    naive, clus = rep["coefficients"][0], rep["clustered"]["coefficients"][0]
    assert naive["estimate"] == clus["estimate"]
    assert naive["se"] != clus["se"] and clus["ci_method"] == "wald"
    assert rep["clustered"]["n_clusters"] == 9
    assert rep["reference"] == "cold" and rep["warning"] is None


def test_tukey_p_equals_emmeans_ptukey():
    """tukey_p is emmeans' Tukey adjustment: the pigs example of emmeans' "comparisons"
    vignette (t ratios on 23 df, a family of 3 estimates)."""
    # R: pairs(emmeans(lm(log(conc) ~ source + factor(percent), data = pigs), "source"))
    assert_allclose(tukey_p(-2.442, 3, 23), 0.0570, atol=5e-4)
    assert_allclose(tukey_p(-5.153, 3, 23), 0.0001, atol=5e-5)
    assert tukey_p(-7.428, 3, 23) < 0.0001
    # two means: the unadjusted two-sided p
    assert_allclose(tukey_p(1.959964, 2), 0.05, rtol=1e-6)


def test_repeated_patterns_are_weights(wine, wine_fit):
    """Observations sharing a response and design are fitted once with a weight: the wine data
    has 15 distinct patterns for 72 rows, and doubling the data doubles the log-likelihood,
    keeps the estimates and divides the SEs by sqrt(2)."""
    assert len(wine_fit.y) == 15 and wine_fit.w.sum() == 72 and wine_fit.scores.shape[0] == 72
    double = clm(pd.concat([wine, wine], ignore_index=True), "rating", ["temp", "contact"])
    assert_allclose(double.loglik, 2 * wine_fit.loglik, rtol=1e-12)
    assert_allclose(double.beta, wine_fit.beta, rtol=1e-9)
    assert_allclose(double.se(), wine_fit.se() / np.sqrt(2), rtol=1e-9)
