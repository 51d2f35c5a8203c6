"""The report: every file written, numbers equal to results.json, simulated data said first."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from analysis import report as report_module
from analysis.io import StudyDataError
from analysis.report import SIMULATED_BANNER, analyze
from analysis.simulate import write_simulated_study

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> tuple[Path, dict]:
    """One report of a simulated study of 12 participants."""
    base = tmp_path_factory.mktemp("report")
    study = write_simulated_study(12, seed=4, out=base / "study")
    analyze(study, base / "out", jobs=2, progress=False)
    results = json.loads((base / "out" / "results.json").read_text(encoding="utf-8"))
    return base / "out", results


def md_table(markdown: str, title: str) -> list[list[str]]:
    """The body rows of the Markdown table headed ``**title**``."""
    block = markdown.split(f"**{title}**", 1)[1].split("\n\n", 2)[1]
    lines = [ln for ln in block.splitlines() if ln.startswith("|")][2:]
    return [[c.strip() for c in ln.strip("|").split(" | ")] for ln in lines]


def html_table(page: str, name: str) -> list[list[str]]:
    """The body rows of the HTML table with id ``name``."""
    body = page.split(f'id="{name}"', 1)[1].split("<tbody>", 1)[1].split("</tbody>", 1)[0]
    return [re.findall(r"<td>(.*?)</td>", row) for row in body.split("</tr>") if "<td>" in row]


def test_every_file_is_written(written):
    """results.json, report.md, report.html, every table as CSV and LaTeX (a booktabs
    longtable), every figure as PNG, SVG and PDF."""
    out, results = written
    for name in ("results.json", "report.md", "report.html"):
        assert (out / name).stat().st_size > 0
    tables = results["report"]["tables"]
    assert {"vad_summary", "vad_anova", "vad_posthoc", "godspeed_olr", "likert_olr", "likert_contrasts",
            "godspeed_alpha", "log"} <= set(tables)
    for t in tables:
        assert (out / "tables" / f"{t}.csv").stat().st_size > 0
        tex = (out / "tables" / f"{t}.tex").read_text()
        assert "\\toprule" in tex and "\\midrule" in tex and "\\bottomrule" in tex and "\\begin{longtable}" in tex
    figures = results["report"]["figures"]
    assert len([f for f in figures if f.startswith("box_")]) == 6
    assert len([f for f in figures if f.startswith("qq_")]) == 6
    assert {"bars_godspeed_anthropomorphism", "bars_godspeed_animacy", "bars_attention", "bars_emotion",
            "prob_attention", "prob_emotion", "prob_godspeed_group", "prob_godspeed_phase",
            "prob_godspeed_sex"} <= set(figures)
    for f in figures:
        assert (out / "figures" / f"{f}.png").read_bytes()[:8] == PNG
        assert (out / "figures" / f"{f}.pdf").read_bytes()[:5] == b"%PDF-"
        assert (out / "figures" / f"{f}.svg").stat().st_size > 0
    assert not list(out.glob(".report-*")), "the scratch directory is removed"


def test_first_line_says_simulated(written):
    """On simulated data, the first line of report.md and the first thing in report.html say so."""
    out, results = written
    assert results["simulated"] is True
    assert (out / "report.md").read_text().splitlines()[0] == f"**{SIMULATED_BANNER}**"
    page = (out / "report.html").read_text()
    first = re.search(r"<body>\s*(<[^>]+>[^<]*)", page).group(1)
    assert "SIMULATED DATA" in first
    assert "SIMULATED DATA" in re.search(r"<title>(.*?)</title>", page).group(1)


def test_real_data_has_no_banner(written):
    """Without simulated data the report starts with its title, not the banner."""
    _, results = written
    real = dict(results, simulated=False)
    tables = report_module.all_tables(real)
    md = report_module._markdown(report_module._blocks(real, tables, {}), tables)
    assert md.splitlines()[0].startswith("# ") and "SIMULATED" not in md


def test_results_json_is_strict_and_versioned(written):
    """results.json has no NaN/Infinity, a schema version, the assumption log and demographics."""
    out, _ = written
    text = (out / "results.json").read_text()
    results = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert results["schema_version"] and results["log"]
    assert results["demographics"]["n"] == 12


def test_anova_numbers_equal_results(written):
    """Each ANOVA row of report.md and report.html shows n, F, p (APA: no leading zero), ges
    and its bootstrap CI of results.json."""
    out, results = written
    md_rows = md_table((out / "report.md").read_text(), "One-way repeated-measures ANOVAs")
    html_rows = html_table((out / "report.html").read_text(), "vad_anova")
    analyses = list(results["vad"]["analyses"].values())
    assert len(md_rows) == len(html_rows) == len(analyses) == 6
    for a, md, ht in zip(analyses, md_rows, html_rows):
        an = a["anova"]
        assert md[:3] == [a["rating"], a["factor"], str(a["n"])]
        assert md[3].endswith(f"= {an['F']:.2f}")
        assert md[5] == f"{an['ges']:.3f}"
        p = "< .001" if an["p_used"] < 0.001 else f"{an['p_used']:.3f}".removeprefix("0")
        assert md[4] == p
        ci = an["ges_ci"]
        assert md[6] == f"[{ci['conf_low']:.3f}, {ci['conf_high']:.3f}]"
        assert [c.replace("&lt;", "<").replace("&gt;", ">") for c in ht] == md


def test_summary_numbers_equal_results(written):
    """The summary table's means and SDs are results.json's, rounded to two decimals."""
    out, results = written
    rows = md_table((out / "report.md").read_text(), "Summary statistics for valence, arousal and dominance ratings")
    shown = {}
    rating = None
    for r in rows:
        rating = r[0] or rating
        shown[(rating, "v_cond", r[1].lower())] = (r[2], r[3])
        shown[(rating, "a_cond", r[4].lower())] = (r[5], r[6])
    for s in results["vad"]["summary"]:
        assert shown[(s["rating"], s["factor"], s["level"])] == (f"{s['mean']:.2f}", f"{s['sd']:.2f}")


def test_ordinal_numbers_equal_results(written):
    """Every coefficient row of the Attention/Emotion table is results.json's, clustered SEs included."""
    out, results = written
    rows = md_table((out / "report.md").read_text(), "Ordered logistic regression results for Attention and Emotion")
    expected = []
    for item, models in results["likert"].items():
        for factor, m in models.items():
            cl = {c["name"]: c for c in m["clustered"]["coefficients"]}
            for c in m["coefficients"]:
                expected.append((f"{c['term']}: {c['level']}", f"{c['estimate']:.2f}", f"{c['se']:.2f}",
                                 f"{c['z']:.2f}", f"({c['conf_low']:.2f}, {c['conf_high']:.2f})",
                                 f"{cl[c['name']]['se']:.2f}"))
    assert [(r[1], r[2], r[3], r[4], r[6], r[8]) for r in rows] == expected


