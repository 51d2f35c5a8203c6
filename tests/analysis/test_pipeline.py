"""run_analysis and run_vad: the whole analysis on a small synthetic study, as one JSON dict."""
from __future__ import annotations

import dataclasses

import json

import numpy as np
import pandas as pd
import pytest

from analysis.data import A_LEVELS, GODSPEED_ITEMS, StudyData, V_LEVELS
from analysis.pipeline import SCHEMA_VERSION, run_analysis, run_vad


def _ratings(n: int, seed: int) -> pd.DataFrame:
    """18 trials per participant (2 per v_cond x a_cond cell) with valence rising with v_cond
    and arousal with a_cond."""
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(n):
        offset = rng.normal(0, 0.05, 3)
        for vi, v in enumerate(V_LEVELS):
            for ai, a in enumerate(A_LEVELS):
                for _ in range(2):
                    rows.append({"participant": f"P{p:02d}", "v_cond": v, "a_cond": a,
                                 "valence": np.clip(0.4 + 0.1 * vi + offset[0] + rng.normal(0, .12), 0, 1),
                                 "arousal": np.clip(0.4 + 0.1 * ai + offset[1] + rng.normal(0, .12), 0, 1),
                                 "dominance": np.clip(0.45 + offset[2] + rng.normal(0, .12), 0, 1),
                                 "attention": int(np.clip(round(3 + ai * 0.5 + rng.normal(0, 1)), 1, 5)),
                                 "emotion": int(np.clip(round(3 + rng.normal(0, 1)), 1, 5))})
    return pd.DataFrame(rows)


