"""A condition nobody saw, or a Godspeed scale nobody answered: those analyses are "not
estimable" with the reason, and the rest of the analysis runs (issue 22)."""
from __future__ import annotations

import dataclasses

import pytest

from analysis.pipeline import run_analysis
from analysis.simulate import simulate_study


@pytest.fixture(scope="module")
def results() -> dict:
    s = simulate_study(12, 31)
    ratings = s.ratings[s.ratings["v_cond"] != "positive"].reset_index(drop=True)
    godspeed = s.godspeed[s.godspeed["scale"] != "animacy"].reset_index(drop=True)
    return run_analysis(dataclasses.replace(s, ratings=ratings, godspeed=godspeed), ci="wald", boot_draws=20)


@pytest.mark.slow
def test_missing_condition_is_not_estimable_and_the_rest_runs(results):
    """No positive trials: the three v_cond ANOVAs are not estimable, naming the level; the
    a_cond ANOVAs, the Likert models and the LMMs still run; H1 is "not tested" by the paper's
    procedure and, in the LMM, its contrasts with positive are "not tested"."""
    analyses = results["vad"]["analyses"]
    for dv in ("valence", "arousal", "dominance"):
        a = analyses[f"{dv}~v_cond"]
        assert not a["anova"]["estimable"] and "['positive']" in a["anova"]["error"]
        assert analyses[f"{dv}~a_cond"]["anova"]["estimable"]
    assert all(not m.get("error") for m in results["likert"]["attention"].values())
    assert not results["mixed_models"]["lmm"]["valence"].get("error")
    h1 = results["hypotheses"]["H1"]
    assert h1["verdict"] == "not tested"
    lmm = {(c["lower"], c["higher"]): c for c in h1["lmm"]["contrasts"]}
    assert lmm[("negative", "positive")]["verdict"] == "not tested"
    assert lmm[("negative", "neutral")]["verdict"] != "not tested"
    assert any("not estimable" in e["result"] and "valence ~ v_cond" in e["target"] for e in results["log"])


@pytest.mark.slow
def test_missing_scale_is_not_estimable_and_the_rest_runs(results):
    """No animacy answers: its reliability and models are not estimable, anthropomorphism's are
    fitted, and H3 names the two untested animacy contrasts (so it is not "supported")."""
    rel = {(r["scale"], r["group"]): r for r in results["godspeed"]["reliability"]}
    assert not rel[("animacy", "all")]["estimable"] and rel[("anthropomorphism", "all")]["estimable"]
    assert results["godspeed"]["models"]["animacy"]["group"].get("error")
    assert not results["godspeed"]["models"]["anthropomorphism"]["group"].get("error")
    assert not results["mixed_models"]["clmm"]["godspeed"]["anthropomorphism"].get("error")
    h3 = results["hypotheses"]["H3"]
    untested = [c for c in h3["contrasts"] if c["verdict"] == "not tested"]
    assert {c["scale"] for c in untested} == {"animacy"} and len(untested) == 2
    assert h3["verdict"] != "supported" and "None" not in h3["statement"]
