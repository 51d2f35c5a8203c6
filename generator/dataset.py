"""Load and validate the REBL-Pepper recordings: ``data_raw.csv`` and ``labels_raw.csv``.

``load_rebl(data_dir)`` reads ``original_animations/data_raw.csv`` (one row per frame: an index
column, the animation ``id``, 17 joint angles, 48 eye-LED values, 25 fps) and
``original_animations/labels_raw.csv`` (one row per animation: ``id``, ``valence``, ``arousal``
in [0, 1]), checks every value, and returns a read-only :class:`ReblDataset`. Any problem raises
:class:`DatasetError` naming the file, the line, the column and what was expected; nothing is
returned half-loaded. Plain Python: no Django.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from robot.pepper import JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS

DATA_FILE = Path("original_animations") / "data_raw.csv"
LABELS_FILE = Path("original_animations") / "labels_raw.csv"
LABEL_COLUMNS = ("valence", "arousal")

# The recordings are float32 readings of the joint sensors: a few sit up to ~5e-8 rad outside
# the NAOqi limits. Anything further out than this is a wrong value, not rounding.
JOINT_TOLERANCE = 1e-4  # rad (opening fraction for the hands)


class DatasetError(ValueError):
    """The REBL-Pepper files are missing or hold a value the pipeline cannot use."""


@dataclass(frozen=True, eq=False)
class ReblDataset:
    """Validated frames, one row per frame, animations contiguous and in file order.

    ``ids``: (n,) animation id of each frame; ``joints``: (n, 17) radians in ``JOINT_NAMES``
    order; ``leds``: (n, 48) in [0, 1] in ``LED_COLUMNS`` order; ``labels``: animation id ->
    (valence, arousal); ``sha256``: of the source files' bytes (data, then labels);
    ``augmentation``: ``"none"`` for the recordings, set by :mod:`generator.augment`.
    The arrays are read-only.
    """

    ids: np.ndarray
    joints: np.ndarray
    leds: np.ndarray
    labels: dict[str, tuple[float, float]]
    sha256: str
    source: str
    augmentation: str = "none"

    def __post_init__(self) -> None:
        for array in (self.ids, self.joints, self.leds):
            array.flags.writeable = False

    @property
    def n_frames(self) -> int:
        return int(self.joints.shape[0])

    @property
    def animation_ids(self) -> list[str]:
        """The animations in file order (each once)."""
        return list(dict.fromkeys(self.ids.tolist()))

    @property
    def valence(self) -> np.ndarray:
        """(n,) the valence label of each frame's animation: the CVAE's condition c."""
        return np.array([self.labels[i][0] for i in self.ids], dtype=np.float64)

    @property
    def arousal(self) -> np.ndarray:
        """(n,) the arousal label of each frame's animation."""
        return np.array([self.labels[i][1] for i in self.ids], dtype=np.float64)

    def features(self) -> np.ndarray:
        """(n, 65): joints (radians) then LEDs, the dataset's column order."""
        return np.hstack([self.joints, self.leds])

    def frames_of(self, animation_id: str) -> np.ndarray:
        """Row indices (ascending) of one animation's frames."""
        rows = np.flatnonzero(self.ids == animation_id)
        if rows.size == 0:
            raise KeyError(f"no animation {animation_id!r} in {self.source}")
        return rows


def _sha256(*paths: Path) -> str:
    h = hashlib.sha256()
    for path in paths:
        h.update(path.read_bytes())
    return h.hexdigest()


