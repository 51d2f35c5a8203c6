"""Importing the stimuli: the 36 designed animations of the REBL-Pepper dataset and the 216
generated ones of a library built from a generator checkpoint.

Each generated library is stored as a library version (``LibraryVersion``), keyed by the
checkpoint's SHA-256 and the sampling settings; a study keeps the version it was created with,
so a new checkpoint's library is a new version beside the old one and no running study's
stimuli change. Designed stimuli belong to no version and are shared: the versions imported
since the designed animations' glitch repairs (``generator.repair``; sampling ``"designed":
"repaired"``) show the repaired set, the versions before (``"recorded"``) the set as it was stored.

Importing is idempotent: an animation already stored (in the same version) with the same frames
(SHA-256) is left as it is. One whose frames differ is replaced only if no participant has been
shown it; otherwise the import stops (``StimulusError``) before changing anything, since answers
refer to it.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from django.db import transaction
from tqdm import tqdm

from generator.checkpoint_file import checkpoint_path, file_sha256
from generator.library_key import library_key, sampling
from generator.torus import SamplingError
from robot.animation import Animation
from study.models import LibraryVersion, Stimulus
from study.stimuli import served

PROVENANCE = ("source", "v_cond", "a_cond", "c", "radius", "axis", "longitude", "checkpoint")


class StimulusError(ValueError):
    """The stimuli cannot be imported as asked."""


@dataclass
class ImportReport:
    created: int = 0
    replaced: int = 0
    unchanged: int = 0
    library: LibraryVersion | None = None  # the version imported into (generated stimuli)
    new_library: bool = False

    def __str__(self) -> str:
        counts = f"{self.created} new, {self.replaced} replaced, {self.unchanged} unchanged"
        if self.library is None:
            return counts
        return f"{'new ' if self.new_library else ''}library version {self.library.label}: {counts}"


def save_stimuli(items: list[tuple[Animation, str, dict]], progress: bool = True,
                 library: LibraryVersion | None = None) -> ImportReport:
    """Store ``(animation, kind, provenance)`` items in one transaction: designed ones without
    ``library``, generated ones in ``library``."""
    report = ImportReport(library=library)
    with transaction.atomic():
        # Shared designed stimuli: the repaired set only (the set stored as recorded, before the
        # glitch repairs, stays as it was for the versions that show it).
        stored = Stimulus.objects.filter(library=library, animation__in=[a.id for a, _, _ in items])
        existing = {s.animation: s for s in (stored if library is not None else stored.filter(glitch_repair=True))}
        for animation, kind, provenance in tqdm(items, desc="importing stimuli", unit="animation", disable=not progress):
            if (kind == Stimulus.Kind.GENERATED) != (library is not None):
                raise StimulusError(f"stimulus {animation.id}: a {kind} stimulus "
                                    f"{'needs' if library is None else 'cannot have'} a library version; nothing was imported")
            new = Stimulus.from_animation(animation, kind, **{k: provenance.get(k, Stimulus._meta.get_field(k).get_default())
                                                                for k in PROVENANCE})
            new.library = library
            old = existing.get(animation.id)
            if old is None:
                new.save()
                served.store(new)
                report.created += 1
            elif old.sha256 == new.sha256 and old.kind == kind:
                report.unchanged += 1
            elif old.presentations.exists():
                raise StimulusError(
                    f"stimulus {animation.id}: its frames differ from the stored ones (SHA-256 {old.sha256[:12]}... vs "
                    f"{new.sha256[:12]}...), and participants have been shown the stored one; nothing was imported")
            else:
                new.pk = old.pk
                new.save()
                served.store(new)
                report.replaced += 1
    return report


def import_designed(data_dir: str | Path, progress: bool = True) -> ImportReport:
    """The 36 designed animations of the dataset at ``data_dir`` (DatasetError if it is not valid),
    their recording glitches repaired (generator.repair), as the shared designed set of the
    versions with ``"designed": "repaired"``; the set stored as recorded is left as it is."""
    from generator.designed import designed_animations

    return save_stimuli([(a, "designed", {"source": a.id}) for a in designed_animations(data_dir)], progress)


def _sampling(steps: str) -> dict:
    try:
        return sampling(steps)
    except SamplingError as exc:
        raise StimulusError(str(exc)) from None


def library_imported(checkpoint: str | Path | None = None, steps: str = "radius") -> LibraryVersion | None:
    """The stored version of ``checkpoint``'s library with ``steps``, None if it was never imported;
    without loading torch (quickstart asks on every run). StimulusError if the checkpoint cannot be
    read or ``steps`` names no variant."""
    settings, path = _sampling(steps), checkpoint_path(checkpoint)
    try:
        sha = file_sha256(path)
    except OSError as exc:
        raise StimulusError(f"checkpoint {path}: cannot be read ({exc.strerror or exc})") from None
    return LibraryVersion.objects.filter(key=library_key(sha, settings)).first()


def import_generated(checkpoint: str | Path | None = None, progress: bool = True, *, steps: str = "radius") -> ImportReport:
    """The 216 generated animations of the library built from ``checkpoint`` (default: the
    committed one; CheckpointError if it is missing or unusable) with ``steps`` ("radius", the
    paper's, or "constant"), as the library version of that checkpoint and sampling: a new version
    the first time, the stored one again after (then nothing changes)."""
    from generator.library import build_library  # imports torch: only when a library is built

    settings, path = _sampling(steps), checkpoint_path(checkpoint)
    items = build_library(path, steps=steps)
    checkpoints = {item.row["checkpoint"] for item in items}
    if len(checkpoints) != 1:
        raise StimulusError(f"the library of {path} names {len(checkpoints)} checkpoints, expected one")
    sha = checkpoints.pop()
    with transaction.atomic():
        library, created = LibraryVersion.objects.get_or_create(
            key=library_key(sha, settings),
            defaults={"checkpoint": sha, "sampling": settings, "checkpoint_file": str(path)})
        report = save_stimuli([(item.animation, "generated", item.row) for item in items], progress, library)
    report.new_library = created
    return report