def test_hypotheses_statements_are_in_the_report(written):
    """H1, H2 and H3 are stated in the report as results.json states them."""
    out, results = written
    md = (out / "report.md").read_text()
    for h in ("H1", "H2", "H3"):
        assert results["hypotheses"][h]["statement"] in md


def test_csv_holds_full_precision(written):
    """The CSV of a table carries the unrounded values of results.json."""
    out, results = written
    csv_text = (out / "tables" / "vad_anova.csv").read_text()
    first = next(iter(results["vad"]["analyses"].values()))["anova"]
    assert repr(first["F"]) in csv_text


def test_html_is_self_contained(written):
    """report.html loads nothing from elsewhere: every image is an embedded data URI."""
    out, results = written
    page = (out / "report.html").read_text()
    sources = re.findall(r'src="([^"]+)"', page)
    assert len(sources) == len(results["report"]["figures"])
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    assert not re.search(r'<link[^>]+href=|<script[^>]+src=', page)


def test_bad_input_writes_nothing(tmp_path):
    """A study that fails validation raises and leaves no report behind."""
    (tmp_path / "study").mkdir()
    with pytest.raises(StudyDataError):
        analyze(tmp_path / "study", tmp_path / "out", progress=False)
    assert not (tmp_path / "out" / "report.md").exists()


def test_failure_midway_keeps_the_previous_report(written, tmp_path, monkeypatch):
    """If drawing fails, the report directory holds no half-written files."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("previous")

    def broken(*args, **kwargs):
        raise RuntimeError("figure failed")
    monkeypatch.setattr(report_module, "all_figures", broken)
    _, results = written
    from analysis.simulate import simulate_study
    with pytest.raises(RuntimeError):
        report_module.write_report(simulate_study(3, 1), results, out)
    assert (out / "report.md").read_text() == "previous"
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]


def test_dropped_participant_is_named_in_the_report():
    """A participant missing a level is dropped from that ANOVA, and the report names them and why."""
    from analysis.pipeline import run_analysis
    from analysis.simulate import simulate_study
    data = simulate_study(6, seed=8)
    data.ratings = data.ratings[~((data.ratings["participant"] == "S0002")
                                  & (data.ratings["v_cond"] == "negative"))].reset_index(drop=True)
    results = dict(run_analysis(data, ci="wald"), demographics={})
    tables = report_module.all_tables(results)
    md = report_module._markdown(report_module._blocks(results, tables, {}), tables)
    assert "Participants dropped from an ANOVA (complete cases):" in md
    assert re.search(r"- S0002 \(valence ~ v_cond\): no valence rating in v_cond level\(s\) \['negative'\]", md)


def test_not_estimable_banner_lists_each_entry_once():
    """A model logged as not estimable by two checks appears once in the banner, in log order."""
    from analysis.report import not_estimable_entries
    log = [{"check": "ordinal model fit", "target": "animacy: median ~ group", "result": "not estimable: x"},
           {"check": "mixed ordinal model fit (clmm)", "target": "animacy: median ~ group", "result": "not estimable: x"},
           {"check": "repeated-measures ANOVA", "target": "valence ~ v_cond", "result": "not estimable: y"},
           {"check": "proportional odds (nominal_test LRT)", "target": "t", "result": "not estimable: z"}]
    assert not_estimable_entries(log) == ["animacy: median ~ group: not estimable: x",
                                          "valence ~ v_cond: not estimable: y"]
