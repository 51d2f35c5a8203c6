"""An animation: frames of 17 joint angles and 48 eye-LED values at a frame rate.

The one in-memory type that the generator produces, the robot layer plays and the study stores.
JSON (what the players read) and CSV (the REBL-Pepper dataset's column layout) round-trip exactly.
Plain Python and NumPy: no Django, no torch.
"""
from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robot.pepper import FPS, JOINT_NAMES, LED_COLUMNS

JSON_FORMAT = "pepper-animation/1"


class AnimationError(ValueError):
    """An animation file or array that does not describe a valid animation."""


@dataclass
class Animation:
    """``joints``: (n_frames, 17) radians in ``JOINT_NAMES`` order; ``leds``: (n_frames, 48) in [0, 1]
    in ``LED_COLUMNS`` order; ``fps``: frames per second; ``meta``: provenance (free-form)."""

    id: str
    joints: np.ndarray
    leds: np.ndarray
    fps: float = FPS
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.joints = np.asarray(self.joints, dtype=np.float64)
        self.leds = np.asarray(self.leds, dtype=np.float64)
        where = f"animation {self.id!r}"
        if self.joints.ndim != 2 or self.joints.shape[1] != len(JOINT_NAMES):
            raise AnimationError(f"{where}: joints must be (n_frames, {len(JOINT_NAMES)}), got {self.joints.shape}")
        if self.leds.ndim != 2 or self.leds.shape[1] != len(LED_COLUMNS):
            raise AnimationError(f"{where}: leds must be (n_frames, {len(LED_COLUMNS)}), got {self.leds.shape}")
        if self.joints.shape[0] != self.leds.shape[0]:
            raise AnimationError(f"{where}: {self.joints.shape[0]} joint frames but {self.leds.shape[0]} LED frames")
        if self.joints.shape[0] < 1:
            raise AnimationError(f"{where}: no frames")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise AnimationError(f"{where}: fps must be a positive number, got {self.fps!r}")

    @property
    def n_frames(self) -> int:
        return int(self.joints.shape[0])

    @property
    def duration(self) -> float:
        """Seconds from the first frame's onset to the end of the last frame."""
        return self.n_frames / self.fps

    def sha256(self) -> str:
        """SHA-256 of the frames as played: fps, then joints and LEDs as little-endian float64."""
        h = hashlib.sha256()
        h.update(repr(float(self.fps)).encode())
        h.update(np.ascontiguousarray(self.joints, dtype="<f8").tobytes())
        h.update(np.ascontiguousarray(self.leds, dtype="<f8").tobytes())
        return h.hexdigest()

    # --- JSON: what the players (NAOqi and the virtual Pepper) read -------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "format": JSON_FORMAT,
            "id": self.id,
            "fps": float(self.fps),
            "joint_names": list(JOINT_NAMES),
            "frames": self.joints.tolist(),
            "led_names": list(LED_COLUMNS),
            "led_frames": self.leds.tolist(),
            "meta": self.meta,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), separators=(",", ":"))

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "animation JSON") -> "Animation":
        for key in ("id", "fps", "joint_names", "frames", "led_names", "led_frames"):
            if key not in data:
                raise AnimationError(f"{source}: missing key {key!r}")
        if list(data["joint_names"]) != list(JOINT_NAMES):
            raise AnimationError(f"{source}: joint_names must be {list(JOINT_NAMES)}")
        if list(data["led_names"]) != list(LED_COLUMNS):
            raise AnimationError(f"{source}: led_names must be the 48 eye-LED columns in dataset order")
        try:
            joints = np.array(data["frames"], dtype=np.float64)
            leds = np.array(data["led_frames"], dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise AnimationError(f"{source}: frames are not numbers ({exc})") from None
        return cls(str(data["id"]), joints, leds, float(data["fps"]), dict(data.get("meta") or {}))

    @classmethod
    def from_json(cls, text: str, source: str = "animation JSON") -> "Animation":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise AnimationError(f"{source}: not valid JSON ({exc})") from None
        if not isinstance(data, dict):
            raise AnimationError(f"{source}: expected a JSON object")
        return cls.from_dict(data, source)

    # --- CSV: the dataset's column layout (index column, then 17 joints, then 48 LEDs) -------
    def to_csv(self) -> str:
        out = io.StringIO()
        out.write("," + ",".join(JOINT_NAMES + LED_COLUMNS) + "\n")
        # Python floats from tolist() and map(repr): the shortest text that reads back as the same
        # float64, without a numpy scalar per value (the library's 5.3 million values).
        for i, row in enumerate(np.hstack([self.joints, self.leds]).tolist()):
            out.write(f"{i}," + ",".join(map(repr, row)) + "\n")
        return out.getvalue()

    @classmethod
    def from_csv(cls, path: str | Path, id: str | None = None, fps: float = FPS) -> "Animation":
        """Read a CSV in the dataset's layout (an optional leading index column and ``id``
        column are accepted, as in ``generated_animations/*.csv``)."""
        import pandas as pd

        path = Path(path)
        try:
            df = pd.read_csv(path)
        except Exception as exc:  # pandas raises several types for unreadable files
            raise AnimationError(f"{path}: cannot be read as CSV ({exc})") from None
        missing = [c for c in JOINT_NAMES + LED_COLUMNS if c not in df.columns]
        if missing:
            raise AnimationError(f"{path}: missing columns {missing[:5]}{'...' if len(missing) > 5 else ''}")
        values = df[list(JOINT_NAMES + LED_COLUMNS)]
        bad = values.isna().to_numpy().nonzero()
        if len(bad[0]):
            row, col = bad[0][0], values.columns[bad[1][0]]
            raise AnimationError(f"{path}: row {row + 2}, column {col}: expected a number, found nothing")
        arr = values.to_numpy(dtype=np.float64)
        return cls(id or path.stem, arr[:, : len(JOINT_NAMES)], arr[:, len(JOINT_NAMES):], fps)


def load_animation(path: str | Path) -> Animation:
    """Load an animation from a ``.json`` or ``.csv`` file in the generator's formats."""
    path = Path(path)
    if not path.exists():
        raise AnimationError(f"{path}: no such file")
    if path.suffix.lower() == ".json":
        return Animation.from_json(path.read_text(encoding="utf-8"), str(path))
    if path.suffix.lower() == ".csv":
        return Animation.from_csv(path)
    raise AnimationError(f"{path}: expected a .json or .csv animation file")