def _read_csv(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise DatasetError(f"{path}: no such file (expected the REBL-Pepper dataset layout; see README)")
    try:
        return pd.read_csv(path, dtype={"id": str}, keep_default_na=True)
    except Exception as exc:  # pandas raises several types for unreadable CSV
        raise DatasetError(f"{path}: cannot be read as CSV ({exc})") from None


def _require_columns(path: Path, df: pd.DataFrame, columns: tuple[str, ...]) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise DatasetError(f"{path}: missing column(s) {', '.join(missing)} (expected the columns id, "
                           f"{', '.join(columns[1:4])}, ...; found {', '.join(map(str, df.columns[:6]))}, ...)")


def _numeric(path: Path, df: pd.DataFrame, columns: tuple[str, ...]) -> np.ndarray:
    """The columns as float64; the first empty or non-numeric cell is an error."""
    values = df[list(columns)].apply(pd.to_numeric, errors="coerce").to_numpy(dtype=np.float64)
    bad = ~np.isfinite(values)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raw = df[columns[col]].iloc[row]
        found = "nothing" if pd.isna(raw) else repr(raw)
        raise DatasetError(f"{path}: line {row + 2}, column {columns[col]}: expected a number, found {found}")
    return values


def _check_range(path: Path, values: np.ndarray, columns: tuple[str, ...],
                 lo: np.ndarray, hi: np.ndarray, what: str) -> None:
    bad = (values < lo) | (values > hi)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise DatasetError(f"{path}: line {row + 2}, column {columns[col]}: {float(values[row, col])!r} is outside "
                           f"{what} [{lo[col]:.6g}, {hi[col]:.6g}]")


def _check_ids(path: Path, ids: pd.Series) -> np.ndarray:
    blank = ids.isna() | (ids.astype(str).str.strip() == "")
    if blank.any():
        row = int(np.flatnonzero(blank.to_numpy())[0])
        raise DatasetError(f"{path}: line {row + 2}, column id: expected an animation id, found nothing")
    return ids.astype(str).str.strip().to_numpy(dtype=object)


def load_labels(data_dir: str | Path) -> dict[str, tuple[float, float]]:
    """``labels_raw.csv`` as animation id -> (valence, arousal), validated."""
    path = Path(data_dir) / LABELS_FILE
    df = _read_csv(path)
    _require_columns(path, df, ("id",) + LABEL_COLUMNS)
    ids = _check_ids(path, df["id"])
    values = _numeric(path, df, LABEL_COLUMNS)
    _check_range(path, values, LABEL_COLUMNS, np.zeros(2), np.ones(2), "the label range")
    seen: dict[str, int] = {}
    for row, animation_id in enumerate(ids):
        if animation_id in seen:
            raise DatasetError(f"{path}: line {row + 2}, column id: {animation_id!r} is labelled twice "
                               f"(first on line {seen[animation_id] + 2}); expected one label per animation")
        seen[animation_id] = row
    return {i: (float(v), float(a)) for i, (v, a) in zip(ids, values)}


def load_rebl(data_dir: str | Path) -> ReblDataset:
    """Load ``data_raw.csv`` and ``labels_raw.csv`` from a REBL-Pepper directory, validated.

    Raises :class:`DatasetError` (file, line, column, expected) on any missing file or column,
    empty or non-numeric cell, joint outside the NAOqi limits (beyond ``JOINT_TOLERANCE``), LED
    or label outside [0, 1], frame whose id has no label, label with no frames, or animation
    whose frames are not contiguous.
    """
    data_dir = Path(data_dir)
    data_path, labels_path = data_dir / DATA_FILE, data_dir / LABELS_FILE
    labels = load_labels(data_dir)

    df = _read_csv(data_path)
    if df.empty:
        raise DatasetError(f"{data_path}: no frames (expected one row per frame)")
    _require_columns(data_path, df, ("id",) + JOINT_NAMES + LED_COLUMNS)
    ids = _check_ids(data_path, df["id"])
    joints = _numeric(data_path, df, JOINT_NAMES)
    leds = _numeric(data_path, df, LED_COLUMNS)

    lo = np.array([JOINT_LIMITS[j][0] for j in JOINT_NAMES]) - JOINT_TOLERANCE
    hi = np.array([JOINT_LIMITS[j][1] for j in JOINT_NAMES]) + JOINT_TOLERANCE
    _check_range(data_path, joints, JOINT_NAMES, lo, hi, "the NAOqi joint limits")
    _check_range(data_path, leds, LED_COLUMNS, np.zeros(48), np.ones(48), "the LED range")

    finished: set[str] = set()
    for row, animation_id in enumerate(ids):
        if animation_id not in labels:
            raise DatasetError(f"{data_path}: line {row + 2}, column id: {animation_id!r} has no label in "
                               f"{labels_path} (expected every frame's id to be labelled)")
        if row and ids[row - 1] != animation_id:
            finished.add(ids[row - 1])
            if animation_id in finished:
                raise DatasetError(f"{data_path}: line {row + 2}, column id: frames of {animation_id!r} resume "
                                   f"after another animation (expected each animation's frames together)")
    unused = sorted(set(labels) - set(ids))
    if unused:
        raise DatasetError(f"{labels_path}: {', '.join(unused)} labelled but with no frames in {data_path}")

    return ReblDataset(ids=ids, joints=joints, leds=leds, labels=labels,
                       sha256=_sha256(data_path, labels_path), source=str(data_dir))
