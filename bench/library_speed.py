"""Time the 216-animation stimulus library: what ``generate_library`` does, whole and by part.

``generate_library`` loads the checkpoint, builds the library (``build_library``: the 72 latent
splines, all 82,080 latent points decoded in one batch in float64, frames and rows) and writes
the 216 CSV files and the index (``write_library``). This prints each part's seconds, best of
``--rounds``, as wall time and as this process's CPU time (on a shared machine the CPU time is
the better guide to what an idle one takes), the load average, and the whole against the target:
the library in at most 5 s on an idle 2-core machine. The CPU time counts every thread and the
CSV-writing processes: on an idle 2-core machine the wall time is about that divided by the
share of the two cores each part keeps busy (decode and CSV writing: both). ``--baseline`` also times decoding the same
216 paths one animation at a time, as a straightforward loop would.

    python bench/library_speed.py [--checkpoint FILE] [--rounds 3] [--baseline]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from generator.decode import Generator, decode_points  # noqa: E402
from generator.interpolate import bspline_path, steps_for_radius  # noqa: E402
from generator.library import A_LEVELS, V_LEVELS, build_library, stimulus_id, write_library  # noqa: E402
from generator.torus import AXES, N_LONGITUDES, longitude_points  # noqa: E402

TARGET_S = 5.0


def baseline(gen: Generator) -> list:
    """Every stimulus interpolated and decoded on its own."""
    out = []
    for v, c in V_LEVELS.items():
        for a, radius in A_LEVELS.items():
            for axis in AXES:
                for k in range(N_LONGITUDES):
                    path = bspline_path(longitude_points(radius, axis, k), steps_for_radius(radius))
                    out += gen.decode_paths([path], [c], [stimulus_id(v, a, axis, k)])
    return out


def cpu_seconds() -> float:
    """CPU seconds of this process (all its threads) and of its finished child processes."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def best_of(rounds: int, fn) -> tuple[float, float, object]:
    """(best wall seconds, best CPU seconds, result) of ``rounds`` calls of ``fn``."""
    wall, cpu, result = float("inf"), float("inf"), None
    for _ in range(rounds):
        start, start_cpu = time.perf_counter(), cpu_seconds()
        result = fn()
        wall, cpu = min(wall, time.perf_counter() - start), min(cpu, cpu_seconds() - start_cpu)
    return wall, cpu, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default=None, help="CVAE checkpoint (default: fixtures/cvae_rebl.pt)")
    parser.add_argument("--rounds", type=int, default=3, help="timed rounds of each, best kept")
    parser.add_argument("--baseline", action="store_true", help="also time one decoder call per stimulus")
    args = parser.parse_args()
    print(f"load average {' / '.join(f'{x:.1f}' for x in os.getloadavg())} (1/5/15 min) on {os.cpu_count()} CPUs; "
          f"torch {torch.__version__}, {torch.get_num_threads()} threads, {torch.backends.cpu.get_cpu_capability()}")

    load_s, load_cpu, gen = best_of(1, lambda: Generator.from_checkpoint(args.checkpoint))
    parts = {"checkpoint load": (load_s, load_cpu)}
    paths = {}
    wall, cpu, _ = best_of(args.rounds, lambda: paths.update(
        {(a, axis, k): bspline_path(longitude_points(r, axis, k), steps_for_radius(r))
         for a, r in A_LEVELS.items() for axis in AXES for k in range(N_LONGITUDES)}))
    parts["  of which: 72 latent splines"] = (wall, cpu)
    z = np.concatenate([paths[(a, axis, k)] for _ in V_LEVELS for a in A_LEVELS for axis in AXES for k in range(N_LONGITUDES)])
    c = np.repeat(list(V_LEVELS.values()), len(z) // len(V_LEVELS))
    wall, cpu, _ = best_of(args.rounds, lambda: decode_points(gen.model, z, c))
    parts["  of which: decode 82,080 points (float64)"] = (wall, cpu)
    wall, cpu, items = best_of(args.rounds, lambda: build_library(generator=gen))
    parts["build_library (all of it)"] = (wall, cpu)
    frames = sum(item.animation.n_frames for item in items)
    assert len(items) == 216
    with tempfile.TemporaryDirectory() as tmp:
        wall, cpu, _ = best_of(args.rounds, lambda: [item.animation.to_csv() for item in items])
        parts["  of which: format 216 CSVs"] = (wall, cpu)
        wall, cpu, _ = best_of(args.rounds, lambda: write_library(items, tmp, progress=False))
        parts["write_library (216 CSV + index)"] = (wall, cpu)
    for name, (wall, cpu) in parts.items():
        print(f"{name:44s} {wall:7.3f} s wall  {cpu:7.3f} s CPU")
    total_wall = sum(w for k, (w, _) in parts.items() if not k.startswith(" "))
    total_cpu = sum(c_ for k, (_, c_) in parts.items() if not k.startswith(" "))
    print(f"{'generate_library (load + build + write)':44s} {total_wall:7.3f} s wall  {total_cpu:7.3f} s CPU   "
          f"({len(items)} animations, {frames} frames, {len(items) / parts['write_library (216 CSV + index)'][0]:.0f} "
          f"animations/s written)")
    print(f"target <= {TARGET_S:.0f} s on an idle machine: wall {'met' if total_wall <= TARGET_S else 'NOT met'}, "
          f"CPU {'met' if total_cpu <= TARGET_S else 'NOT met'}")
    if args.baseline:
        wall, cpu, base = best_of(args.rounds, lambda: baseline(gen))
        assert len(base) == 216
        print(f"baseline, one decoder call per stimulus: {wall:.3f} s wall, {cpu:.3f} s CPU "
              f"(build_library is {wall / parts['build_library (all of it)'][0]:.1f}x faster)")


if __name__ == "__main__":
    main()
