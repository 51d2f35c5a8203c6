"""The 36 hand-designed REBL-Pepper animations as :class:`~robot.animation.Animation` objects,
with their recording glitches repaired (:mod:`generator.repair`; the dataset's files stay as
they are)."""
from __future__ import annotations

from pathlib import Path

from generator.dataset import ReblDataset, load_rebl
from generator.repair import repaired
from robot.animation import Animation


def animations_of(dataset: ReblDataset, *, repair: bool = True) -> list[Animation]:
    """One Animation per animation id, in file order, with its labels and provenance in ``meta``;
    with ``repair`` (the default: what the study shows and the robot plays) the glitch repairs
    applied and listed in ``meta["repairs"]``, else the frames exactly as recorded."""
    out = []
    for animation_id in dataset.animation_ids:
        rows = dataset.frames_of(animation_id)
        valence, arousal = dataset.labels[animation_id]
        meta = {"source": "designed", "valence": valence, "arousal": arousal,
                "dataset_sha256": dataset.sha256, "augmentation": dataset.augmentation}
        animation = Animation(animation_id, dataset.joints[rows].copy(), dataset.leds[rows].copy(), meta=meta)
        out.append(repaired(animation) if repair else animation)
    return out


def designed_animations(data_dir: str | Path, *, repair: bool = True) -> list[Animation]:
    """The 36 recorded animations of ``data_dir`` (validated by ``load_rebl``), ids as in the
    dataset (``Happy_4``), ``meta`` holding ``valence`` and ``arousal`` (and ``repairs``: see
    :func:`animations_of`)."""
    return animations_of(load_rebl(data_dir), repair=repair)
