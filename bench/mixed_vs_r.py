"""The mixed models against R on many seeded synthetic studies (issue 22).

    python bench/mixed_vs_r.py [--big] [--seeds 101-130] [--write-studies DIR]

Fits every reference study of ``tests/analysis/mixed_reference.py`` (seeds 101-130 x 12, 24, 60
participants, balanced and unbalanced; ``--big`` adds the 2,000-participant study) and compares
with the lme4/lmerTest and ordinal::clmm numbers pinned in ``tests/analysis/data/*_reference.csv``
(the R calls are in ``tests/analysis/data/mixed_studies_reference.R`` and, for the random-slope
LMMs and their fallback rule, ``lmm_slopes_reference.R``). Prints how many fits agree within the
stated tolerances, how many fallback decisions equal R's, and the worst difference of each
quantity.
``--write-studies DIR`` writes the studies' CSVs for that R script instead.

``--models crossed`` (in the default list too) compares the crossed CLMMs (Likert with
participant and animation intercepts, Godspeed items with participant and item intercepts) on
the crossed reference studies of ``tests/analysis/crossed_reference.py`` with
``crossed_clmm_reference.csv.gz`` (R calls in ``tests/analysis/data/crossed_clmm_reference.R``);
``--write-crossed-studies DIR`` writes their CSVs. ``--laplace`` measures how good Laplace is for
the Godspeed item models: on each crossed reference study's item answers with the participant
intercept alone (where AGQ is possible), Laplace against AGQ-10 (logLik per participant, group
coefficients in SEs).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.clmm import clmm_report  # noqa: E402
from analysis.data import GROUPS, SCALES  # noqa: E402
from tests.analysis import crossed_reference  # noqa: E402
from tests.analysis.crossed_compare import compare_crossed  # noqa: E402
from tests.analysis.mixed_compare import compare_clmm, compare_lmm, compare_lmm_slopes  # noqa: E402
from tests.analysis.mixed_reference import reference, write_studies  # noqa: E402


def print_summary(name: str, summary: dict, seconds: float) -> None:
    print(f"{name}: {summary['agree']} of {summary['fits']} fits agree with R ({seconds:.1f} s)")
    for q, worst in summary["worst"].items():
        print(f"  worst {q:<44} {worst:.3g}")
    for line in summary["notes"]:
        print("  " + line)


def laplace_accuracy() -> None:
    """Laplace against AGQ-10 on the item answers with the participant intercept alone."""
    worst_ll, worst_coef, n = 0.0, 0.0, 0
    for seed, size, variant in crossed_reference.keys():
        _, items = crossed_reference.study(seed, size, variant)
        for scale in SCALES:
            rows = items[items["scale"] == scale]
            kw = dict(levels={"group": list(GROUPS)}, response_levels=sorted(rows["score"].unique()))
            lap = clmm_report(rows, "score", ["group"], "participant", nagq=1, **kw)
            agq = clmm_report(rows, "score", ["group"], "participant", nagq=10, **kw)
            if lap.get("error") or agq.get("error"):
                print(f"  {seed} {size} {variant} {scale}: not fitted ({lap.get('error') or agq.get('error')})")
                continue
            n += 1
            per = (agq["loglik"] - lap["loglik"]) / agq["n_groups"]
            coef = max(abs(a["estimate"] - b["estimate"]) / b["se"]
                       for a, b in zip(lap["coefficients"], agq["coefficients"]))
            worst_ll, worst_coef = max(worst_ll, per), max(worst_coef, coef)
    print(f"Laplace vs AGQ-10, score ~ group + (1 | participant) on the item answers, {n} fits: "
          f"logLik at most {worst_ll:.3g} per participant below AGQ-10's, group coefficients within "
          f"{worst_coef:.3g} SE of AGQ-10's")



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", action="store_true", help="add the 2,000-participant study")
    ap.add_argument("--write-studies", type=Path, help="write the studies' CSVs here for R and stop")
    ap.add_argument("--seeds", default=None, help="only these seeds, e.g. 101-110 (default: every pinned study)")
    ap.add_argument("--models", default="lmm,slopes,clmm,crossed",
                    help="which comparisons, of lmm (intercepts), slopes (random slopes and the fallback rule), "
                         "clmm, crossed (the crossed CLMMs)")
    ap.add_argument("--write-crossed-studies", type=Path, help="write the crossed studies' CSVs here for R and stop")
    ap.add_argument("--laplace", action="store_true", help="Laplace against AGQ-10 on the crossed studies' item answers")
    args = ap.parse_args()
    if args.write_studies:
        write_studies(args.write_studies, big=args.big)
        return
    if args.write_crossed_studies:
        crossed_reference.write_studies(args.write_crossed_studies)
        return
    if args.laplace:
        laplace_accuracy()
    seeds = None
    if args.seeds:
        lo, _, hi = args.seeds.partition("-")
        seeds = set(range(int(lo), int(hi or lo) + 1))
    wanted = set(args.models.split(","))
    for name, compare, kind in (("LMM", compare_lmm, "lmm_reference"),
                                ("LMM random slopes", compare_lmm_slopes, "lmm_slopes_reference"),
                                ("CLMM", compare_clmm, "clmm_reference")):
        if {"LMM": "lmm", "LMM random slopes": "slopes", "CLMM": "clmm"}[name] not in wanted:
            continue
        t0 = time.perf_counter()
        studies = sorted({s for s in reference(kind)["study"] if seeds is None or int(s.split("_")[0][1:]) in seeds
                          or (args.big and "_n2000_" in s)})
        summary = compare(studies, big=args.big)
        print(f"{name}: {summary['agree']} of {summary['fits']} fits agree with R "
              f"({time.perf_counter() - t0:.1f} s; load average {os.getloadavg()[0]:.1f})")
        big = [f for f in summary.get("failures", []) if "_n2000_" in f]
        if args.big:
            print(f"  the 2,000-participant study: {'agrees' if not big else 'DIFFERS: ' + '; '.join(big)}")
        for q, worst in summary["worst"].items():
            print(f"  worst {q:<44} {worst:.3g}")
        for line in summary["notes"]:
            print("  " + line)
    if "crossed" in wanted:
        t0 = time.perf_counter()
        print_summary("crossed CLMM", compare_crossed(), time.perf_counter() - t0)


if __name__ == "__main__":
    main()
