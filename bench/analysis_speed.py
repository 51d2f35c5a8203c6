"""Speed of the analysis: the report of 20 participants, the statistics of 2,000, the power run.

    python bench/analysis_speed.py [--reps 500] [--jobs 2]

Targets (this 2-core machine): report for 20 participants < 10 s; statistics for 2,000 simulated
participants < 60 s; ``power --participants 10,20,40,80 --reps 500`` < 5 minutes. Prints each
figure with its target, and the load average, since the machine may be shared.
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.pipeline import run_analysis  # noqa: E402
from analysis.power import run_power, unresolved_statement  # noqa: E402
from analysis.report import DEMO_STUDY, analyze  # noqa: E402
from analysis.simulate import simulate_study  # noqa: E402


def cpu() -> float:
    """CPU seconds of this process and its finished worker processes."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def line(label: str, seconds: float, cpu_seconds: float, target: float) -> None:
    verdict = "ok" if seconds < target else "OVER TARGET"
    print(f"{label:<56} {seconds:7.1f} s wall, {cpu_seconds:7.1f} s CPU   (target < {target:g} s: "
          f"{verdict}; load average now {os.getloadavg()[0]:.1f})", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=500, help="power replicates per N (default 500)")
    parser.add_argument("--jobs", type=int, default=2, help="processes (default 2)")
    args = parser.parse_args()
    print(f"load average at start: {', '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"({os.cpu_count()} cores)", flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        t, c = time.perf_counter(), cpu()
        paths = analyze(DEMO_STUDY, Path(tmp) / "report", jobs=args.jobs, progress=True)
        n_fig = len(list(paths["figures"].glob("*.png")))
        line(f"report of 20 participants (statistics, {n_fig} figures)", time.perf_counter() - t, cpu() - c, 10)

    t = time.perf_counter()
    big = simulate_study(2000, seed=1)
    print(f"(simulating 2,000 participants took {time.perf_counter() - t:.1f} s; not part of the target)")
    t, c = time.perf_counter(), cpu()
    run_analysis(big)
    line("statistics of 2,000 simulated participants", time.perf_counter() - t, cpu() - c, 60)

    t, c = time.perf_counter(), cpu()
    result = run_power([10, 20, 40, 80], args.reps, jobs=args.jobs)
    line(f"power: N = 10, 20, 40, 80 x {args.reps} studies", time.perf_counter() - t, cpu() - c, 300)
    print(unresolved_statement(result))
    print(f"load average at end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
