"""The 216-animation stimulus library of the paper: 8 longitudes x 3 radii x 3 axes x 3 labels.

Arousal levels are sampling radii (low 3, medium 4, high 5), valence levels decoder labels
(negative c = 0, neutral 0.5, positive 1). Ids ``gen_{v_cond}_{a_cond}_{axis}_{longitude}``; each
item's ``row`` has the columns of ``stimuli.csv`` (``../shared/study-data-format.md``). All 82,080
latent points are decoded in one batch. The same checkpoint gives a byte-identical library on any
machine: the decoder runs in float64 and its outputs are rounded to float32
(``generator.decode.decode_points``), so the CPU's kernels (SSE, AVX2, AVX-512) do not show.

``steps`` chooses the time base: ``"radius"`` (the paper's 15 / 20 / 25 interpolation steps per
segment for radius 3 / 4 / 5, so every radius moves at about the same latent speed and larger tori
last longer) or ``"constant"`` (beyond the paper: ``CONSTANT_STEPS`` at every radius, so every
animation lasts 380 frames and larger radii move faster; arousal as speed). Each row carries the
variant in its ``steps`` column (the study data format allows added columns), and
``generator.library_key`` identifies a library by checkpoint and sampling settings.
"""
from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from generator.decode import Generator
from generator.interpolate import bspline_path, steps_for_radius
from generator.library_key import CONSTANT_STEPS, check_steps
from generator.torus import AXES, N_LONGITUDES, longitude_points
from robot.animation import Animation
from robot.pepper import FPS

V_LEVELS: dict[str, float] = {"negative": 0.0, "neutral": 0.5, "positive": 1.0}  # v_cond -> c
A_LEVELS: dict[str, float] = {"low": 3.0, "medium": 4.0, "high": 5.0}            # a_cond -> radius
STIMULI_COLUMNS: tuple[str, ...] = ("animation", "kind", "source", "v_cond", "a_cond", "c", "radius", "axis",
                                    "longitude", "n_frames", "fps", "checkpoint", "sha256", "steps")
INDEX_NAME = "index.csv"


def steps_per_segment(radius: float, steps: str = "radius") -> int:
    """Interpolation steps per segment of a longitude of ``radius`` in the ``steps`` variant."""
    return steps_for_radius(radius) if check_steps(steps) == "radius" else CONSTANT_STEPS


@dataclass
class LibraryItem:
    """One generated stimulus: the animation and its ``stimuli.csv`` row."""

    animation: Animation
    row: dict[str, Any]


def stimulus_id(v_cond: str, a_cond: str, axis: str, longitude: int) -> str:
    return f"gen_{v_cond}_{a_cond}_{axis}_{longitude}"


def build_library(checkpoint: str | Path | None = None, *, steps: str = "radius",
                  generator: Generator | None = None) -> list[LibraryItem]:
    """The 216 animations decoded by ``checkpoint`` (default: the committed one), ordered by v_cond,
    a_cond, axis, longitude, on the ``steps`` time base (``"radius"``: the paper's; ``"constant"``).
    CheckpointError if the checkpoint is missing or unusable, SamplingError for an unknown ``steps``."""
    check_steps(steps)
    gen = generator or Generator.from_checkpoint(checkpoint)
    # The 72 latent interpolants, shared by the three labels.
    paths = {(a, axis, k): bspline_path(longitude_points(radius, axis, k), steps_per_segment(radius, steps))
             for a, radius in A_LEVELS.items() for axis in AXES for k in range(N_LONGITUDES)}
    specs = [(v, a, axis, k) for v in V_LEVELS for a in A_LEVELS for axis in AXES for k in range(N_LONGITUDES)]
    metas = [{"kind": "generated", "mode": "torus", "v_cond": v, "a_cond": a, "c": V_LEVELS[v],
              "radius": A_LEVELS[a], "axis": axis, "longitude": k, "checkpoint": gen.checkpoint_sha256,
              "steps": steps, "steps_per_segment": steps_per_segment(A_LEVELS[a], steps)}
             for v, a, axis, k in specs]
    animations = gen.decode_paths([paths[(a, axis, k)] for _, a, axis, k in specs],
                                  [V_LEVELS[v] for v, *_ in specs],
                                  [stimulus_id(*s) for s in specs], metas, fps=FPS)
    return [LibraryItem(anim, _row(anim, meta)) for anim, meta in zip(animations, metas)]


def _row(animation: Animation, meta: dict[str, Any]) -> dict[str, Any]:
    return {"animation": animation.id, "kind": "generated", "source": "", "v_cond": meta["v_cond"],
            "a_cond": meta["a_cond"], "c": meta["c"], "radius": meta["radius"], "axis": meta["axis"],
            "longitude": meta["longitude"], "n_frames": animation.n_frames, "fps": int(round(animation.fps)),
            "checkpoint": meta["checkpoint"], "sha256": animation.sha256(), "steps": meta["steps"]}


def index_csv(items: list[LibraryItem]) -> str:
    """The index: one ``stimuli.csv`` row per item, header first."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=STIMULI_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for item in items:
        writer.writerow(item.row)
    return out.getvalue()


def write_library(items: list[LibraryItem], out_dir: str | Path, *, progress: bool = True,
                  workers: int | None = None) -> Path:
    """Write ``{id}.csv`` per animation (the dataset's column layout) and ``index.csv`` to ``out_dir``.

    Each file is written beside its name and renamed, and the index comes last, so an index
    always describes files that are complete. The CSV text is formatted in ``workers`` processes
    (default: one per CPU, at most ``WRITE_WORKERS``): formatting 5.3 million floats exactly
    (``repr``) is most of ``generate_library``'s time and holds the GIL, so threads would not help.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    workers = workers or min(WRITE_WORKERS, os.cpu_count() or 1)
    jobs = [(out_dir / f"{item.animation.id}.csv", item.animation) for item in items]
    with tqdm(total=len(jobs), desc="writing library", unit="animation", disable=not progress) as bar:
        if workers <= 1 or len(jobs) < 2 * workers:
            for path, animation in jobs:
                _write_csv(path, animation)
                bar.update()
        else:
            from concurrent.futures import ProcessPoolExecutor
            import multiprocessing

            # fork where there is one: the children only format and write (no torch), and start at once.
            methods = multiprocessing.get_all_start_methods()
            context = multiprocessing.get_context("fork" if "fork" in methods else None)
            with ProcessPoolExecutor(workers, mp_context=context) as pool:
                chunks = [jobs[k::workers] for k in range(workers)]
                for done in pool.map(_write_csvs, chunks):
                    bar.update(done)
    index = out_dir / INDEX_NAME
    _write_atomic(index, index_csv(items))
    return index


WRITE_WORKERS = 2  # processes formatting the CSVs (the machine the paper's library is built on has 2 cores)


def _write_csv(path: Path, animation: Animation) -> None:
    _write_atomic(path, animation.to_csv())


def _write_csvs(jobs: list[tuple[Path, Animation]]) -> int:
    for path, animation in jobs:
        _write_csv(path, animation)
    return len(jobs)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.part")
    with open(tmp, "w", encoding="utf-8", newline="") as f:
        f.write(text)
    os.replace(tmp, path)
