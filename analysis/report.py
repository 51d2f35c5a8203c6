"""The report of one analysis: results.json, report.md, report.html, tables/, figures/.

``analyze(source, out)`` loads a study directory (or takes a ``StudyData``), runs
``analysis.pipeline.run_analysis`` and writes everything. Every number the report shows is
formatted from the results dict written to ``results.json`` (``analysis.report_tables`` builds
the tables from it), so the report and the JSON cannot disagree. The files are written into a
scratch directory first and moved into ``out`` at the end: a failed run leaves nothing half-written.
"""
from __future__ import annotations

import base64
import html
import json
import os
import shutil
import struct
import tempfile
import time
from pathlib import Path

from analysis.data import StudyData
from analysis.effect_sizes import DEFAULT_DRAWS
from analysis.equivalence import DEFAULT_BOUND
from analysis.figures import DPI, SCREEN_DPI, all_figures, sample_note
from analysis.io import load_study_dir
from analysis.mixed import GODSPEED_NAGQ
from analysis.pipeline import run_analysis
from analysis.report_tables import all_tables, demographics
from analysis.tables import Table

DEMO_STUDY = Path(__file__).resolve().parent.parent / "fixtures" / "demo_study"
SIMULATED_BANNER = ("SIMULATED DATA: every number below comes from a simulated study "
                    "(analysis.simulate), not from real participants.")

AUTHORS_CODING_BANNER = (
    "AUTHORS' CODING (--authors-coding): the ordinal models are fitted as the authors' R scripts "
    "fit them, to compare with the paper's tables: v_cond and a_cond as ordered factors "
    "(polynomial .L/.Q contrasts, which the paper labels as level effects; attention.R), and each "
    "Godspeed median recoded to its rank among the observed medians with ranks above 5 dropped "
    "(designed_vs_generated.R). See docs/analysis-vs-authors.md; the default analysis does neither.")

# Figure captions, as the paper's (keys: figure names from analysis.figures).
CAPTIONS = {
    "box": "Each participant's mean {dv} rating per level of {iv}: boxes, points, a line per "
           "participant; brackets show the Bonferroni-adjusted post hoc paired t-tests where the "
           "paper's rule ran them.",
    "qq": "Normal QQ plots of each participant's mean {dv} rating per level of {iv}, with "
          "Shapiro-Wilk's test.",
    "bars_godspeed": "Godspeed {scale}: the percentage of each response for every item and for "
                     "each participant's median, per group of animations.",
    "prob_godspeed": "Predicted probabilities of the Anthropomorphism (A) and Animacy (B) median "
                     "scores by {iv} (ordered logistic regression), with 95 % confidence intervals.",
    "bars_likert": "{item}: the percentage of each response per level of v_cond and of a_cond.",
    "prob_likert": "Predicted probabilities of the {item} score by valence (A) and arousal (B) "
                   "conditioning (ordered logistic regression), with 95 % confidence intervals.",
}


def _caption(name: str, results: dict | None = None) -> str:
    parts = name.split("_")
    if parts[0] in ("box", "qq"):
        dv, iv = parts[1], "_".join(parts[3:])
        text = CAPTIONS[parts[0]].format(dv=dv, iv=iv)
        analysis = (results or {}).get("vad", {}).get("analyses", {}).get(f"{dv}~{iv}")
        if parts[0] == "box" and analysis:
            text += f" n = {analysis['n']}; {sample_note(analysis['n'])}."
        return text
    if name.startswith("bars_godspeed_"):
        return CAPTIONS["bars_godspeed"].format(scale=parts[2].capitalize())
    if name.startswith("bars_"):
        return CAPTIONS["bars_likert"].format(item=parts[1].capitalize())
    if parts[1] == "godspeed":
        return CAPTIONS["prob_godspeed"].format(iv=parts[2])
    return CAPTIONS["prob_likert"].format(item=parts[1].capitalize())


