"""generator.augment: the paper's left-right mirroring, checked rule by rule on real frames."""
from __future__ import annotations

import numpy as np
import pytest

from generator.augment import mirror, mirror_joints, source_id
from generator.dataset import load_rebl
from robot.pepper import JOINT_NAMES, LED_COLUMNS


@pytest.fixture(scope="module")
def pair(rebl_dir):
    raw = load_rebl(rebl_dir)
    return raw, mirror(raw)


def col(name: str) -> int:
    return JOINT_NAMES.index(name)


def test_counts(pair):
    """Mirroring doubles 36 animations / 5,074 frames to 72 / 10,148, ids suffixed _tr."""
    raw, aug = pair
    assert aug.n_frames == 10148
    assert len(aug.animation_ids) == 72
    assert aug.animation_ids[36:] == [i + "_tr" for i in raw.animation_ids]
    assert aug.labels["Happy_4_tr"] == raw.labels["Happy_4"]
    assert aug.augmentation == "mirror"


@pytest.mark.parametrize("part", ["ShoulderRoll", "ElbowRoll", "ElbowYaw", "WristYaw"])
def test_arm_roll_and_yaw_swapped_and_negated(pair, part):
    """A mirrored frame's L<part> is minus its source's R<part> and vice versa (roll/yaw joints)."""
    raw, aug = pair
    src, mir = raw.joints, aug.joints[raw.n_frames:]
    np.testing.assert_array_equal(mir[:, col("L" + part)], -src[:, col("R" + part)])
    np.testing.assert_array_equal(mir[:, col("R" + part)], -src[:, col("L" + part)])


@pytest.mark.parametrize("part", ["ShoulderPitch", "Hand"])
def test_arm_pitch_and_hand_swapped(pair, part):
    """ShoulderPitch and Hand are swapped between the arms, signs kept."""
    raw, aug = pair
    src, mir = raw.joints, aug.joints[raw.n_frames:]
    np.testing.assert_array_equal(mir[:, col("L" + part)], src[:, col("R" + part)])
    np.testing.assert_array_equal(mir[:, col("R" + part)], src[:, col("L" + part)])


@pytest.mark.parametrize("name", ["HeadYaw", "HipRoll"])
def test_body_yaw_and_roll_negated(pair, name):
    """HeadYaw and HipRoll change sign; they are not swapped."""
    raw, aug = pair
    np.testing.assert_array_equal(aug.joints[raw.n_frames:, col(name)], -raw.joints[:, col(name)])


@pytest.mark.parametrize("name", ["HeadPitch", "HipPitch", "KneePitch"])
def test_body_pitch_unchanged(pair, name):
    """Up-down joints are not mirrored (the paper avoids horizontal-axis mirroring)."""
    raw, aug = pair
    np.testing.assert_array_equal(aug.joints[raw.n_frames:, col(name)], raw.joints[:, col(name)])


def test_originals_kept_and_leds_as_recorded(pair):
    """The first half is the recordings unchanged; mirrored frames keep their LEDs by default."""
    raw, aug = pair
    np.testing.assert_array_equal(aug.joints[: raw.n_frames], raw.joints)
    np.testing.assert_array_equal(aug.leds[raw.n_frames:], raw.leds)


def test_mirrored_postures_stay_within_limits(pair):
    """Left and right ranges are sign-inverted, so every mirrored frame is a valid posture
    (StandInit mirrors onto itself within the recording's rounding)."""
    raw, aug = pair
    from robot.pepper import JOINT_LIMITS, STAND_INIT

    lo = np.array([JOINT_LIMITS[j][0] for j in JOINT_NAMES]) - 1e-4
    hi = np.array([JOINT_LIMITS[j][1] for j in JOINT_NAMES]) + 1e-4
    assert np.all((aug.joints >= lo) & (aug.joints <= hi))
    stand = np.array([[STAND_INIT[j] for j in JOINT_NAMES]])
    np.testing.assert_allclose(mirror_joints(stand), stand, atol=1e-12)


def test_mirroring_twice_is_identity(pair):
    """Mirroring is an involution."""
    raw, _ = pair
    np.testing.assert_array_equal(mirror_joints(mirror_joints(raw.joints)), raw.joints)


def test_optional_led_mirroring(pair):
    """With mirror_eye_leds the eyes swap and the ring index mirrors: R{k} <- L{(8-k)%8}."""
    raw, _ = pair
    aug = mirror(raw, mirror_eye_leds=True)
    mir = aug.leds[raw.n_frames:]
    for k in range(8):
        for ch in "RGB":
            np.testing.assert_array_equal(mir[:, LED_COLUMNS.index(f"R{k}{ch}")],
                                          raw.leds[:, LED_COLUMNS.index(f"L{(8 - k) % 8}{ch}")])
            np.testing.assert_array_equal(mir[:, LED_COLUMNS.index(f"L{k}{ch}")],
                                          raw.leds[:, LED_COLUMNS.index(f"R{(8 - k) % 8}{ch}")])
    assert aug.augmentation == "mirror+leds"


def test_mirror_refuses_augmented_data(pair):
    """Mirroring an already mirrored dataset is an error, not 20,296 frames."""
    _, aug = pair
    with pytest.raises(ValueError, match="already augmented"):
        mirror(aug)


def test_source_id():
    """A mirrored id maps back to its recording."""
    assert source_id("Happy_4_tr") == "Happy_4" and source_id("Happy_4") == "Happy_4"
