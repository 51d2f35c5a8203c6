"""Cost of the publication-ready output: figures as 300-dpi PNG + SVG + PDF against the former
130-dpi PNG, the bootstrap of eta squared, and compiling every LaTeX table with pdflatex.

    python bench/report_output.py [--participants 20] [--draws 2000]

Prints seconds and ratios against the baseline measured in the same process (the machine may
be shared: the load average is printed too). No target: the figures say what the formats cost.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from analysis import figures  # noqa: E402
from analysis.effect_sizes import ges_bootstrap_ci  # noqa: E402
from analysis.pipeline import run_analysis  # noqa: E402
from analysis.report_tables import all_tables, demographics  # noqa: E402
from analysis.simulate import simulate_study  # noqa: E402


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=20, help="simulated participants (default 20)")
    parser.add_argument("--draws", type=int, default=2000, help="bootstrap draws (default 2000)")
    args = parser.parse_args()
    print(f"load average at start: {', '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} cores)")
    data = simulate_study(args.participants, seed=1)
    results = run_analysis(data, ci="wald", boot_draws=args.draws)
    results["demographics"] = demographics(data.participants)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        tasks = figures.figure_tasks(data, results, out)

        def each(save) -> None:
            for _, fn, fargs, path in tasks:
                fig = fn(*fargs)
                save(fig, path)
                plt.close(fig)
        base = timed(lambda: each(lambda fig, path: fig.savefig(path, dpi=130)))
        new = timed(lambda: each(lambda fig, path: figures.save(fig, path)))
        draw = timed(lambda: each(lambda fig, path: None))
        print(f"{len(tasks)} figures, one process: drawing only {draw:.1f} s; 130-dpi PNG (before) "
              f"{base:.1f} s; 300-dpi PNG + SVG + PDF {new:.1f} s = {new / base:.2f} x the former")

        x = np.random.default_rng(0).normal(size=(args.participants, 3))
        boot = timed(lambda: ges_bootstrap_ci(x, draws=args.draws))
        print(f"eta squared bootstrap, {args.draws} draws of {args.participants} participants: "
              f"{boot * 1000:.0f} ms per ANOVA ({6 * boot:.2f} s for the six)")

        if shutil.which("pdflatex"):
            tables = all_tables(results)
            for name, table in tables.items():
                (out / f"{name}.tex").write_text(table.to_latex(), encoding="utf-8")
            body = "\n".join(f"\\input{{{name}}}\\clearpage" for name in tables)
            (out / "all.tex").write_text("\\documentclass{article}\\usepackage{booktabs,longtable,array}"
                                         f"\\begin{{document}}{body}\\end{{document}}", encoding="utf-8")
            tex = timed(lambda: subprocess.run(["pdflatex", "-interaction=nonstopmode", "all.tex"], cwd=out,
                                               capture_output=True, check=True))
            print(f"pdflatex of all {len(tables)} tables in one document: {tex:.1f} s")
        else:
            print("pdflatex not installed: LaTeX compile not measured")
    print(f"load average at end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
