"""Export any animation, designed or generated: CSV (the dataset's layout), JSON (what the players
read) or a Choregraphe timeline (``.xar``, joints only, see :mod:`generator.xar`; as the robot
plays it, through the safety layer, unless asked for raw)."""
from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from generator.xar import MAX_ERROR_DEG, to_xar
from robot.animation import Animation
from robot.safety import SafetySettings, make_safe

FORMATS: tuple[str, ...] = ("csv", "json", "xar")


class ExportError(ValueError):
    """An export format or destination that cannot be used."""


def as_played(animation: Animation, settings: SafetySettings | None = None) -> tuple[Animation, list[str]]:
    """``animation`` as the robot plays it, at its own fps: the safety layer's timeline (clamped,
    slowed where too fast by the local time warp, ``robot.safety.make_safe``) resampled to frames
    1 / fps apart, without the ramp from the robot's posture (Choregraphe makes its own); and the
    safety layer's warnings. Linear resampling of the linear timeline moves no joint faster."""
    safe = make_safe(animation, settings=settings or SafetySettings())
    times = safe.times - safe.ramp
    frame_times = np.arange(int(np.floor(times[-1] * animation.fps + 1e-9)) + 1) / animation.fps
    joints = np.column_stack([np.interp(frame_times, times, safe.joints[:, j]) for j in range(safe.joints.shape[1])])
    leds = np.column_stack([np.interp(frame_times, times, safe.leds[:, k]) for k in range(safe.leds.shape[1])])
    meta = {**animation.meta, "safety": safe.warnings}
    return Animation(animation.id, joints, leds, animation.fps, meta), safe.warnings


def render(animation: Animation, fmt: str, *, max_error_deg: float = MAX_ERROR_DEG, raw: bool = False) -> str:
    """The animation as the text of a ``csv``, ``json`` or ``xar`` file. A ``.xar`` is a timeline
    for the robot: it goes through the safety layer as ``play`` does (:func:`as_played`) unless
    ``raw``; CSV and JSON hold the frames as they are."""
    if fmt == "csv":
        return animation.to_csv()
    if fmt == "json":
        return animation.to_json() + "\n"
    if fmt == "xar":
        return to_xar(animation if raw else as_played(animation)[0], max_error_deg=max_error_deg)
    raise ExportError(f"unknown export format {fmt!r}; expected one of {', '.join(FORMATS)}")


def format_for(path: str | Path, fmt: str | None = None) -> str:
    """The format named by ``fmt``, or else by the file's suffix (``.csv``, ``.json``, ``.xar``)."""
    if fmt is not None:
        if fmt not in FORMATS:
            raise ExportError(f"unknown export format {fmt!r}; expected one of {', '.join(FORMATS)}")
        return fmt
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FORMATS:
        raise ExportError(f"{path}: cannot tell the format from the suffix {suffix!r}; "
                          f"use .csv, .json or .xar, or name the format")
    return suffix


def export_animation(animation: Animation, path: str | Path, fmt: str | None = None, *,
                     max_error_deg: float = MAX_ERROR_DEG, raw: bool = False) -> Path:
    """Write the animation to ``path`` in ``fmt`` (default: from the suffix; a ``.xar`` through the
    safety layer unless ``raw``). The file appears whole or not at all (written beside it, then renamed)."""
    path = Path(path)
    text = render(animation, format_for(path, fmt), max_error_deg=max_error_deg, raw=raw)
    if not path.parent.exists():
        raise ExportError(f"{path}: the directory {path.parent} does not exist")
    tmp = path.with_name(f".{path.name}.part")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path


def resolve_animation(source: str, *, data_dir: str | Path | None = None,
                      checkpoint: str | Path | None = None, steps: str = "radius") -> Animation:
    """An animation named by ``source``: a ``.csv``/``.json``/``.xar`` file, a library stimulus id
    (``gen_negative_low_LD1_0``, decoded with ``checkpoint`` on the ``steps`` time base of
    ``generator.library``: the frames ``build_library`` gives it) or a designed animation id
    (``Happy_4``, from the REBL-Pepper dataset in ``data_dir``, glitches repaired as the study
    shows it). A study's own stimulus (its library version) comes from ``robot.catalogue``
    instead: see the ``export_animation`` command's ``--study``."""
    from generator.library import A_LEVELS, V_LEVELS, steps_per_segment
    from robot.animation import load_animation

    path = Path(source)
    if path.suffix.lower() == ".xar":
        from generator.xar import read_xar
        return read_xar(path)
    if path.suffix.lower() in (".csv", ".json"):
        return load_animation(path)
    match = _LIBRARY_ID.match(source)
    if match:
        from generator.decode import Generator
        v, a, axis, k = match.groups()
        return Generator.from_checkpoint(checkpoint).torus_animation(
            V_LEVELS[v], A_LEVELS[a], axis, int(k), source, steps_per_segment=steps_per_segment(A_LEVELS[a], steps))
    if data_dir is None:
        raise ExportError(f"{source!r} is not a file or a library id, and no dataset directory was given")
    from generator.designed import designed_animations
    designed = {a.id: a for a in designed_animations(data_dir)}
    if source not in designed:
        raise ExportError(f"{source!r}: not an animation file (.csv, .json, .xar), a library id "
                          f"(gen_negative_low_LD1_0) or one of the {len(designed)} designed ids (e.g. Happy_4)")
    return designed[source]


_LIBRARY_ID = re.compile(r"^gen_(negative|neutral|positive)_(low|medium|high)_(LD[123])_([0-7])$")
