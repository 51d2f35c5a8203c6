"""Degenerate and incomplete data through the whole ``analyze`` command: a model that cannot be
estimated says so ("not estimable: <reason>") in results.json, the tables (CSV and LaTeX) and
report.html, and the rest of the analysis goes on; every participant left out is named."""
from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import pytest
from django.core.management import call_command

from analysis import ordinal
from analysis.io import write_study_dir
from analysis.simulate import simulate_study

N = 8


def _run(data, base: Path, name: str) -> tuple[Path, dict]:
    """Write ``data`` as an export, run ``manage.py analyze`` on it, return (out, results)."""
    study = write_study_dir(data, base / f"{name}-study")
    out = base / f"{name}-out"
    call_command("analyze", "--input", str(study), "--out", str(out), "--ci", "wald",
                 "--boot-draws", "200", "--jobs", "2")
    return out, json.loads((out / "results.json").read_text(encoding="utf-8"))


def _texts(out: Path, table: str) -> tuple[str, str, str]:
    return ((out / "tables" / f"{table}.csv").read_text(), (out / "tables" / f"{table}.tex").read_text(),
            html.unescape((out / "report.html").read_text()))


@pytest.fixture(scope="module")
def degenerate(tmp_path_factory) -> tuple[Path, dict]:
    """One study with several independent degeneracies (each test checks one):
    valence constant; dominance rising by the same amount per v_cond level for everyone
    (singular covariance over v_cond, zero residual over a_cond); emotion always 4; attention 1
    for negative and 5 otherwise (separation on v_cond); every anthropomorphism score 3; every
    participant female."""
    data = simulate_study(N, seed=11)
    r = data.ratings
    r["valence"] = 0.5
    u = r["participant"].map({p: (k + 1) / (N + 1) for k, p in enumerate(sorted(r["participant"].unique()))})
    v = r["v_cond"].map({"negative": 0, "neutral": 1, "positive": 2})
    r["dominance"] = 0.3 + 0.1 * u * v
    r["emotion"] = 4
    r["attention"] = np.where(r["v_cond"] == "negative", 1, 5)
    g = data.godspeed
    g.loc[g["scale"] == "anthropomorphism", "score"] = 3
    data.participants["sex"] = "F"
    return _run(data, tmp_path_factory.mktemp("degenerate"), "degenerate")


def test_constant_valence_is_not_estimable_and_the_rest_goes_on(degenerate):
    """Valence constant: both valence ANOVAs are "not estimable: zero variance" in
    results.json, vad_anova.csv/.tex and the HTML (no TypeError in the figures); H1 is not
    tested, with the reason; arousal's ANOVAs are still computed."""
    out, res = degenerate
    for factor in ("v_cond", "a_cond"):
        an = res["vad"]["analyses"][f"valence~{factor}"]["anova"]
        assert an["estimable"] is False and an["reason"] == "zero variance" and an["F"] is None
    assert res["vad"]["analyses"]["arousal~v_cond"]["anova"]["estimable"] is True
    assert res["hypotheses"]["H1"]["verdict"] == "not tested"      # was "not supported" (issue 22)
    assert res["hypotheses"]["H1"]["lmm"]["verdict"] == "not tested"
    assert all(c["verdict"] == "not tested" and "zero variance" in c["reason"]
               for c in res["hypotheses"]["H1"]["contrasts"])
    csv, tex, page = _texts(out, "vad_anova")
    for text in (csv, tex, page):
        assert "zero variance" in text
    assert "not estimable: zero variance" in page and "not estimable: zero variance" in tex
    assert (out / "figures" / "box_valence_by_v_cond.png").stat().st_size > 0


def test_singular_covariance_and_zero_residual(degenerate):
    """Dominance's level differences lie on a line: Mauchly's test is "not estimable:
    singular covariance" and the GG correction is applied; over a_cond every participant's
    means are equal, so that ANOVA is "not estimable: zero residual variance"."""
    out, res = degenerate
    by_v = res["vad"]["analyses"]["dominance~v_cond"]["anova"]
    assert by_v["estimable"] and by_v["mauchly_estimable"] is False and by_v["correction"] == "GG"
    by_a = res["vad"]["analyses"]["dominance~a_cond"]["anova"]
    assert by_a["estimable"] is False and by_a["reason"] == "zero residual variance"
    csv, tex, page = _texts(out, "vad_assumptions")
    assert "singular covariance" in tex and "singular covariance" in page
    assert "not estimable: zero residual variance" in _texts(out, "vad_anova")[1]


def test_one_response_level_is_not_estimable(degenerate):
    """Emotion always 4: both emotion models are "not estimable: one response level" in
    results.json, likert_olr/likert_contrasts/likert_fit and the HTML (no KeyError)."""
    out, res = degenerate
    for factor in ("v_cond", "a_cond"):
        m = res["likert"]["emotion"][factor]
        assert m["estimable"] is False and m["reason"] == "one response level"
    for table in ("likert_olr", "likert_contrasts", "likert_fit"):
        csv, tex, page = _texts(out, table)
        assert "one response level" in csv and "not estimable: one response level" in tex
    assert "not estimable: one response level" in page


def test_separation_is_not_estimable(degenerate):
    """Attention 1 for every negative trial and 5 otherwise: attention ~ v_cond is "not
    estimable: separation"; attention ~ a_cond is still fitted."""
    out, res = degenerate
    assert res["likert"]["attention"]["v_cond"]["reason"] == "separation"
    assert res["likert"]["attention"]["a_cond"]["estimable"] is True
    csv, tex, page = _texts(out, "likert_olr")
    assert "not estimable: separation" in tex and "not estimable: separation" in page


