"""Where the robot layer finds animations: a registered stimulus catalogue, the REBL-Pepper
designed animations, or a CSV/JSON file in the generator's formats.

The robot layer imports nothing from the study app. An app that keeps stimuli registers them with
:func:`use_stimuli` (the study app does so in ``StudyConfig.ready``, with
``study.stimuli.catalogue.StimulusCatalogue``); once its catalogue has stimuli it is the whole catalogue.
A catalogue may hold several library versions (generated ids repeat in every version): ``library``
(a version's key, e.g. the study's ``LibraryVersion`` pk; None: the version a new study gets)
picks one. Without a catalogue, or before stimuli are imported, the 36 designed animations come
from :func:`use_designed` (the generator app's reader of ``settings.REBL_DATA``).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Protocol

from robot.animation import Animation, AnimationError, load_animation

FILTERS = ("kind", "v_cond", "a_cond", "axis")


class CatalogueError(LookupError):
    """No animation of that name or file."""


class StimulusSource(Protocol):
    """A catalogue of stimuli kept elsewhere (the study's ``Stimulus`` table)."""

    def available(self) -> bool:
        """True once it holds stimuli (then it is the whole catalogue)."""

    def rows(self, filters: dict[str, str], library: int | None = None) -> list[dict[str, Any]]:
        """Rows of ``library`` with ``animation``, ``kind``, ``v_cond``, ``a_cond``, ``axis``,
        ``n_frames``, ``duration``, equal to ``filters`` on those keys."""

    def get(self, ref: str, library: int | None = None) -> Animation | None:
        """The stimulus ``ref`` of ``library``, or None."""

    def libraries(self) -> list[tuple[int, str]]:
        """(key, label) of every library version, newest first."""

    def study_library(self, study: str, owner: str | None = None) -> int | None:
        """The key of the library version study ``study`` (of ``owner``) uses; LookupError naming
        what is missing or ambiguous."""


_source: StimulusSource | None = None


def use_stimuli(source: StimulusSource | None) -> None:
    """Make ``source`` the catalogue once it has stimuli (None: designed animations only)."""
    global _source
    _source = source


def _stimuli() -> StimulusSource | None:
    """The registered catalogue when it holds stimuli, else None."""
    return _source if _source is not None and _source.available() else None


def library_choices() -> list[tuple[int, str]]:
    """(key, label) of every library version, newest first; empty without a catalogue."""
    return _source.libraries() if _source is not None and _source.available() else []


def study_library(study: str, owner: str | None = None) -> int | None:
    """The library version (key) that study ``study`` draws its stimuli from, for
    :func:`find_animation`; CatalogueError without a registered catalogue, LookupError for an
    unknown or ambiguous study."""
    if _source is None:
        raise CatalogueError(f"study {study!r}: no stimulus catalogue is registered (the study app is not installed)")
    return _source.study_library(study, owner)


_designed_source: Callable[[], list[Animation]] | None = None


def use_designed(source: Callable[[], list[Animation]] | None) -> None:
    """Where the designed animations come from when no stimuli are registered: a function that
    returns them (the generator app registers its reader of ``settings.REBL_DATA`` in
    ``GeneratorConfig.ready``, so the robot layer imports nothing from the generator)."""
    global _designed_source
    _designed_source = source


def _designed() -> list[Animation]:
    if _designed_source is None:
        raise CatalogueError("no designed animations are registered (robot.catalogue.use_designed)")
    return _designed_source()


def list_animations(library: int | None = None, **filters: str) -> list[dict[str, Any]]:
    """Catalogue rows (``animation``, ``kind``, ``v_cond``, ``a_cond``, ``axis``, ``n_frames``,
    ``duration``) of ``library``'s catalogue, filtered by equality on any of :data:`FILTERS`
    (empty values ignored)."""
    wanted = {k: v for k, v in filters.items() if k in FILTERS and v}
    stimuli = _stimuli()
    if stimuli is not None:
        return stimuli.rows(wanted, library)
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
    stimuli = _stimuli()
    if stimuli is not None:  # imported stimuli are the whole catalogue
        animation = stimuli.get(ref, library)
        if animation is None:
            raise CatalogueError(f"no stimulus, designed animation or .json/.csv file named {ref!r}")
        return animation
    try:
        for animation in _designed():
            if animation.id == ref:
                return animation
    except (AnimationError, OSError, ValueError) as exc:
        raise CatalogueError(f"no stimulus {ref!r}, and the dataset could not be read: {exc}") from None
    raise CatalogueError(f"no stimulus, designed animation or .json/.csv file named {ref!r}")
