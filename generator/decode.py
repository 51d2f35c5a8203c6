"""Decode latent trajectories into animations: the CVAE decoder, then denormalise and clamp.

Each latent point gets the valence label c concatenated (the paper's valence conditioning); the
decoder's 66 outputs in [0, 1] are 17 normalised joints, 48 eye LEDs and the reconstructed label.
Joints are denormalised to radians with the checkpoint's limits and clamped to the NAOqi limits,
LEDs clipped to [0, 1]; one latent point per frame at 25 fps.
"""
from __future__ import annotations

import copy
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
    """Decoder outputs for latent points ``z`` (n, 3) with labels ``c`` (n,): (n, 66) in [0, 1].

    The same on every CPU: the decoder runs in float64 (a copy of its float32 weights) and the
    outputs are rounded to float32. In float32 the result depends on the CPU kernel (the matrix
    products' summation order and fused multiply-adds differ between SSE, AVX2 and AVX-512:
    one ulp here and there, and a different library); in float64 those differences are about
    1e-16, far below float32's rounding step, so rounding to float32 removes them (it would
    flip only a value lying within 1e-16 of a float32 rounding boundary). Inputs are rounded to
    float32 first for the same reason. ``tests/generator/test_library.py`` pins the library's hash.
    """
    z = np.asarray(z, dtype=np.float32).astype(np.float64)
    c = np.asarray(c, dtype=np.float32).astype(np.float64).reshape(-1, 1)
    out = np.empty((len(z), model.config.input_dim), dtype=np.float64)
    precise = copy.deepcopy(model).to(device="cpu", dtype=torch.float64)
    precise.eval()  # dropout off: decoding is deterministic
    with torch.no_grad():
        for start in range(0, len(z), CHUNK):
            stop = start + CHUNK
            decoded = precise.decode(torch.from_numpy(z[start:stop]), torch.from_numpy(c[start:stop]))
            out[start:stop] = decoded.to(torch.float32).numpy()
    return out


def to_frames(decoded: np.ndarray, scaler: JointScaler) -> tuple[np.ndarray, np.ndarray]:
    """(n, 66) decoder outputs -> joints (n, 17) radians within the NAOqi limits, LEDs (n, 48) in [0, 1]."""
    joints, leds, _ = from_model_output(decoded, scaler)
    # In place: np.clip with per-column bounds was 0.5 s of the library's 82,080 frames.
    np.minimum(np.maximum(joints, _LO, out=joints), _HI, out=joints)
    leds = np.minimum(np.maximum(leds, 0.0), 1.0)  # a contiguous copy, not a view of the decoder's outputs
    return joints, leds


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
                        animation_id: str | None = None, steps_per_segment: int | None = None) -> Animation:
        """One longitude of the horn torus of ``radius`` around ``axis``, decoded with c = ``valence``,
        ``steps_per_segment`` interpolation steps (default: the paper's for the radius)."""
        valence, radius = check_valence(valence), check_radius(radius)
        check_axis(axis), check_longitude(longitude)
        steps = steps_per_segment if steps_per_segment is not None else steps_for_radius(radius)
        path = bspline_path(longitude_points(radius, axis, longitude), steps)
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