def not_estimable_entries(log: list[dict]) -> list[str]:
    """"target: result" of each log entry saying a model is not estimable, once each (several
    checks may log the same model), in log order."""
    return list(dict.fromkeys(f"{x['target']}: {x['result']}" for x in log
                              if "not estimable" in x["result"] and not x["check"].startswith("proportional")))


def _blocks(results: dict, tables: dict[str, Table], figures: dict[str, Path]) -> list[tuple]:
    """The report as an ordered list of blocks: ("h1"|"h2"|"p"|"warn", text), ("table", name),
    ("figure", name), ("list", [texts]). Markdown and HTML are rendered from the same list."""
    b: list[tuple] = []
    r = results
    if r["simulated"]:
        b.append(("warn", SIMULATED_BANNER))
    b.append(("h1", "Emotional body language of a Pepper robot: analysis of the user study"))
    d = r.get("demographics", {})
    c = r.get("counts", {})
    detail = ""
    if c and (c["part_b"] != c["participants"] or c["godspeed"] != c["participants"]):
        detail = (f": {c['part_b']} with Part B ratings, {c['godspeed']} with Godspeed answers; "
                  "the log below names each participant left out of an analysis and why")
    b.append(("p", f"{r['n_participants']} participants analysed{detail} (protocol version "
                   f"{r['protocol_version']}; results schema {r['schema_version']}; "
                   f"95 % confidence intervals of the ordinal models by {r['ci_method']}"
                   f"{' likelihood' if r['ci_method'] == 'profile' else ''})."))
    if r.get("settings", {}).get("authors_coding"):
        b.append(("warn", AUTHORS_CODING_BANNER))
    if d:
        b.append(("table", "demographics"))
    if r["notes"]:
        b.append(("p", "Stated exclusions and notes on loading:"))
        b.append(("list", list(r["notes"])))
    gaps = [f"{x['target']}: {x['result']} ({x['decision']})" for x in r["log"]
            if x["check"].startswith("complete data")]
    if gaps:
        b.append(("p", "Incomplete data, participant by participant:"))
        b.append(("list", gaps))
    unestimable = not_estimable_entries(r["log"])
    if unestimable:
        b.append(("warn", "Some models are not estimable on these data; the tables say so and the "
                          "rest of the analysis goes on: " + "; ".join(unestimable)))
    few = sorted({x["target"] for x in r["log"] if x["check"] == "clusters for the clustered SEs"})
    if few:
        b.append(("warn", f"Participant-clustered SEs rest on fewer than 20 participants "
                          f"({', '.join(few)}): read them with caution."))

    b.append(("h2", "Valence, arousal and dominance ratings (Part B)"))
    b.append(("p", "Each participant's ratings were averaged within each level of v_cond and, "
                   "separately, of a_cond; one-way repeated-measures ANOVAs followed, with the "
                   "paper's rule for post hoc tests (significant ANOVA and no violation of "
                   "normality)."))
    for t in ("vad_summary", "vad_assumptions", "vad_anova", "vad_posthoc"):
        b.append(("table", t))
    skipped = [f"{a['rating']} ~ {a['factor']}: {a['posthoc_reason']}"
               for a in r["vad"]["analyses"].values() if not a["posthoc_run"]]
    if skipped:
        b.append(("p", "Post hoc tests skipped, and why:"))
        b.append(("list", skipped))
    if r["vad"].get("dropped"):
        b.append(("p", "Participants dropped from an ANOVA (complete cases):"))
        b.append(("list", [f"{x['participant']} ({x['rating']} ~ {x['factor']}): {x['reason']}"
                           for x in r["vad"]["dropped"]]))
    for name in figures:
        if name.startswith("box_"):
            b.append(("figure", name))
    b.append(("h2", "Hypotheses H1 and H2"))
    for h in ("H1", "H2"):
        b.append(("p", r["hypotheses"][h]["statement"]))
        if "lmm" in r["hypotheses"][h]:
            b.append(("p", r["hypotheses"][h]["lmm"]["statement"]))
    if any("lmm" in r["hypotheses"][h] for h in ("H1", "H2")):
        b.append(("p", "The first statement of each is the paper's test (RM ANOVA on participant means, "
                       "then Bonferroni paired t tests where the paper's rule runs them); the second, "
                       "its own verdict, tests the same contrasts in the trial-level linear mixed model "
                       "with crossed participant and animation intercepts, which the participant means "
                       "ignore. \"not tested\" means the test did not run (the reason is given)."))
    b.append(("table", "hypotheses"))

    if "godspeed" in r:
        g = r["godspeed"]
        b.append(("h2", "Designed and generated animations: Godspeed (Parts A and C)"))
        low = [x for x in g["reliability"] if x["group"] == "all" and not x["acceptable"]]
        for x in low:
            if x.get("alpha") is None:
                b.append(("warn", f"Cronbach's alpha of {x['scale']} is not estimable: "
                                  f"{x.get('reason')}; the medians below rest on items whose "
                                  "consistency could not be measured."))
                continue
            b.append(("warn", f"Cronbach's alpha of {x['scale']} is {x['alpha']:.3f} (below 0.7): "
                              "the items are not consistent enough to be collapsed into one score "
                              "with confidence; the medians below should be read with care."))
        b.append(("table", "godspeed_alpha"))
        b.append(("p", g["half_points"]["note"] + f" Here: {g['half_points']['count']} median(s) on "
                       f"a half point ({', '.join(f'{v:g}' for v in g['half_points']['levels']) or 'none'})."))
        for name in figures:
            if name.startswith("bars_godspeed_"):
                b.append(("figure", name))
        for t in ("godspeed_olr", "godspeed_fit", "godspeed_contrasts"):
            b.append(("table", t))
        b += _h3_blocks(r)
        for name in figures:
            if name.startswith("prob_godspeed"):
                b.append(("figure", name))
    if "likert" in r:
        b.append(("h2", "Attention and emotional content (Part B Likert items)"))
        b.append(("p", "One ordered logistic regression per item and factor, on one row per trial. "
                       "Trials of one participant are not independent (the paper treated them as "
                       "if they were): participant-clustered standard errors are reported beside "
                       "the model's own."))
        for name in figures:
            if name.startswith("bars_attention") or name.startswith("bars_emotion"):
                b.append(("figure", name))
        for t in ("likert_olr", "likert_contrasts", "likert_fit"):
            b.append(("table", t))
        for name in figures:
            if name.startswith("prob_attention") or name.startswith("prob_emotion"):
                b.append(("figure", name))
    b += _mixed_blocks(r)
    b.append(("h2", "Estimated marginal means and thresholds"))
    b.append(("table", "ordinal_emmeans"))
    b.append(("table", "ordinal_thresholds"))
    b.append(("h2", "Normality: QQ plots"))
    for name in figures:
        if name.startswith("qq_"):
            b.append(("figure", name))
    b.append(("h2", "Assumption checks and decisions"))
    b.append(("table", "log"))
    b.append(("p", "Every number in this report is in results.json at full precision (with every "
                   "pairwise post hoc comparison, flagged by its omnibus test, under "
                   "posthoc_comparisons); tables/ holds each table as CSV and as a LaTeX booktabs "
                   "longtable, figures/ each figure as 300-dpi PNG, SVG and PDF. p values are "
                   "written APA style; stars appear only in the figures."))
    return [x for x in b if x[0] != "table" or x[1] in tables]


