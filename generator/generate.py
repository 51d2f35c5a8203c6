"""One generated animation for any valence in [0, 1] and radius > 0, exported in one call
(what ``python manage.py generate`` runs)."""
from __future__ import annotations

from pathlib import Path

from generator.decode import Generator, check_valence
from generator.export import export_animation, format_for, render
from generator.library import A_LEVELS, V_LEVELS, stimulus_id
from generator.random_walk import DEFAULT_POINTS, check_points
from generator.torus import check_axis, check_longitude, check_radius
from robot.animation import Animation


def generate_animation(valence: float, radius: float, *, axis: str = "LD1", longitude: int = 0,
                       random: bool = False, seed: int = 0, points: int = DEFAULT_POINTS,
                       checkpoint: str | Path | None = None) -> Animation:
    """A torus longitude (or a seeded random walk of ``points`` Gaussian samples with std ``radius``)
    decoded with c = ``valence``. Arguments are checked before the checkpoint is loaded."""
    check_valence(valence), check_radius(radius)
    if random:
        check_points(points)
    else:
        check_axis(axis), check_longitude(longitude)
    gen = Generator.from_checkpoint(checkpoint)
    if random:
        return gen.random_animation(valence, radius, seed, points)
    return gen.torus_animation(valence, radius, axis, longitude, library_id(valence, radius, axis, longitude))


def library_id(valence: float, radius: float, axis: str, longitude: int) -> str | None:
    """The library's stimulus id when valence and radius are the paper's levels, else None."""
    v = next((name for name, c in V_LEVELS.items() if c == float(valence)), None)
    a = next((name for name, r in A_LEVELS.items() if r == float(radius)), None)
    return stimulus_id(v, a, axis, longitude) if v and a else None


def generate(valence: float, radius: float, *, fmt: str | None = None, out: str | Path | None = None,
             **options) -> tuple[str, Path | None]:
    """Generate and export: writes ``out`` (format from ``fmt`` or its suffix) and returns ``("", out)``,
    or, without ``out``, returns the text (``fmt``, default JSON) and ``None``."""
    if out is not None:
        fmt = format_for(out, fmt)  # a bad suffix fails before any decoding
        return "", export_animation(generate_animation(valence, radius, **options), out, fmt)
    return render(generate_animation(valence, radius, **options), fmt or "json"), None
