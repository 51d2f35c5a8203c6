"""The mixed models inside analyze: results.json's mixed_models block, H3 resting on the CLMM,
the equivalence bound as a setting, the report's tables, the command's options."""
from __future__ import annotations

import json

import pytest
from django.core.management import CommandError, call_command

from analysis.clmm import clmm_report
from analysis.godspeed import medians as godspeed_medians
from analysis.godspeed_items import laplace_why
from analysis.mixed import GODSPEED_NAGQ_WHY, MIN_CLUSTERS, run_mixed
from analysis.pipeline import SCHEMA_VERSION, run_analysis
from analysis.report_mixed import mixed_tables
from analysis.simulate import simulate_study, write_simulated_study
from analysis.tables import fmt_num


@pytest.fixture(scope="module")
def study():
    return simulate_study(24, seed=5)


@pytest.fixture(scope="module")
def results(study):
    return run_analysis(study, ci="wald")


def test_results_hold_the_mixed_models(results):
    """results.json (schema 2.0) holds the CLMMs of both Likert items (crossed participant and
    animation intercepts, Laplace) and both Godspeed scales (medians, AGQ-10; items, crossed
    participant and item intercepts, Laplace), the LMMs and two-way ANOVAs of the three sliders,
    and the TOST per scale and phase."""
    assert SCHEMA_VERSION == "2.0" and results["schema_version"] == "2.0"
    mm = results["mixed_models"]
    assert mm["settings"] == {"nagq": 1, "godspeed_nagq": 10, "godspeed_nagq_why": GODSPEED_NAGQ_WHY,
                              "likert_method": "Laplace", "godspeed_items_method": "Laplace",
                              "godspeed_items_why": laplace_why(),
                              "equivalence_bound": 0.5, "lmm_df": "Satterthwaite", "n_participants": 24}
    assert set(mm["clmm"]["likert"]) == {"attention", "emotion"}
    assert set(mm["clmm"]["godspeed"]) == set(mm["clmm"]["godspeed_sex"]) == {"anthropomorphism", "animacy"}
    assert mm["clmm"]["godspeed_sex"]["animacy"]["coefficients"][0]["term"] == "sex"
    for rep in mm["clmm"]["likert"].values():
        assert rep["random_intercept_sd"] > 0 and rep["loglik"] < 0 and rep["nagq"] == 1
        assert [e["group"] for e in rep["random_effects"]] == ["participant", "animation"]
    assert set(mm["clmm"]["godspeed_items"]) == {"anthropomorphism", "animacy"}
    for rep in mm["clmm"]["godspeed_items"].values():
        assert rep["formula"] == "score ~ group + (1 | participant) + (1 | item)" and rep["nagq"] == 1
        assert [e["group"] for e in rep["random_effects"]] == ["participant", "item"]
        assert rep["n_groups"] == 24 and rep["loglik"] < 0
    for rep in mm["clmm"]["godspeed"].values():      # AGQ by default (issue 22)
        assert rep["random_intercept_sd"] > 0 and rep["loglik"] < 0 and rep["nagq"] == 10
    assert set(mm["lmm"]) == set(mm["anova2"]) == {"valence", "arousal", "dominance"}
    assert all(len(r["fixed_effects"]) == 9 for r in mm["lmm"].values())
    assert all([e["effect"] for e in r["effects"]] == ["v_cond", "a_cond", "v_cond:a_cond"]
               for r in mm["anova2"].values())
    assert len(mm["equivalence"]["tests"]) == 4
    json.dumps(results, allow_nan=False)


def test_h3_verdict_rests_on_the_mixed_model(results):
    """H3's contrasts are the item-level CLMM's designed - generated contrasts within each phase
    (both scales fitted here), its verdict follows their Tukey p, the naive and clustered
    results sit beside each (labelled), and the log says which one the verdict uses and why."""
    h3 = results["hypotheses"]["H3"]
    assert h3["basis"] == "clmm"
    assert all(m["model"].startswith("item-level CLMM") for m in h3["models"].values())
    mixed = {(s, c["contrast"]): c for s, rep in results["mixed_models"]["clmm"]["godspeed_items"].items()
             for c in rep["emmeans"]["group"]["contrasts"]}
    naive = {(s, c["contrast"]): c for s, m in results["godspeed"]["models"].items()
             for c in m["group"]["contrasts"]}
    assert len(h3["contrasts"]) == 4
    for c in h3["contrasts"]:
        m = mixed[(c["scale"], c["contrast"])]
        assert c["p_adj"] == m["p_adj"] and c["z"] == m["z"]
        assert c["verdict"] == ("difference detected" if m["p_adj"] < 0.05 else "no difference detected")
        assert c["naive"]["z"] == naive[(c["scale"], c["contrast"])]["z"]
        assert c["clustered"]["se"] != c["naive"]["se"]
    detected = sum(c["verdict"] == "difference detected" for c in h3["contrasts"])
    assert h3["verdict"] == ("supported" if not detected else "not supported" if detected == 4
                             else "partly supported")
    assert "naive z" in h3["statement"] and "clustered z" in h3["statement"] and "mixed z" in h3["statement"]
    basis = [e for e in results["log"] if e["check"] == "H3 basis"]
    assert len(basis) == 1 and basis[0]["decision"].startswith("the verdict uses the cumulative link mixed model")


