"""The LaTeX tables: longtables that fit a default article page (no overfull box, none taller
than a page), with real math for eta squared and the tilde; compiled by pdflatex when TeX is
installed (CI installs texlive-latex-base and texlive-latex-recommended for booktabs)."""
from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from analysis.pipeline import run_analysis
from analysis.report_tables import all_tables, demographics
from analysis.simulate import simulate_study
from analysis.tables import Table, _tex

TOLERANCE_PT = 1.0   # LaTeX's own \hfuzz is 0.1 pt; a point is invisible in print

needs_tex = pytest.mark.tex  # skipped where TeX is missing, except under CI (tests/tools.py)


def _tables(n: int, seed: int, degenerate: bool = False) -> dict[str, Table]:
    data = simulate_study(n, seed)
    if degenerate:  # rows that say "not estimable: ..." in every kind of table
        data.ratings["valence"] = 0.5
        data.ratings["emotion"] = 4
    results = run_analysis(data, ci="wald", boot_draws=50)
    results["demographics"] = demographics(data.participants)
    return all_tables(results)


def _compile(tmp_path, tables: dict[str, Table], preamble: str = "") -> str:
    """One article (the default class, 10 pt) with every table, compiled; its log."""
    for name, table in tables.items():
        (tmp_path / f"{name}.tex").write_text(table.to_latex(), encoding="utf-8")
    body = "\n".join(f"\\input{{{name}}}\n\\clearpage" for name in tables)
    (tmp_path / "all.tex").write_text("\\documentclass{article}\n" + preamble
                                      + "\\usepackage{booktabs,longtable,array}\n"
                                      + "\\begin{document}\n" + body + "\n\\end{document}\n", encoding="utf-8")
    run = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "all.tex"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    log = (tmp_path / "all.log").read_text(encoding="utf-8", errors="replace")
    assert run.returncode == 0, log[-3000:]
    return log


def _problems(log: str) -> list[str]:
    """Overfull boxes beyond the tolerance, each with the table file it is in."""
    out, current = [], "?"
    for line in log.splitlines():
        opened = re.findall(r"\(\./([\w-]+)\.tex", line)
        if opened:
            current = opened[-1]
        m = re.search(r"Overfull \\[hv]box \(([\d.]+)pt too (wide|high)\)", line)
        if m and float(m.group(1)) > TOLERANCE_PT:
            out.append(f"{current}: {line.strip()}")
        if "Float too large" in line:
            out.append(f"{current}: {line.strip()}")
    return out


@needs_tex
@pytest.mark.parametrize("n,seed,degenerate", [(30, 1, False), (2000, 2, False), (8, 3, True)])
def test_every_table_fits_the_page(tmp_path, n, seed, degenerate):
    """Every table of the report, of a study of 30 and of 2,000 participants (a long log and
    long tables) and of one with models that are not estimable, compiles with pdflatex on a
    default article page with no overfull box beyond a point and none taller than a page."""
    tables = _tables(n, seed, degenerate)
    assert len(tables) >= 16
    log = _compile(tmp_path, tables)
    assert _problems(log) == []
    assert "Output written on all.pdf" in log


@needs_tex
def test_tables_fit_with_t1_fonts(tmp_path):
    """The same with the T1 font encoding most papers load (its glyphs are a little wider)."""
    log = _compile(tmp_path, _tables(30, 1), preamble="\\usepackage[T1]{fontenc}\n")
    assert _problems(log) == []


def test_latex_is_a_longtable_with_math():
    """A table is a booktabs longtable (breaks across pages, header repeated), eta squared is
    $\\eta^2_G$ and a tilde is $\\sim$."""
    t = Table("x", "Title", ["DV", "η²G"], [["valence ~ v_cond", "0.12"]])
    tex = t.to_latex()
    assert "\\begin{longtable}" in tex and "\\endhead" in tex and "\\toprule" in tex
    assert "$\\eta^2_G$" in tex and "$\\eta$$^2$G" not in tex
    assert "valence $\\sim$ v\\_\\allowbreak{}cond" in tex and "textasciitilde" not in tex
    assert _tex("p < .001") == "p $<$ .001" and _tex("> .999") == "$>$ .999"