def _h3_blocks(r: dict) -> list[tuple]:
    """H3 as the mixed model states it, with the naive and clustered contrasts beside it and the
    equivalence test (issue 15)."""
    h = r["hypotheses"]["H3"]
    b = [("p", h["statement"])]
    if "mixed_models" in r:
        b.append(("p", "The H3 verdict uses the cumulative link mixed model (why: " + h["why"] + "); "
                       "the paper's naive ordinal logit and its participant-clustered version are "
                       "shown beside it (verdict on the naive model alone: "
                       f"{h['naive_only']['verdict']})."))
        for scale, m in h.get("models", {}).items():
            b.append(("p", f"H3 on {scale}: the {m['model']}"
                           + (f" (the item-level model was not used: {m['item_model_not_used']})"
                              if m.get("item_model_not_used") else "") + "."))
        b.append(("table", "godspeed_mixed_contrasts"))
        b.append(("table", "h3_equivalence"))
    return b


def _mixed_blocks(r: dict) -> list[tuple]:
    """The repeated-measures models, beside the paper's procedure (issue 15)."""
    if "mixed_models" not in r:
        return []
    mm = r["mixed_models"]
    b = [("h2", "Repeated measures: mixed models"),
         ("p", f"The paper's models treat each participant's trials and questionnaires as "
               f"independent. These models do not: cumulative link mixed models with a participant "
               f"random intercept (Likert items at trial level, with a crossed animation intercept; "
               f"Godspeed medians; Godspeed items, with a crossed item intercept), linear mixed models "
               f"of the sliders with crossed participant and animation intercepts, and the two-way "
               f"v_cond x a_cond repeated-measures ANOVA. {mm['settings']['n_participants']} "
               f"participants.")]
    st = mm["settings"]
    if st.get("godspeed_nagq_why"):
        b.append(("p", f"The Godspeed CLMMs use adaptive Gauss-Hermite quadrature with "
                       f"{st['godspeed_nagq']} nodes, not the Laplace approximation, because "
                       f"{st['godspeed_nagq_why']}."))
    if st.get("godspeed_items_why"):
        b.append(("p", "The Godspeed item models and the Likert models use the Laplace approximation: "
                       + st["godspeed_items_why"] + "."))
    sds = [rep["random_intercept_sd"] for rep in mm["clmm"]["godspeed"].values() if not rep.get("error")]
    if sds:
        b.append(("p", "CLMM coefficients are conditional (subject-specific) log odds: the effect for one "
                       "participant, not the population-averaged effect the paper's naive ordinal "
                       "logit estimates. With a participant SD of " + ", ".join(f"{x:.2f}" for x in sds)
                       + " (Godspeed) they are about " + ", ".join(f"{attenuation(x):.2f}" for x in sds)
                       + " times the population-averaged ones (sqrt(1 + 0.346^2 SD^2), Zeger, Liang and "
                         "Albert 1988), so larger than the naive coefficients without meaning a larger "
                         "effect."))
    b.append(("p", lmm_slopes_sentence(mm["lmm"])))
    for t in ("mixed_clmm", "mixed_contrasts", "mixed_lmm", "mixed_variance", "vad_anova2"):
        b.append(("table", t))
    return b