def test_identical_godspeed_scores(degenerate):
    """Every anthropomorphism score 3: its alpha is "not estimable: zero variance" (no
    TypeError in the report), its models have one response level; animacy is analysed."""
    out, res = degenerate
    alpha = [x for x in res["godspeed"]["reliability"] if x["scale"] == "anthropomorphism"]
    assert all(x["alpha"] is None and x["reason"] == "zero variance" for x in alpha)
    assert res["godspeed"]["models"]["anthropomorphism"]["group"]["reason"] == "one response level"
    assert res["godspeed"]["models"]["animacy"]["group"]["estimable"] is True
    csv, tex, page = _texts(out, "godspeed_alpha")
    assert "not estimable: zero variance" in tex and "zero variance" in csv
    assert "Cronbach's alpha of anthropomorphism is not estimable: zero variance" in page
    assert "not estimable: one response level" in _texts(out, "godspeed_olr")[1]


def test_one_predictor_level(degenerate):
    """Every participant female: the sex models are "not estimable: one predictor level"."""
    out, res = degenerate
    assert res["godspeed"]["models"]["animacy"]["sex"]["reason"] == "one predictor level"
    assert "not estimable: one predictor level" in _texts(out, "godspeed_fit")[1]


def test_all_ratings_identical(tmp_path):
    """Every slider and Likert answer the same: all six ANOVAs and all four Likert models are
    not estimable, and the report is still written, saying so."""
    data = simulate_study(N, seed=12)
    for col in ("valence", "arousal", "dominance"):
        data.ratings[col] = 0.5
    data.ratings["attention"] = 3
    data.ratings["emotion"] = 3
    out, res = _run(data, tmp_path, "flat")
    assert all(not a["anova"]["estimable"] for a in res["vad"]["analyses"].values())
    assert all(not m["estimable"] for ms in res["likert"].values() for m in ms.values())
    page = html.unescape((out / "report.html").read_text())
    assert page.count("not estimable: zero variance") >= 6
    assert res["godspeed"]["models"]["animacy"]["group"]["estimable"] is True


def test_no_convergence(tmp_path, monkeypatch):
    """An ordinal fit that does not converge (one Newton iteration allowed) is "not estimable:
    no convergence" everywhere, and the ANOVAs still run."""
    monkeypatch.setattr(ordinal, "MAX_ITER", 1)
    out, res = _run(simulate_study(N, seed=13), tmp_path, "noconv")
    assert res["likert"]["attention"]["v_cond"]["reason"] == "no convergence"
    assert res["godspeed"]["models"]["animacy"]["group"]["reason"] == "no convergence"
    assert all(a["anova"]["estimable"] for a in res["vad"]["analyses"].values())
    assert "not estimable: no convergence" in _texts(out, "likert_fit")[1]
    assert "not estimable: no convergence" in html.unescape((out / "report.html").read_text())


@pytest.fixture(scope="module")
def incomplete(tmp_path_factory) -> tuple[Path, dict]:
    """S0001 completed with 9 of 18 trials; S0002 has no ratings; S0003 has no Part C."""
    data = simulate_study(N, seed=14)
    r = data.ratings
    data.ratings = r[~((r["participant"] == "S0001") & (r["trial"] > 9)) & (r["participant"] != "S0002")] \
        .reset_index(drop=True)
    g = data.godspeed
    data.godspeed = g[~((g["participant"] == "S0003") & (g["part"] == "C"))].reset_index(drop=True)
    return _run(data, tmp_path_factory.mktemp("incomplete"), "incomplete")


def test_incomplete_participants_are_named(incomplete):
    """The log names the participant with 9 of 18 trials, the one with no ratings and the one
    with no Part C, each with what was done; the HTML lists them."""
    out, res = incomplete
    log = {(x["check"], x["target"]): x for x in res["log"]}
    assert log["complete data (Part B)", "participant S0001"]["result"] == "9 of 18 trials"
    assert log["complete data (Part B)", "participant S0002"]["result"] == "no Part B ratings"
    gap = log["complete data (Godspeed)", "participant S0003"]
    assert "designed_post, generated_post (Part C)" in gap["result"]
    page = html.unescape((out / "report.html").read_text())
    for pid in ("S0001", "S0002", "S0003"):
        assert f"participant {pid}" in page


def test_counts_agree(incomplete):
    """The header's count is the demographics table's; each analysis states its own n: 7
    participants in Part B, 30 Godspeed questionnaires of 32 in the group models."""
    out, res = incomplete
    assert res["n_participants"] == res["demographics"]["n"] == N
    assert res["counts"]["part_b"] == N - 1
    assert res["counts"]["godspeed_questionnaires"] == 4 * N - 2
    assert all(a["n"] == N - 1 for a in res["vad"]["analyses"].values())
    assert res["godspeed"]["models"]["animacy"]["group"]["n"] == 4 * N - 2
    assert res["likert"]["attention"]["v_cond"]["n_participants"] == N - 1
    page = html.unescape((out / "report.html").read_text())
    assert f"{N} participants analysed: {N - 1} with Part B ratings, {N} with Godspeed answers" in page


def test_few_clusters_warn(incomplete):
    """Clustered SEs on fewer than 20 participants give a WARNING in the log and the report."""
    out, res = incomplete
    warns = [x for x in res["log"] if x["check"] == "clusters for the clustered SEs"]
    assert len(warns) == 4 + 2 * 3 - 0 and all(x["decision"].startswith("WARNING") for x in warns)
    assert res["likert"]["emotion"]["a_cond"]["clustered"]["warning"].startswith("only 7 clusters")
    assert "Participant-clustered SEs rest on fewer than 20 participants" in html.unescape((out / "report.html").read_text())
