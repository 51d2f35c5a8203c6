"""Importing the stimuli: the 36 designed animations of the REBL-Pepper dataset and the 216
generated ones of the library built from the committed checkpoint.

Importing is idempotent: an animation already stored with the same frames (SHA-256) is left as
it is. One whose frames differ is replaced only if no participant has been shown it; otherwise
the import stops (``StimulusError``) before changing anything, since answers refer to it.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from django.db import transaction
from tqdm import tqdm

from generator.animation import Animation
from study import animation_cache
from study.models import Stimulus

PROVENANCE = ("source", "v_cond", "a_cond", "c", "radius", "axis", "longitude", "checkpoint")


class StimulusError(ValueError):
    """The stimuli cannot be imported as asked."""


@dataclass
class ImportReport:
    created: int = 0
    replaced: int = 0
    unchanged: int = 0

    def __str__(self) -> str:
        return f"{self.created} new, {self.replaced} replaced, {self.unchanged} unchanged"


def save_stimuli(items: list[tuple[Animation, str, dict]], progress: bool = True) -> ImportReport:
    """Store ``(animation, kind, provenance)`` items in one transaction."""
    report = ImportReport()
    with transaction.atomic():
        existing = {s.animation: s for s in Stimulus.objects.filter(animation__in=[a.id for a, _, _ in items])}
        for animation, kind, provenance in tqdm(items, desc="importing stimuli", unit="animation", disable=not progress):
            new = Stimulus.from_animation(animation, kind, **{k: provenance.get(k, Stimulus._meta.get_field(k).get_default())
                                                                for k in PROVENANCE})
            old = existing.get(animation.id)
            if old is None:
                new.save()
                animation_cache.store(new)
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
                animation_cache.store(new)
                report.replaced += 1
    return report


def import_designed(data_dir: str | Path, progress: bool = True) -> ImportReport:
    """The 36 designed animations of the dataset at ``data_dir`` (DatasetError if it is not valid)."""
    from generator.designed import designed_animations

    return save_stimuli([(a, "designed", {"source": a.id}) for a in designed_animations(data_dir)], progress)


def import_generated(checkpoint: str | Path | None = None, progress: bool = True) -> ImportReport:
    """The 216 generated animations of the library built from ``checkpoint`` (default: the committed
    one; CheckpointError if it is missing or unusable)."""
    from generator.library import build_library

    items = build_library(checkpoint)
    return save_stimuli([(item.animation, "generated", item.row) for item in items], progress)
