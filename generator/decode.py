"""Decode latent trajectories into animations: the CVAE decoder, then denormalise and clamp.

Each latent point gets the valence label c concatenated (the paper's valence conditioning); the
decoder's 66 outputs in [0, 1] are 17 normalised joints, 48 eye LEDs and the reconstructed label.
Joints are denormalised to radians with the checkpoint's limits and clamped to the NAOqi limits,
LEDs clipped to [0, 1]; one latent point per frame at 25 fps.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from generator.checkpoint import load_checkpoint
from generator.checkpoint_file import checkpoint_path, file_sha256
from generator.interpolate import bspline_path, steps_for_radius
from generator.model import CVAE
from generator.normalise import JointScaler, from_model_output
from generator.random_walk import DEFAULT_POINTS, random_trajectory
from generator.torus import SamplingError, check_axis, check_longitude, check_radius, longitude_points
from robot.animation import Animation
from robot.pepper import FPS, JOINT_LIMITS, JOINT_NAMES

_LO = np.array([JOINT_LIMITS[j][0] for j in JOINT_NAMES])
_HI = np.array([JOINT_LIMITS[j][1] for j in JOINT_NAMES])
CHUNK = 65536  # latent points per decoder call: bounds memory (the library is 82,080 points)


def check_valence(valence: float) -> float:
    """``valence`` as a float in [0, 1] (0 negative, 0.5 neutral, 1 positive), or a SamplingError."""
    try:
        value = float(valence)
    except (TypeError, ValueError):
        raise SamplingError(f"valence must be a number in [0, 1], got {valence!r}") from None
    if not (np.isfinite(value) and 0.0 <= value <= 1.0):
        raise SamplingError(f"valence must be in [0, 1] (0 negative, 0.5 neutral, 1 positive), got {valence!r}")
    return value


def decode_points(model: CVAE, z: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Decoder outputs for latent points ``z`` (n, 3) with labels ``c`` (n,): (n, 66) in [0, 1]."""
    z = np.asarray(z, dtype=np.float32)
    c = np.asarray(c, dtype=np.float32).reshape(-1, 1)
    out = np.empty((len(z), model.config.input_dim), dtype=np.float64)
    model.eval()  # dropout off: decoding is deterministic
    with torch.no_grad():
        for start in range(0, len(z), CHUNK):
            stop = start + CHUNK
            out[start:stop] = model.decode(torch.from_numpy(z[start:stop]), torch.from_numpy(c[start:stop])).numpy()
    return out


def to_frames(decoded: np.ndarray, scaler: JointScaler) -> tuple[np.ndarray, np.ndarray]:
    """(n, 66) decoder outputs -> joints (n, 17) radians within the NAOqi limits, LEDs (n, 48) in [0, 1]."""
    joints, leds, _ = from_model_output(decoded, scaler)
    return np.clip(joints, _LO, _HI), np.clip(leds, 0.0, 1.0)


@dataclass
class Generator:
    """A trained CVAE with its normalisation and checkpoint hash: latent paths in, animations out."""

    model: CVAE
    scaler: JointScaler
    checkpoint_sha256: str = ""

    @classmethod
    def from_checkpoint(cls, path: str | Path | None = None) -> "Generator":
        """Load ``path`` (default: the committed ``fixtures/cvae_rebl.pt``); CheckpointError if unusable."""
        path = checkpoint_path(path)
        model, meta = load_checkpoint(path)
        return cls(model, meta["scaler"], file_sha256(path))

    def decode_paths(self, paths: Sequence[np.ndarray], cs: Sequence[float], ids: Sequence[str],
                     metas: Sequence[dict[str, Any]] | None = None, fps: float = FPS) -> list[Animation]:
        """Decode many latent paths (each (frames, 3)) with their labels in one batch."""
        if not (len(paths) == len(cs) == len(ids)):
            raise ValueError("paths, labels and ids must have the same length")
        metas = metas if metas is not None else [{} for _ in paths]
        lengths = [len(p) for p in paths]
        z = np.concatenate(paths, axis=0)
        c = np.repeat(np.array([check_valence(v) for v in cs], dtype=np.float64), lengths)
        joints, leds = to_frames(decode_points(self.model, z, c), self.scaler)
        bounds = np.cumsum([0] + lengths)
        return [Animation(i, joints[a:b], leds[a:b], fps, dict(m))
                for i, m, a, b in zip(ids, metas, bounds[:-1], bounds[1:])]

    def origin(self, valence: float) -> tuple[np.ndarray, np.ndarray]:
        """The decoded latent origin with label ``valence``: joints (17,), LEDs (48,)."""
        joints, leds = to_frames(decode_points(self.model, np.zeros((1, 3)), np.array([check_valence(valence)])),
                                 self.scaler)
        return joints[0], leds[0]

    def torus_animation(self, valence: float, radius: float, axis: str = "LD1", longitude: int = 0,
                        animation_id: str | None = None) -> Animation:
        """One longitude of the horn torus of ``radius`` around ``axis``, decoded with c = ``valence``."""
        valence, radius = check_valence(valence), check_radius(radius)
        check_axis(axis), check_longitude(longitude)
        path = bspline_path(longitude_points(radius, axis, longitude), steps_for_radius(radius))
        meta = {"kind": "generated", "mode": "torus", "c": valence, "radius": radius, "axis": axis,
                "longitude": int(longitude), "checkpoint": self.checkpoint_sha256}
        name = animation_id or f"gen_c{valence:g}_r{radius:g}_{axis}_{longitude}"
        return self.decode_paths([path], [valence], [name], [meta])[0]

    def random_animation(self, valence: float, sigma: float, seed: int, n_points: int = DEFAULT_POINTS,
                         animation_id: str | None = None) -> Animation:
        """A seeded Gaussian random walk (std ``sigma``, through the origin), decoded with c = ``valence``."""
        valence = check_valence(valence)
        path = random_trajectory(n_points, sigma, seed)
        meta = {"kind": "generated", "mode": "random", "c": valence, "radius": float(sigma), "seed": int(seed),
                "points": int(n_points), "checkpoint": self.checkpoint_sha256}
        name = animation_id or f"gen_c{valence:g}_random_s{sigma:g}_seed{seed}"
        return self.decode_paths([path], [valence], [name], [meta])[0]
