"""The paper's mirroring augmentation: every animation mirrored left-right, ids suffixed ``_tr``.

Rules (``robot.pepper``; the paper's Section "Training dataset" and the dataset's README): swap
the whole left and right arm chains; after the swap invert the sign of every arm Roll and Yaw
joint on both sides; invert HeadYaw and HipRoll. The eye LEDs stay as recorded unless
``mirror_eye_leds=True``. 36 animations / 5,074 frames become 72 / 10,148.
"""
from __future__ import annotations

import numpy as np

from generator.dataset import ReblDataset
from robot.pepper import (ARM_CHAIN, EYES, JOINT_NAMES, LED_COLUMNS, LEDS_PER_EYE,
                          MIRROR_SIGN_FLIP_ARM, MIRROR_SIGN_FLIP_BODY, MIRROR_SUFFIX)

_J = {name: i for i, name in enumerate(JOINT_NAMES)}

# Source column of each mirrored joint column: L<part> <- R<part> and vice versa.
_JOINT_SOURCE = np.array([
    _J[("R" + n[1:]) if n[0] == "L" and n[1:] in ARM_CHAIN else
       ("L" + n[1:]) if n[0] == "R" and n[1:] in ARM_CHAIN else n]
    for n in JOINT_NAMES
])
_JOINT_SIGN = np.array([
    -1.0 if (n[1:] in MIRROR_SIGN_FLIP_ARM and n[0] in "LR") or n in MIRROR_SIGN_FLIP_BODY else 1.0
    for n in JOINT_NAMES
])

# Optional LED mirroring (issue 2): swap the eyes and mirror the ring index, LED k at 45*k degrees
# going to LED (8 - k) % 8 at -45*k degrees, a reflection about the ring's 0/180-degree axis.
_L = {name: i for i, name in enumerate(LED_COLUMNS)}
_OTHER_EYE = {EYES[0]: EYES[1], EYES[1]: EYES[0]}
_LED_SOURCE = np.array([
    _L[f"{_OTHER_EYE[c[0]]}{(LEDS_PER_EYE - int(c[1])) % LEDS_PER_EYE}{c[2]}"] for c in LED_COLUMNS
])


def mirror_joints(joints: np.ndarray) -> np.ndarray:
    """(n, 17) radians -> the left-right mirrored postures, (n, 17)."""
    joints = np.asarray(joints, dtype=np.float64)
    return joints[:, _JOINT_SOURCE] * _JOINT_SIGN


def mirror_leds(leds: np.ndarray) -> np.ndarray:
    """(n, 48) -> eyes swapped and ring index mirrored, (n, 48)."""
    return np.asarray(leds, dtype=np.float64)[:, _LED_SOURCE]


def mirror(dataset: ReblDataset, mirror_eye_leds: bool = False) -> ReblDataset:
    """The recordings followed by their mirror images (ids + ``_tr``), labels copied."""
    if dataset.augmentation != "none":
        raise ValueError(f"dataset is already augmented ({dataset.augmentation}); mirror the recordings once")
    mirrored_ids = np.array([i + MIRROR_SUFFIX for i in dataset.ids], dtype=object)
    labels = dict(dataset.labels)
    labels.update({i + MIRROR_SUFFIX: lab for i, lab in dataset.labels.items()})
    leds = mirror_leds(dataset.leds) if mirror_eye_leds else dataset.leds
    return ReblDataset(
        ids=np.concatenate([dataset.ids, mirrored_ids]),
        joints=np.vstack([dataset.joints, mirror_joints(dataset.joints)]),
        leds=np.vstack([dataset.leds, leds]),
        labels=labels, sha256=dataset.sha256, source=dataset.source,
        augmentation="mirror+leds" if mirror_eye_leds else "mirror",
    )


def source_id(animation_id: str) -> str:
    """The recorded animation a (possibly mirrored) id comes from: ``Happy_4_tr`` -> ``Happy_4``."""
    return animation_id[: -len(MIRROR_SUFFIX)] if animation_id.endswith(MIRROR_SUFFIX) else animation_id