def lmm_slopes_sentence(lmm: dict) -> str:
    """The random-slopes rule of the linear mixed models and, per rating, the model it chose
    and why."""
    parts = []
    for dv, rep in lmm.items():
        re = rep.get("random_effects") or {}
        steps = "; ".join(f"{s['structure']}: {s.get('error') or s.get('decision', '')}" for s in re.get("path", []))
        parts.append(f"{dv}: {rep.get('formula')} ({steps})")
    rule = next((rep["random_effects"]["rule"] for rep in lmm.values() if rep.get("random_effects")), None)
    return ("The linear mixed models have by-participant random slopes for v_cond and a_cond where the "
            f"data carry them; the rule: {rule}. " if rule else "") + "Models: " + "; ".join(parts) + "."


def attenuation(sd: float) -> float:
    """How much larger a logit CLMM's conditional coefficient is than the population-averaged one
    at random-intercept SD ``sd`` (Zeger, Liang and Albert 1988: c = 16 sqrt(3) / (15 pi))."""
    c = 16 * 3 ** 0.5 / (15 * 3.141592653589793)
    return (1 + c * c * sd * sd) ** 0.5


def _markdown(blocks: list[tuple], tables: dict[str, Table], results: dict | None = None) -> str:
    out = []
    for kind, *rest in blocks:
        if kind == "warn":
            out.append(f"**{rest[0]}**\n")
        elif kind == "h1":
            out.append(f"# {rest[0]}\n")
        elif kind == "h2":
            out.append(f"## {rest[0]}\n")
        elif kind == "p":
            out.append(rest[0] + "\n")
        elif kind == "list":
            out.append("\n".join(f"- {x}" for x in rest[0]) + "\n")
        elif kind == "table":
            out.append(tables[rest[0]].to_markdown())
        elif kind == "figure":
            cap = _caption(rest[0], results)
            out.append(f"![{cap}](figures/{rest[0]}.png)\n\n*{cap}*\n")
    return "\n".join(out)


