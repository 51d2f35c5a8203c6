"""The mixed models against R on many seeded synthetic studies (issue 22).

    python bench/mixed_vs_r.py [--big] [--write-studies DIR]

Fits every reference study of ``tests/analysis/mixed_reference.py`` (seeds 101-130 x 12, 24, 60
participants, balanced and unbalanced; ``--big`` adds the 2,000-participant study) and compares
with the lme4/lmerTest and ordinal::clmm numbers pinned in ``tests/analysis/data/*_reference.csv``
(the R calls are in ``tests/analysis/data/mixed_studies_reference.R``). Prints how many fits
agree within the stated tolerances and the worst difference of each quantity.
``--write-studies DIR`` writes the studies' CSVs for that R script instead.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tests.analysis.mixed_compare import compare_clmm, compare_lmm  # noqa: E402
from tests.analysis.mixed_reference import write_studies  # noqa: E402



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", action="store_true", help="add the 2,000-participant study")
    ap.add_argument("--write-studies", type=Path, help="write the studies' CSVs here for R and stop")
    args = ap.parse_args()
    if args.write_studies:
        write_studies(args.write_studies, big=args.big)
        return
    for name, compare in (("LMM", compare_lmm), ("CLMM", compare_clmm)):
        t0 = time.perf_counter()
        summary = compare(big=args.big)
        print(f"{name}: {summary['agree']} of {summary['fits']} fits agree with R "
              f"({time.perf_counter() - t0:.1f} s)")
        for q, worst in summary["worst"].items():
            print(f"  worst {q:<28} {worst:.3g}")
        for line in summary["notes"]:
            print("  " + line)


if __name__ == "__main__":
    main()