def test_equivalence_bound_is_a_setting(study):
    """run_analysis(equivalence_bound=...) reaches every TOST and the settings; a bound that is
    not positive, or nAGQ < 1, is refused before any work; nAGQ > 1 for the Likert CLMMs, whose
    animation intercept is crossed, leaves them at Laplace and the log says so."""
    res = run_analysis(study, ci="wald", equivalence_bound=1.5, nagq=3)
    assert res["mixed_models"]["settings"]["equivalence_bound"] == 1.5
    assert all(t["bound"] == 1.5 for t in res["mixed_models"]["equivalence"]["tests"])
    assert res["mixed_models"]["clmm"]["likert"]["attention"]["nagq"] == 1
    assert any(e["check"] == "quadrature (nAGQ)" and "nAGQ = 3" in e["result"] for e in res["log"])
    with pytest.raises(ValueError, match="equivalence bound"):
        run_analysis(study, equivalence_bound=0)
    with pytest.raises(ValueError, match="nAGQ"):
        run_analysis(study, nagq=0)


def test_mixed_tables_show_results_json(results):
    """The report's mixed-model tables are formatted from results.json: the CLMM coefficients
    cell by cell, the contrast table with the naive and clustered columns, one row per TOST."""
    tables = mixed_tables(results)
    assert set(tables) == {"mixed_clmm", "mixed_contrasts", "godspeed_mixed_contrasts", "mixed_lmm",
                           "mixed_variance", "vad_anova2", "h3_equivalence"}
    rep = results["mixed_models"]["clmm"]["likert"]["attention"]
    rows = tables["mixed_clmm"].rows
    for k, c in enumerate(rep["coefficients"]):
        assert rows[k][3:6] == [fmt_num(c["estimate"]), fmt_num(c["se"]), fmt_num(c["z"])]
    assert "p (naive)" in tables["mixed_contrasts"].header and "p (clust.)" in tables["mixed_contrasts"].header
    # the Godspeed table H3 rests on: one row per group contrast of each scale, mixed p first,
    # for the item-level models (H3's here) and the median models
    g = tables["godspeed_mixed_contrasts"]
    assert sum(raw.get("factor") == "group" and raw["model"] == "items" for raw in g.raw) == 12
    assert sum(raw.get("factor") == "group" and raw["model"] == "medians" for raw in g.raw) == 12
    # the between-subject sex effect too, its naive and clustered z beside the mixed one
    sex = [raw for raw in g.raw if raw.get("factor") == "sex"]
    naive = {c["contrast"]: c for c in results["godspeed"]["models"]["animacy"]["sex"]["contrasts"]}
    assert sex and all(raw["naive_z"] == naive[raw["contrast"]]["z"] for raw in sex if raw["dv"] == "animacy")
    h3 = {(c["scale"], c["contrast"]): c for c in results["hypotheses"]["H3"]["contrasts"]}
    for raw in g.raw:
        c = h3.get((raw["dv"], raw["contrast"]))
        if c is not None and raw["model"] == "items":
            assert raw["p_adj"] == c["p_adj"] and raw["naive_z"] == c["naive"]["z"]
            assert raw["clustered_z"] == c["clustered"]["z"]
    assert len(tables["h3_equivalence"].rows) == 4


def test_few_clusters_warned_and_unestimable_models_said(study):
    """Fewer than 20 participants: the log warns; a constant slider makes its LMM and two-way
    ANOVA "not estimable" while the other models are still fitted."""
    ratings = study.ratings[study.ratings["participant"].isin(sorted(study.ratings["participant"].unique())[:8])]
    med = godspeed_medians(study.godspeed)
    med = med[med["participant"].isin(ratings["participant"].unique())]
    out = run_mixed(ratings.assign(dominance=0.5), med)
    assert any(e["check"] == "number of clusters" and str(MIN_CLUSTERS) in e["result"] for e in out["log"])
    assert out["lmm"]["dominance"]["error"].startswith("not estimable: zero variance")
    assert out["anova2"]["dominance"]["error"].startswith("not estimable: zero variance")
    assert "error" not in out["lmm"]["valence"] and "error" not in out["clmm"]["likert"]["attention"]
    table = mixed_tables({"mixed_models": out, "likert": {}, "godspeed": {}})["mixed_lmm"]
    assert any(row[1].startswith("not estimable") for row in table.rows)


def test_clmm_separation_not_estimable(study):
    """A response that separates perfectly by a factor level has no finite estimate: the CLMM
    report says "not estimable" (no traceback)."""
    r = study.ratings.copy()
    r["attention"] = (r["v_cond"] == "positive").map({True: 5, False: 1})
    rep = clmm_report(r, "attention", ["v_cond", "a_cond"], levels={"v_cond": ["negative", "neutral", "positive"],
                                                                     "a_cond": ["low", "medium", "high"]})
    assert rep["error"].startswith("not estimable")


def test_analyze_command_options(tmp_path):
    """analyze --nagq and --equivalence-bound reach results.json; a bad value is a CommandError."""
    src = write_simulated_study(20, seed=9, out=tmp_path / "study")
    call_command("analyze", "--input", str(src), "--out", str(tmp_path / "out"), "--ci", "wald",
                 "--nagq", "5", "--equivalence-bound", "0.75", "--jobs", "1")
    res = json.loads((tmp_path / "out" / "results.json").read_text(encoding="utf-8"))
    assert res["mixed_models"]["settings"]["nagq"] == 5
    assert res["mixed_models"]["settings"]["equivalence_bound"] == 0.75
    assert "h3_equivalence" in res["report"]["tables"]
    md = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    assert "Repeated measures: mixed models" in md and "±0.75 scale points" in md
    with pytest.raises(CommandError, match="equivalence bound"):
        call_command("analyze", "--input", str(src), "--out", str(tmp_path / "bad"), "--equivalence-bound", "-1")
