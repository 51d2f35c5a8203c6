"""The 36 hand-designed REBL-Pepper animations as :class:`~robot.animation.Animation` objects."""
from __future__ import annotations

from pathlib import Path

from generator.dataset import ReblDataset, load_rebl
from robot.animation import Animation


def animations_of(dataset: ReblDataset) -> list[Animation]:
    """One Animation per animation id, in file order, with its labels and provenance in ``meta``."""
    out = []
    for animation_id in dataset.animation_ids:
        rows = dataset.frames_of(animation_id)
        valence, arousal = dataset.labels[animation_id]
        meta = {"source": "designed", "valence": valence, "arousal": arousal,
                "dataset_sha256": dataset.sha256, "augmentation": dataset.augmentation}
        out.append(Animation(animation_id, dataset.joints[rows].copy(), dataset.leds[rows].copy(), meta=meta))
    return out


def designed_animations(data_dir: str | Path) -> list[Animation]:
    """The 36 recorded animations of ``data_dir`` (validated by ``load_rebl``), ids as in the
    dataset (``Happy_4``), ``meta`` holding ``valence`` and ``arousal``."""
    return animations_of(load_rebl(data_dir))
