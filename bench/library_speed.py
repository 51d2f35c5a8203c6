"""Time the 216-animation stimulus library: batch decoding against one decoder call per animation.

``build_library`` decodes all 82,080 latent points (72 interpolants x 3 labels) in one batch;
the baseline, run in the same process, decodes the same 216 paths one animation at a time, as
a straightforward loop would. Both are timed best-of-``--rounds``; it prints the seconds of each,
the speed-up (baseline / batch) and, separately, the time to write the 216 CSV files and the
index (``write_library``). Target: the library in at most 5 s on this machine.

    python bench/library_speed.py [--checkpoint FILE] [--rounds 3] [--write]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from generator.decode import Generator  # noqa: E402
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


def best_of(rounds: int, fn) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(rounds):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default=None, help="CVAE checkpoint (default: fixtures/cvae_rebl.pt)")
    parser.add_argument("--rounds", type=int, default=3, help="timed rounds of each, best kept")
    parser.add_argument("--write", action="store_true", help="also time writing the CSV files")
    args = parser.parse_args()

    start = time.perf_counter()
    gen = Generator.from_checkpoint(args.checkpoint)
    load_s = time.perf_counter() - start
    batch_s, items = best_of(args.rounds, lambda: build_library(generator=gen))
    base_s, base = best_of(args.rounds, lambda: baseline(gen))
    frames = sum(item.animation.n_frames for item in items)
    assert len(items) == len(base) == 216
    print(f"checkpoint load:            {load_s:.3f} s")
    print(f"library, batch decode:      {batch_s:.3f} s  ({len(items)} animations, {frames} frames)")
    print(f"baseline, one per stimulus: {base_s:.3f} s")
    print(f"speed-up (baseline/batch):  {base_s / batch_s:.1f}x")
    print(f"target <= {TARGET_S:.0f} s (load + batch): {'met' if load_s + batch_s <= TARGET_S else 'NOT met'} "
          f"({load_s + batch_s:.2f} s)")
    if args.write:
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            write_library(items, tmp, progress=False)
            print(f"write 216 CSV + index:      {time.perf_counter() - start:.3f} s")


if __name__ == "__main__":
    main()
