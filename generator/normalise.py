"""Min-max normalisation of the joints with the full NAOqi limits, and its exact inverse.

The paper rescales every joint to [0, 1] with its range; the LEDs and the valence label are in
[0, 1] already. A CVAE sample is 66 values: 17 normalised joints, 48 LEDs, the label c.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot.pepper import JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS

N_JOINTS, N_LEDS = len(JOINT_NAMES), len(LED_COLUMNS)
FEATURE_NAMES: tuple[str, ...] = JOINT_NAMES + LED_COLUMNS + ("valence",)  # the 66 model columns


@dataclass(frozen=True)
class JointScaler:
    """Per-joint min-max scaling: ``u = (q - lo) / (hi - lo)``, ``q = lo + u * (hi - lo)``."""

    lo: tuple[float, ...]
    hi: tuple[float, ...]

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.lo, float), np.asarray(self.hi, float)
        if lo.shape != (N_JOINTS,) or hi.shape != (N_JOINTS,):
            raise ValueError(f"joint limits must have {N_JOINTS} values each, got {lo.shape} and {hi.shape}")
        if not np.all(hi > lo):
            raise ValueError("every joint's upper limit must exceed its lower limit")

    def normalise(self, joints: np.ndarray) -> np.ndarray:
        """(n, 17) radians -> (n, 17) in [0, 1] (float64)."""
        lo, hi = np.asarray(self.lo), np.asarray(self.hi)
        return (np.asarray(joints, dtype=np.float64) - lo) / (hi - lo)

    def denormalise(self, unit: np.ndarray) -> np.ndarray:
        """(n, 17) in [0, 1] -> (n, 17) radians (float64); the exact inverse of ``normalise``."""
        lo, hi = np.asarray(self.lo), np.asarray(self.hi)
        return lo + np.asarray(unit, dtype=np.float64) * (hi - lo)

    def to_dict(self) -> dict[str, list[float]]:
        """Limits by joint name: what a checkpoint stores."""
        return {name: [lo, hi] for name, lo, hi in zip(JOINT_NAMES, self.lo, self.hi)}

    @classmethod
    def from_dict(cls, limits: dict[str, list[float]]) -> "JointScaler":
        missing = [j for j in JOINT_NAMES if j not in limits]
        if missing:
            raise ValueError(f"normalisation limits lack joint(s) {', '.join(missing)}")
        return cls(tuple(float(limits[j][0]) for j in JOINT_NAMES),
                   tuple(float(limits[j][1]) for j in JOINT_NAMES))


NAOQI_SCALER = JointScaler(tuple(JOINT_LIMITS[j][0] for j in JOINT_NAMES),
                           tuple(JOINT_LIMITS[j][1] for j in JOINT_NAMES))


def normalise_joints(joints: np.ndarray, scaler: JointScaler = NAOQI_SCALER) -> np.ndarray:
    """(n, 17) radians -> (n, 17) in [0, 1] with the full NAOqi limits."""
    return scaler.normalise(joints)


def denormalise_joints(unit: np.ndarray, scaler: JointScaler = NAOQI_SCALER) -> np.ndarray:
    """(n, 17) in [0, 1] -> (n, 17) radians."""
    return scaler.denormalise(unit)


def to_model_input(joints: np.ndarray, leds: np.ndarray, valence: np.ndarray,
                   scaler: JointScaler = NAOQI_SCALER) -> np.ndarray:
    """(n, 17) rad, (n, 48), (n,) -> (n, 66) float64 CVAE input in ``FEATURE_NAMES`` order."""
    c = np.asarray(valence, dtype=np.float64).reshape(-1, 1)
    return np.hstack([scaler.normalise(joints), np.asarray(leds, dtype=np.float64), c])


def from_model_output(x: np.ndarray, scaler: JointScaler = NAOQI_SCALER
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n, 66) model values -> joints (n, 17) rad, LEDs (n, 48), label (n,); no clamping."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != len(FEATURE_NAMES):
        raise ValueError(f"expected (n, {len(FEATURE_NAMES)}) model values, got {x.shape}")
    return scaler.denormalise(x[:, :N_JOINTS]), x[:, N_JOINTS:N_JOINTS + N_LEDS], x[:, -1]