def _godspeed(n: int, seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(n):
        trait = rng.normal(3, 0.6)
        for part in ("A", "C"):
            for st in ("designed", "generated"):
                for scale, items in GODSPEED_ITEMS.items():
                    for item in items:
                        rows.append({"participant": f"P{p:02d}", "part": part, "set": st,
                                     "scale": scale, "item": item,
                                     "score": int(np.clip(round(trait + rng.normal(0, .7)), 1, 5))})
    return pd.DataFrame(rows)


def _study(n: int = 12, seed: int = 0) -> StudyData:
    participants = pd.DataFrame({"participant": [f"P{p:02d}" for p in range(n)],
                                 "sex": ["F" if p % 2 else "M" for p in range(n)]})
    return StudyData(participants=participants, ratings=_ratings(n, seed),
                     godspeed=_godspeed(n, seed + 1), simulated=True, protocol_version="1")


@pytest.fixture(scope="module")
def results() -> dict:
    return run_analysis(_study(), ci="wald")


def test_results_are_json_with_the_documented_keys(results):
    """The result survives a JSON round trip unchanged and has the schema's top-level keys."""
    assert json.loads(json.dumps(results)) == results
    assert results["schema_version"] == SCHEMA_VERSION
    assert {"vad", "hypotheses", "godspeed", "likert", "log", "simulated", "n_participants",
            "ci_method"} <= set(results)
    assert set(results["vad"]["analyses"]) == {f"{dv}~{f}" for dv in ("valence", "arousal", "dominance")
                                               for f in ("v_cond", "a_cond")}
    assert set(results["godspeed"]["models"]["animacy"]) == {"group", "phase", "sex"}
    assert set(results["likert"]) == {"attention", "emotion"}
    assert results["simulated"] is True and results["ci_method"] == "wald"


def test_log_records_every_assumption_check(results):
    """The log has {check, target, result, decision} entries for outliers, normality, sphericity,
    the post hoc rule (six pairs each), reliability and proportional odds."""
    log = results["log"]
    assert all(set(e) == {"check", "target", "result", "decision"} for e in log)
    checks = [e["check"] for e in log]
    for name in ("outliers", "normality", "sphericity", "post hoc rule"):
        assert sum(c.startswith(name) for c in checks) == 6
    assert sum(c.startswith("reliability") for c in checks) == 2
    assert any(c.startswith("proportional odds") for c in checks)


def test_hypotheses_follow_the_post_hoc_tests(results):
    """Each H1/H2 verdict agrees with its post hoc test (or says why there was none), and H3 is
    stated from the designed-generated contrasts."""
    for name in ("H1", "H2"):
        h = results["hypotheses"][name]
        analysis = results["vad"]["analyses"][f"{h['dv']}~{h['factor']}"]
        for c in h["contrasts"]:
            if not analysis["posthoc_run"]:
                assert c["verdict"] == "not tested"
                continue
            test = next(t for t in analysis["posthoc"] if (t["group1"], t["group2"]) == (c["lower"], c["higher"]))
            expected = "unresolved" if test["p_adj"] >= 0.05 else \
                ("supported" if test["estimate"] < 0 else "contradicted")
            assert c["verdict"] == expected
        assert h["statement"].startswith(name)
    assert results["hypotheses"]["H3"]["statement"].startswith("H3")


def test_likert_models_report_naive_and_clustered(results):
    """Each Likert model has clm's tables and a clustered version over the participants."""
    rep = results["likert"]["attention"]["a_cond"]
    assert rep["reference"] == "low" and [c["level"] for c in rep["coefficients"]] == ["medium", "high"]
    assert rep["clustered"]["n_clusters"] == 12
    assert len(rep["contrasts"]) == 3 and rep["contrasts"][0]["contrast"] == "low - medium"


def test_participant_missing_a_level_is_dropped_and_named():
    """A participant with no trial in one v_cond level is dropped from the v_cond ANOVAs (and
    only those), and the log names them and why."""
    study = _study()
    r = study.ratings
    study.ratings = r[~((r["participant"] == "P03") & (r["v_cond"] == "neutral"))]
    out = run_vad(study.ratings)
    assert out["analyses"]["valence~v_cond"]["anova"]["n"] == 11
    assert out["analyses"]["valence~a_cond"]["anova"]["n"] == 12
    assert "P03" not in out["analyses"]["valence~v_cond"]["participants"]
    dropped = [d for d in out["dropped"] if d["participant"] == "P03"]
    assert {d["factor"] for d in dropped} == {"v_cond"} and "neutral" in dropped[0]["reason"]
    assert any("P03" in e["result"] for e in out["log"] if e["check"] == "complete cases")


def test_bad_input_is_a_clear_error():
    """An unknown level, a missing column, too few participants and an unknown ci are errors
    that name the problem."""
    study = _study(n=4)
    bad = study.ratings.copy()
    bad.loc[0, "v_cond"] = "very positive"
    with pytest.raises(ValueError, match="unknown level"):
        run_vad(bad)
    with pytest.raises(ValueError, match="missing column"):
        run_vad(study.ratings.drop(columns="dominance"))
    two = study.ratings[study.ratings["participant"].isin(["P00", "P01"])]
    with pytest.raises(ValueError, match="at least 3"):
        run_analysis(dataclasses.replace(study, ratings=two))
    # run_vad alone (the power engine) reports each analysis as not estimable instead
    assert all(not a["anova"]["estimable"] and "fewer than 3" in a["anova"]["error"]
               for a in run_vad(two)["analyses"].values())
    with pytest.raises(ValueError, match="ci must be"):
        run_analysis(study, ci="bootstrap")


def test_invalid_ratings_and_mixed_protocols_are_refused():
    """A missing or out-of-range slider value (which a mean would silently skip) and rows from
    two protocol versions are errors, not numbers."""
    study = _study(n=4)
    bad = study.ratings.copy()
    bad.loc[5, "arousal"] = np.nan
    with pytest.raises(ValueError, match=r"'arousal' must be a number in \[0, 1\].*row\(s\) \[5\]"):
        run_vad(bad)
    bad.loc[5, "arousal"] = 1.5
    with pytest.raises(ValueError, match="arousal"):
        run_vad(bad)
    study.ratings = study.ratings.assign(protocol_version=["1", "2"] * (len(study.ratings) // 2))
    with pytest.raises(ValueError, match="several protocol versions"):
        run_analysis(study)


def test_fast_path_equals_the_tidy_functions():
    """run_vad's numbers (numpy fast path) equal participant_means + rm_anova + the paired
    t-tests on tidy frames, and pingouin's rm_anova, for every rating x factor pair."""
    import pingouin as pg

    from analysis.aggregate import participant_means
    from analysis.anova import rm_anova
    from analysis.posthoc import pairwise_paired_t
    ratings = _ratings(10, seed=4)
    out = run_vad(ratings)
    for factor, levels in (("v_cond", V_LEVELS), ("a_cond", A_LEVELS)):
        means = participant_means(ratings, factor)
        for dv in ("valence", "arousal", "dominance"):
            fast = out["analyses"][f"{dv}~{factor}"]
            tidy = rm_anova(means, dv, factor, levels=levels)
            for key in ("F", "p", "ges", "gg_epsilon", "W", "mauchly_p"):
                assert fast["anova"][key] == pytest.approx(tidy[key], rel=1e-12)
            ref = pg.rm_anova(means, dv=dv, within=factor, subject="participant")
            assert fast["anova"]["F"] == pytest.approx(ref["F"].iloc[0], rel=1e-10)
            tests = pairwise_paired_t(means, dv, factor, levels=levels)
            for a, b in zip(fast["posthoc"], tests):
                assert a["t"] == pytest.approx(b["t"], rel=1e-12)


def test_godspeed_half_point_medians_and_models():
    """Six animacy items can give a median of 3.5: it is kept (not rounded), counted, stated
    in the log, and is its own response level of the animacy models; the group model's
    reference is designed_pre and its Tukey family has the 6 pairs of 4 groups."""
    from analysis.godspeed import medians, run_godspeed
    study = _study()
    g = study.godspeed.copy()
    rows = (g["participant"] == "P00") & (g["part"] == "A") & (g["set"] == "designed") & (g["scale"] == "animacy")
    g.loc[rows, "score"] = [3, 3, 3, 4, 4, 4]
    med = medians(g)
    pick = med[(med.participant == "P00") & (med.group == "designed_pre") & (med.scale == "animacy")]
    assert pick["median"].tolist() == [3.5]
    out = run_godspeed(g, study.participants, ci="wald")
    assert out["half_points"]["count"] >= 1 and 3.5 in out["half_points"]["levels"]
    assert any(e["check"] == "half-point medians" for e in out["log"])
    model = out["models"]["animacy"]["group"]
    assert "3.5" in model["response_levels"]
    assert model["reference"] == "designed_pre" and len(model["contrasts"]) == 6
    assert [c["name"] for c in model["coefficients"]] == ["groupgenerated_pre", "groupdesigned_post",
                                                          "groupgenerated_post"]


def test_godspeed_bad_input_is_a_clear_error():
    """A score outside 1-5, an unknown part or item, and a participant without a sex are
    errors naming the column and rows."""
    from analysis.godspeed import run_godspeed, with_groups
    study = _study(n=4)
    bad = study.godspeed.copy()
    bad.loc[3, "score"] = 7
    with pytest.raises(ValueError, match=r"'score' must be an integer 1-5.*\[3\]"):
        with_groups(bad)
    bad = study.godspeed.copy()
    bad.loc[0, "part"] = "B"
    with pytest.raises(ValueError, match="'part'"):
        with_groups(bad)
    bad = study.godspeed.copy()
    bad.loc[0, "item"] = "happy_sad"
    with pytest.raises(ValueError, match="happy_sad"):
        with_groups(bad)
    with pytest.raises(ValueError, match="P03"):
        run_godspeed(study.godspeed, study.participants.iloc[:3], ci="wald")


def test_likert_unobserved_response_is_left_out_and_logged():
    """When nobody answered 1, the Likert model has four response levels (three thresholds)
    and the log says the level was left out."""
    from analysis.likert import run_likert
    ratings = _ratings(6, seed=2)
    ratings["emotion"] = ratings["emotion"].clip(lower=2)
    out = run_likert(ratings, ci="wald")
    rep = out["models"]["emotion"]["v_cond"]
    assert rep["response_levels"] == ["2", "3", "4", "5"] and len(rep["thresholds"]) == 3
    assert any(e["check"] == "response levels" and "emotion ~ v_cond" == e["target"] for e in out["log"])