_CSS = """
body{font-family:Georgia,'Times New Roman',serif;max-width:980px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
h1{font-size:1.6em;margin-top:.4em}h2{font-size:1.25em;border-bottom:1px solid #ccc;
padding-bottom:.2em;margin-top:2em}
.banner{background:#fff3cd;border:1px solid #e0b400;padding:.6em 1em;font-family:sans-serif;
font-weight:bold;margin:0 0 1em}
.warn{background:#fdecea;border-left:4px solid #c62828;padding:.5em 1em;font-family:sans-serif}
figure.table{margin:1.5em 0;overflow-x:auto}
figure.table figcaption{font-weight:bold;margin-bottom:.4em}
table{border-collapse:collapse;font-family:'Helvetica Neue',Arial,sans-serif;font-size:.82em;
border-top:2px solid #222;border-bottom:2px solid #222}
th{border-bottom:1px solid #222;text-align:left;padding:.3em .6em;font-weight:600}
td{padding:.22em .6em;text-align:left;vertical-align:top}
tbody tr:nth-child(even){background:#f6f6f6}
p.note{font-size:.8em;font-style:italic;color:#555;margin-top:.3em}
figure.fig{margin:1.5em 0;text-align:center}figure.fig img{max-width:100%}
figure.fig.half{display:inline-block;width:47%;margin:1em 1%;vertical-align:top}
figure.fig figcaption{font-size:.85em;color:#444;text-align:left;margin-top:.3em}
nav{font-family:sans-serif;font-size:.85em}nav a{margin-right:1em}
"""


def _screen_size(png: bytes) -> tuple[int, int]:
    """The on-screen size (CSS px) of a figure saved at ``figures.DPI``: as it was when the
    report embedded 130-dpi PNGs (width and height read from the PNG header)."""
    width, height = struct.unpack(">II", png[16:24])
    return round(width * SCREEN_DPI / DPI), round(height * SCREEN_DPI / DPI)


