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
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tests.analysis.mixed_compare import compare_clmm, compare_lmm, compare_lmm_slopes  # noqa: E402
from tests.analysis.mixed_reference import reference, write_studies  # noqa: E402



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", action="store_true", help="add the 2,000-participant study")
    ap.add_argument("--write-studies", type=Path, help="write the studies' CSVs here for R and stop")
    ap.add_argument("--seeds", default=None, help="only these seeds, e.g. 101-110 (default: every pinned study)")
    ap.add_argument("--models", default="lmm,slopes,clmm",
                    help="which comparisons, of lmm (intercepts), slopes (random slopes and the fallback rule), clmm")
    args = ap.parse_args()
    if args.write_studies:
        write_studies(args.write_studies, big=args.big)
        return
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


if __name__ == "__main__":
    main()
