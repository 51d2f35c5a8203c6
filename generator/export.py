"""Export any animation, designed or generated: CSV (the dataset's layout), JSON (what the players
read) or a Choregraphe timeline (``.xar``, joints only, see :mod:`generator.xar`)."""
from __future__ import annotations

import os
from pathlib import Path

from generator.animation import Animation
from generator.xar import MAX_ERROR_DEG, to_xar

FORMATS: tuple[str, ...] = ("csv", "json", "xar")


class ExportError(ValueError):
    """An export format or destination that cannot be used."""


def render(animation: Animation, fmt: str, *, max_error_deg: float = MAX_ERROR_DEG) -> str:
    """The animation as the text of a ``csv``, ``json`` or ``xar`` file."""
    if fmt == "csv":
        return animation.to_csv()
    if fmt == "json":
        return animation.to_json() + "\n"
    if fmt == "xar":
        return to_xar(animation, max_error_deg=max_error_deg)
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
                     max_error_deg: float = MAX_ERROR_DEG) -> Path:
    """Write the animation to ``path`` in ``fmt`` (default: from the suffix). The file appears
    whole or not at all (written beside it, then renamed)."""
    path = Path(path)
    text = render(animation, format_for(path, fmt), max_error_deg=max_error_deg)
    if not path.parent.exists():
        raise ExportError(f"{path}: the directory {path.parent} does not exist")
    tmp = path.with_name(f".{path.name}.part")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path
