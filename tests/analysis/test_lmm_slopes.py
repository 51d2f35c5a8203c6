"""The by-participant random slopes of the slider LMMs and their fallback rule (issue 22):
analysis.lmm (slopes), analysis.lmm_fallback, and where the pipeline reports the choice."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.hypotheses import lmm_hypothesis
from analysis.lmm import lmer, reml_deviance
from analysis.lmm_fallback import RULE, lmm_by_rule
from analysis.mixed import LEVELS
from analysis.report import lmm_slopes_sentence
from tests.analysis.mixed_reference import reference, study

SLOPES = ["v_condneutral", "v_condpositive", "a_condmedium", "a_condhigh"]
ARGS = dict(levels=LEVELS, groups=["participant", "animation"], interaction=("v_cond", "a_cond"))


def _r(study_key: str, model: str) -> dict:
    ref = reference("lmm_slopes_reference")
    rows = ref[(ref["study"] == study_key) & (ref["model"] == model)]
    return {(q, n): v for q, n, v in zip(rows["quantity"], rows["name"], rows["value"])}


def test_the_rule_takes_lme4s_three_steps():
    """simulate_study(12, seed = 102), valence: the correlated slopes and then the uncorrelated
    ones are singular, the zero-variance slope (v_condpositive) is dropped and the refitted
    model is kept, as the same rule in R decides; the chosen model's REML criterion is not above
    lme4's and its fixed effects equal lmerTest's to 1e-6 relative (of max(|estimate|, SE)).
    H1 in the LMM uses that model, and the report's sentence names the rule and the model."""
    # R: tests/analysis/data/lmm_slopes_reference.R: lmerTest::lmer(rating ~ v_cond * a_cond +
    #   (1 + v_condneutral + a_condmedium + a_condhigh || participant) + (1 | animation), REML = TRUE,
    #   control = lmerControl(optimizer = "bobyqa", optCtrl = list(rhobeg = 0.2, rhoend = 1e-11)))
    ratings, _ = study(102, 12, "balanced")
    rep = lmm_by_rule(ratings, "valence", **ARGS)
    chosen = _r("s102_n12_balanced", "valence:chosen")
    r_path = next(n for q, n in chosen if q == "path").split(" > ")
    assert [s["structure"] for s in rep["random_effects"]["path"]] == r_path
    assert rep["random_effects"]["structure"] == r_path[-1] == "uncorrelated:v_condneutral+a_condmedium+a_condhigh"
    assert rep["random_slopes"] == ["v_condneutral", "a_condmedium", "a_condhigh"] and not rep["correlated"]
    assert rep["formula"] == ("valence ~ v_cond * a_cond + (1 + v_condneutral + a_condmedium + a_condhigh "
                              "|| participant) + (1 | animation)")
    r = _r("s102_n12_balanced", f"valence:{r_path[-1]}")
    assert rep["remlcrit"] <= r[("remlcrit", "")] + 2e-6
    for f in rep["fixed_effects"]:
        se = r[("Std. Error", f["name"])]
        assert abs(f["estimate"] - r[("Estimate", f["name"])]) <= 1e-6 * max(abs(r[("Estimate", f["name"])]), se)
        assert abs(f["se"] - se) <= 1e-6 * se
    steps = rep["random_effects"]["path"]
    assert steps[0]["decision"].startswith("singular") and steps[1]["decision"].startswith("singular: zero variance of v_condpositive")
    assert steps[-1]["decision"].startswith("chosen")
    h1 = lmm_hypothesis("H1", rep)
    assert h1["random_effects"] == rep["random_effects"]["structure"] and rep["formula"] in h1["statement"]
    sentence = lmm_slopes_sentence({"valence": rep})
    assert RULE in sentence and rep["formula"] in sentence


def _no_participant_effects(seed: int) -> pd.DataFrame:
    """A study whose participants all give the same ratings: a cell mean, +-0.05 for the first
    and second trial of the cell; no participant (and no animation) variation at all."""
    ratings, _ = study(seed, 12, "balanced")
    cell = {v: i for i, v in enumerate(LEVELS["v_cond"])}
    arousal = {a: i for i, a in enumerate(LEVELS["a_cond"])}
    first = ~ratings.duplicated(["participant", "v_cond", "a_cond"])
    y = [0.3 + 0.1 * cell[v] + 0.05 * arousal[a] + (0.05 if f else -0.05)
         for v, a, f in zip(ratings["v_cond"], ratings["a_cond"], first)]
    return ratings.assign(valence=np.round(y, 2))


def test_without_participant_variance_the_rule_ends_with_the_intercepts():
    """Ratings with no participant effect: the correlated slopes are singular, every slope of
    the uncorrelated ones is at 0, so the rule drops them all and fits the intercepts only, as
    its last step; the chosen model's warning names the variances at 0."""
    rep = lmm_by_rule(_no_participant_effects(7), "valence", **ARGS)
    path = rep["random_effects"]["path"]
    assert [s["structure"] for s in path] == ["correlated", "uncorrelated", "intercepts"]
    assert "no slope left" in path[1]["decision"] and "chosen" in path[2]["decision"]
    assert rep["random_effects"]["structure"] == "intercepts" and rep["random_slopes"] == []
    assert "participant" in rep["zero_variance"] and "participant" in rep["warning"]


def test_a_model_that_cannot_be_estimated_is_recorded_and_the_rule_goes_on():
    """When every trial has its own animation, the animation term has as many random effects
    as there are observations (lme4's check.nobs.vs.nRE): every model of the rule is 'not
    estimable', each is recorded with its reason, and the report is an error, not an exception."""
    ratings, _ = study(101, 12, "balanced")
    ratings = ratings.assign(animation=[f"A{i}" for i in range(len(ratings))])
    rep = lmm_by_rule(ratings, "valence", **ARGS)
    path = rep["random_effects"]["path"]
    assert [s["structure"] for s in path] == ["correlated", "uncorrelated", "intercepts"]
    assert all(s["error"].startswith("not estimable") and "animation" in s["error"] for s in path)
    assert rep["error"].startswith("not estimable") and rep["random_effects"]["structure"] is None


def test_a_random_slope_must_be_a_main_effect_column():
    """lmer refuses a slope that is not a main-effect column of the fixed effects, naming it
    and the columns it can take."""
    ratings, _ = study(101, 12, "balanced")
    with pytest.raises(ValueError, match=r"'v_condneutral:a_condmedium'.*v_condneutral, v_condpositive"):
        lmer(ratings, "valence", ["v_cond", "a_cond"], ["participant", "animation"], levels=LEVELS,
             interaction=("v_cond", "a_cond"), slopes=["v_condneutral:a_condmedium"])


@pytest.mark.parametrize("n", [12, 60])
def test_slopes_fit_is_a_minimum_in_every_direction(n):
    """The correlated-slopes fit (participants kept dense at 12, eliminated at 60): no step of
    1e-3 along any parameter lowers the REML criterion, and a diagonal at 0 stays there."""
    ratings, _ = study(205, n, "balanced")
    fit = lmer(ratings, "dominance", ["v_cond", "a_cond"], ["participant", "animation"], levels=LEVELS,
               interaction=("v_cond", "a_cond"), slopes=SLOPES)
    f0 = reml_deviance(fit.cross, fit.params)
    bounded = fit.cross.bounded
    for i in range(len(fit.params)):
        for step in (1e-3, -1e-3):
            probe = fit.params.copy()
            probe[i] += step
            if bounded[i] and probe[i] < 0:
                continue
            assert reml_deviance(fit.cross, probe) >= f0 - 1e-9
