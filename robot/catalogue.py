"""Where the robot layer finds animations: the study's stimuli, the REBL-Pepper designed
animations, or a CSV/JSON file in the generator's formats.

The study's ``Stimulus`` table (``study.models``) is the catalogue once stimuli are imported: the
designed stimuli and one library version's generated ones (``library``, a ``LibraryVersion`` pk;
default: the version a new study gets), since generated ids repeat in every version; before
that, the 36 designed animations are read from the dataset (``settings.REBL_DATA``).
Django is imported lazily, so plain-Python users of ``robot`` never need it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from generator.animation import Animation, AnimationError, load_animation

FILTERS = ("kind", "v_cond", "a_cond", "axis")


class CatalogueError(LookupError):
    """No animation of that name or file."""


def _stimuli(library: int | None = None):
    """The stimuli of the designed set and of ``library`` (default: the version a new study
    gets), or None when the study app or its tables are not there."""
    try:
        from django.db import DatabaseError
        from study.models import LibraryVersion, Stimulus
    except Exception:  # no Django settings or no study app: plain-Python use of the robot layer
        return None
    try:
        Stimulus.objects.exists()  # raises when the table does not exist yet
        return Stimulus.of_library(library if library is not None else LibraryVersion.objects.for_new_study())
    except DatabaseError:
        return None


def library_choices() -> list[tuple[int, str]]:
    """(pk, label) of every library version, newest first; empty without the study app."""
    try:
        from django.db import DatabaseError
        from study.models import LibraryVersion
    except Exception:
        return []
    try:
        return list(LibraryVersion.objects.values_list("pk", "label"))
    except DatabaseError:
        return []


def _designed() -> list[Animation]:
    from django.conf import settings
    from generator.designed import designed_animations

    return designed_animations(settings.REBL_DATA)


def list_animations(library: int | None = None, **filters: str) -> list[dict[str, Any]]:
    """Catalogue rows (``animation``, ``kind``, ``v_cond``, ``a_cond``, ``axis``, ``n_frames``,
    ``duration``) of ``library``'s catalogue, filtered by equality on any of :data:`FILTERS`
    (empty values ignored)."""
    wanted = {k: v for k, v in filters.items() if k in FILTERS and v}
    stimuli = _stimuli(library)
    if stimuli is not None and stimuli.exists():
        rows = [{"animation": s.animation, "kind": s.kind, "v_cond": s.v_cond, "a_cond": s.a_cond,
                 "axis": s.axis, "n_frames": s.n_frames, "duration": s.duration}
                for s in stimuli.filter(**wanted).order_by("kind", "animation")]
        return rows
    rows = [{"animation": a.id, "kind": "designed", "v_cond": "", "a_cond": "", "axis": "",
             "n_frames": a.n_frames, "duration": a.duration} for a in _designed()]
    return [r for r in rows if all(r[k] == v for k, v in wanted.items())]


def filter_choices(library: int | None = None) -> dict[str, list[str]]:
    """The values each filter can take in the catalogue of ``library``."""
    rows = list_animations(library)
    return {k: sorted({r[k] for r in rows if r[k]}) for k in FILTERS}


def find_animation(ref: str, library: int | None = None) -> Animation:
    """The animation named ``ref``: a ``.json``/``.csv`` file, else a stimulus id of ``library``'s
    catalogue (once stimuli are imported), else a designed animation of the dataset. Raises
    :class:`CatalogueError` or ``AnimationError``."""
    path = Path(ref)
    if path.suffix.lower() in {".json", ".csv"}:
        return load_animation(path)  # AnimationError names the file and what is wrong
    stimuli = _stimuli(library)
    if stimuli is not None and stimuli.exists():  # imported stimuli are the whole catalogue
        row = stimuli.filter(animation=ref).first()
        if row is None:
            raise CatalogueError(f"no stimulus, designed animation or .json/.csv file named {ref!r}")
        return row.to_animation()
    try:
        for animation in _designed():
            if animation.id == ref:
                return animation
    except (AnimationError, OSError, ValueError) as exc:
        raise CatalogueError(f"no stimulus {ref!r}, and the dataset could not be read: {exc}") from None
    raise CatalogueError(f"no stimulus, designed animation or .json/.csv file named {ref!r}")