def _html(blocks: list[tuple], tables: dict[str, Table], figures: dict[str, Path], simulated: bool,
          results: dict | None = None) -> str:
    title = "Analysis report" + (" (SIMULATED DATA)" if simulated else "")
    body, toc = [], []
    for kind, *rest in blocks:
        if kind == "warn":
            cls = "banner" if rest[0] == SIMULATED_BANNER else "warn"
            body.append(f'<p class="{cls}">{html.escape(rest[0])}</p>')
        elif kind == "h1":
            body.append(f"<h1>{html.escape(rest[0])}</h1>")
        elif kind == "h2":
            anchor = f"s{len(toc) + 1}"
            toc.append(f'<a href="#{anchor}">{html.escape(rest[0])}</a>')
            body.append(f'<h2 id="{anchor}">{html.escape(rest[0])}</h2>')
        elif kind == "p":
            body.append(f"<p>{html.escape(rest[0])}</p>")
        elif kind == "list":
            body.append("<ul>" + "".join(f"<li>{html.escape(x)}</li>" for x in rest[0]) + "</ul>")
        elif kind == "table":
            body.append(tables[rest[0]].to_html())
        elif kind == "figure":
            png = Path(figures[rest[0]]).read_bytes()
            data = base64.b64encode(png).decode("ascii")
            width, height = _screen_size(png)
            cap = html.escape(_caption(rest[0], results))
            half = " half" if rest[0].startswith("box_") else ""
            body.append(f'<figure class="fig{half}" id="fig-{rest[0]}"><img alt="{cap}" '
                        f'width="{width}" height="{height}" style="height:auto" '
                        f'src="data:image/png;base64,{data}"><figcaption>{cap}</figcaption></figure>')
    # The first visible line is the simulated-data banner when there is one, then the contents.
    first = 1 if simulated else 0
    nav = "<nav>" + "".join(toc) + "</nav>"
    body.insert(first + 1, nav)
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}'
            f'</title><meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<style>{_CSS}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_report(data: StudyData, results: dict, out: str | os.PathLike, *, jobs: int = 2,
                 progress: bool = False) -> dict[str, Path]:
    """Write results.json, report.md, report.html, tables/*.csv|.tex and figures/*.png into
    ``out`` (replacing a previous report there). Returns the paths written, by kind."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = dict(results)
    results["demographics"] = demographics(data.participants)
    tmp = Path(tempfile.mkdtemp(dir=out, prefix=".report-"))
    try:
        figures = all_figures(data, results, tmp / "figures", jobs=jobs, progress=progress)
        tables = all_tables(results)
        results["report"] = {"tables": sorted(tables), "figures": list(figures)}
        (tmp / "tables").mkdir()
        for name, table in tables.items():
            (tmp / "tables" / f"{name}.csv").write_text(table.to_csv(), encoding="utf-8")
            (tmp / "tables" / f"{name}.tex").write_text(table.to_latex(), encoding="utf-8")
        blocks = _blocks(results, tables, figures)
        (tmp / "results.json").write_text(json.dumps(results, indent=2, allow_nan=False) + "\n",
                                          encoding="utf-8")
        (tmp / "report.md").write_text(_markdown(blocks, tables, results), encoding="utf-8")
        (tmp / "report.html").write_text(_html(blocks, tables, figures, results["simulated"], results),
                                         encoding="utf-8")
        for item in ("figures", "tables", "results.json", "report.md", "report.html"):
            target = out / item
            if target.is_dir():
                shutil.rmtree(target)
            os.replace(tmp / item, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"results": out / "results.json", "markdown": out / "report.md",
            "html": out / "report.html", "tables": out / "tables", "figures": out / "figures"}


def analyze(source: str | os.PathLike | StudyData, out: str | os.PathLike, *, ci: str = "profile",
            jobs: int = 2, progress: bool = True, nagq: int = 1, godspeed_nagq: int = GODSPEED_NAGQ,
            equivalence_bound: float = DEFAULT_BOUND, boot_draws: int = DEFAULT_DRAWS,
            seed: int = 0, authors_coding: bool = False) -> dict[str, Path]:
    """Load (a directory in the export format) or take ``source``, analyse it and write the
    report into ``out``. ``nagq``: quadrature nodes of the Likert mixed ordinal models (1 =
    Laplace), ``godspeed_nagq`` of the Godspeed ones (default 10);
    ``equivalence_bound``: H3's TOST bound in scale points; ``boot_draws`` and ``seed`` set the
    bootstrap of the eta squared intervals; ``authors_coding`` fits the ordinal models as the
    authors' R scripts did. Raises ``StudyDataError`` / ``ValueError`` on bad input."""
    started = time.perf_counter()
    data = source if isinstance(source, StudyData) else load_study_dir(source)
    results = run_analysis(data, ci=ci, nagq=nagq, godspeed_nagq=godspeed_nagq, equivalence_bound=equivalence_bound, progress=progress,
                           boot_draws=boot_draws, seed=seed, authors_coding=authors_coding)
    paths = write_report(data, results, out, jobs=jobs, progress=progress)
    paths["elapsed_s"] = time.perf_counter() - started
    paths["left_out"] = dict(data.left_out)  # previews and bots the loader left out, by kind
    return paths
