"""Train/validation splits of the (augmented) frames, seeded.

``frames``: the paper's split, all frames shuffled and the first 80 % used for training.
``animation``: whole animations on one side, each recording with its mirror (``_tr``), because
frames of one animation on both sides make the validation loss look flatter than it is.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from generator.augment import source_id

SPLITS = ("frames", "animation")


@dataclass(frozen=True)
class Split:
    """Row indices into the dataset: ``train`` and ``val`` (disjoint, covering every frame)."""

    kind: str
    seed: int
    train: np.ndarray
    val: np.ndarray


def split_frames(n_frames: int, seed: int, train_fraction: float = 0.8) -> Split:
    """Shuffle all frames with ``seed``; the first ``int(train_fraction * n)`` train."""
    order = np.random.default_rng(seed).permutation(n_frames)
    n_train = int(train_fraction * n_frames)
    return Split("frames", seed, np.sort(order[:n_train]), np.sort(order[n_train:]))


def split_by_animation(ids: np.ndarray, seed: int, train_fraction: float = 0.8) -> Split:
    """Shuffle the recorded animations with ``seed``; take them (each with its mirror) into the
    training side until it holds ``train_fraction`` of the frames; the rest validate."""
    groups = np.array([source_id(i) for i in ids], dtype=object)
    names = np.array(sorted(set(groups)), dtype=object)
    if names.size < 2:
        raise ValueError("a split by animation needs at least two animations")
    order = np.random.default_rng(seed).permutation(names.size)
    sizes = {g: int(n) for g, n in zip(*np.unique(groups, return_counts=True))}
    train_names: set[str] = set()
    n_train = 0
    for name in names[order][:-1]:  # at least one animation validates
        if n_train >= train_fraction * len(ids):
            break
        train_names.add(name)
        n_train += sizes[name]
    in_train = np.array([g in train_names for g in groups])
    return Split("animation", seed, np.flatnonzero(in_train), np.flatnonzero(~in_train))


def make_split(ids: np.ndarray, kind: str, seed: int, train_fraction: float = 0.8) -> Split:
    """``kind`` is ``"frames"`` (the paper's, default) or ``"animation"``."""
    if kind == "frames":
        return split_frames(len(ids), seed, train_fraction)
    if kind == "animation":
        return split_by_animation(ids, seed, train_fraction)
    raise ValueError(f"unknown split {kind!r}; expected one of {', '.join(SPLITS)}")
