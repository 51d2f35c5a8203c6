"""generator.dataset: loading and validating REBL-Pepper's data_raw.csv and labels_raw.csv."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from generator.dataset import DATA_FILE, LABELS_FILE, DatasetError, load_rebl
from robot.pepper import JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS


def small_copy(rebl_dir: Path, tmp_path: Path, n_animations: int = 2) -> tuple[Path, pd.DataFrame, pd.DataFrame]:
    """A valid dataset directory holding the first animations of the real one (frames and labels)."""
    data = pd.read_csv(rebl_dir / DATA_FILE, index_col=0)
    labels = pd.read_csv(rebl_dir / LABELS_FILE, index_col=0)
    keep = labels["id"].iloc[:n_animations]
    data = data[data["id"].isin(keep)].reset_index(drop=True)
    labels = labels[labels["id"].isin(keep)].reset_index(drop=True)
    write(tmp_path, data, labels)
    return tmp_path, data, labels


def write(root: Path, data: pd.DataFrame, labels: pd.DataFrame) -> None:
    (root / "original_animations").mkdir(parents=True, exist_ok=True)
    data.to_csv(root / DATA_FILE)
    labels.to_csv(root / LABELS_FILE)


def test_counts(rebl_dir):
    """The recordings hold 36 animations and 5,074 frames of 17 joints and 48 LEDs, each labelled."""
    ds = load_rebl(rebl_dir)
    assert ds.n_frames == 5074
    assert len(ds.animation_ids) == 36
    assert ds.joints.shape == (5074, len(JOINT_NAMES)) and ds.leds.shape == (5074, len(LED_COLUMNS))
    assert set(ds.labels) == set(ds.animation_ids)
    assert ds.valence.shape == (5074,)
    assert ds.labels["Happy_4"] == (0.728, 0.6905)
    assert len(ds.sha256) == 64


def test_values_match_the_file(rebl_dir):
    """Frames are the file's rows in order, joints and LEDs in the dataset's column order."""
    ds = load_rebl(rebl_dir)
    raw = pd.read_csv(rebl_dir / DATA_FILE)
    np.testing.assert_array_equal(ds.joints, raw[list(JOINT_NAMES)].to_numpy())
    np.testing.assert_array_equal(ds.leds, raw[list(LED_COLUMNS)].to_numpy())
    assert list(ds.ids) == raw["id"].tolist()
    # each frame carries its animation's valence (the condition c)
    rows = ds.frames_of("Fearful_1")
    assert np.all(ds.valence[rows] == 0.136)


def test_arrays_are_read_only(rebl_dir):
    """A loaded dataset cannot be modified in place by a caller."""
    ds = load_rebl(rebl_dir)
    with pytest.raises(ValueError):
        ds.joints[0, 0] = 1.0


def test_missing_file(tmp_path):
    """A directory without the dataset gives an error naming the missing file."""
    with pytest.raises(DatasetError, match="labels_raw.csv: no such file"):
        load_rebl(tmp_path)


def test_missing_column(rebl_dir, tmp_path):
    """A missing joint column is named, with the file."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    write(root, data.drop(columns=["RElbowYaw"]), labels)
    with pytest.raises(DatasetError, match=r"data_raw.csv: missing column\(s\) RElbowYaw"):
        load_rebl(root)


def test_missing_label_column(rebl_dir, tmp_path):
    """labels_raw.csv without a valence column is refused."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    write(root, data, labels.drop(columns=["valence"]))
    with pytest.raises(DatasetError, match=r"labels_raw.csv: missing column\(s\) valence"):
        load_rebl(root)


def test_nan(rebl_dir, tmp_path):
    """An empty cell is reported with its file, line and column."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    data.loc[5, "HeadYaw"] = np.nan
    write(root, data, labels)
    with pytest.raises(DatasetError, match=r"data_raw.csv: line 7, column HeadYaw: expected a number, found nothing"):
        load_rebl(root)


def test_not_a_number(rebl_dir, tmp_path):
    """A non-numeric cell is reported with what was found."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    data["L3G"] = data["L3G"].astype(object)
    data.loc[0, "L3G"] = "bright"
    write(root, data, labels)
    with pytest.raises(DatasetError, match=r"line 2, column L3G: expected a number, found 'bright'"):
        load_rebl(root)


def test_joint_out_of_limits(rebl_dir, tmp_path):
    """A joint beyond its NAOqi limit (more than the tolerance) is refused, naming the limits."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    data.loc[10, "LShoulderRoll"] = -0.2  # its range is [0.0087, 1.562]
    write(root, data, labels)
    with pytest.raises(DatasetError, match=r"line 12, column LShoulderRoll: -0.2 is outside the NAOqi joint limits"):
        load_rebl(root)


def test_joint_at_limit_within_tolerance(rebl_dir, tmp_path):
    """Sensor rounding just past a limit (5e-8 rad, as in the recordings) is accepted."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    data.loc[0, "HeadPitch"] = JOINT_LIMITS["HeadPitch"][0] - 5e-8
    write(root, data, labels)
    assert load_rebl(root).n_frames == len(data)


def test_led_out_of_range(rebl_dir, tmp_path):
    """An eye-LED value above 1 is refused."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    data.loc[3, "R7B"] = 1.5
    write(root, data, labels)
    with pytest.raises(DatasetError, match=r"line 5, column R7B: 1.5 is outside the LED range \[0, 1\]"):
        load_rebl(root)


def test_label_out_of_range(rebl_dir, tmp_path):
    """A valence label below 0 is refused, naming labels_raw.csv."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    labels.loc[1, "valence"] = -0.1
    write(root, data, labels)
    with pytest.raises(DatasetError, match=r"labels_raw.csv: line 3, column valence: -0.1 is outside the label range"):
        load_rebl(root)


def test_unlabelled_id(rebl_dir, tmp_path):
    """A frame whose animation has no label is refused, naming the id."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    data.loc[len(data) - 1, "id"] = "Mystery_9"
    write(root, data, labels)
    with pytest.raises(DatasetError, match=r"column id: 'Mystery_9' has no label"):
        load_rebl(root)


def test_duplicate_label(rebl_dir, tmp_path):
    """An animation labelled twice is refused."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    write(root, data, pd.concat([labels, labels.iloc[:1]], ignore_index=True))
    with pytest.raises(DatasetError, match="labelled twice"):
        load_rebl(root)


def test_label_without_frames(rebl_dir, tmp_path):
    """A label for an animation with no frames is refused (the files do not belong together)."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    extra = pd.DataFrame({"id": ["Ghost_1"], "valence": [0.5], "arousal": [0.5]})
    write(root, data, pd.concat([labels, extra], ignore_index=True))
    with pytest.raises(DatasetError, match="Ghost_1 labelled but with no frames"):
        load_rebl(root)


def test_interleaved_animation(rebl_dir, tmp_path):
    """An animation whose frames are split by another animation's is refused."""
    root, data, labels = small_copy(rebl_dir, tmp_path)
    first = data["id"].iloc[0]
    data.loc[len(data) - 1, "id"] = first
    write(root, data, labels)
    with pytest.raises(DatasetError, match="resume after another animation"):
        load_rebl(root)
