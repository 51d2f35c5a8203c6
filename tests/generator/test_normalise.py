"""generator.normalise: min-max scaling of the joints with the full NAOqi limits, and its inverse."""
from __future__ import annotations

import numpy as np
import pytest

from generator.augment import mirror
from generator.dataset import load_rebl
from generator.normalise import (FEATURE_NAMES, NAOQI_SCALER, JointScaler, denormalise_joints,
                                 from_model_output, normalise_joints, to_model_input)
from robot.pepper import JOINT_LIMITS, JOINT_NAMES


def test_round_trip_on_real_frames(rebl_dir):
    """Normalising then denormalising the 10,148 mirrored frames returns them within 1e-6 rad."""
    aug = mirror(load_rebl(rebl_dir))
    back = denormalise_joints(normalise_joints(aug.joints))
    assert np.max(np.abs(back - aug.joints)) < 1e-6


def test_limits_map_to_unit_interval():
    """Each joint's NAOqi minimum maps to 0 and its maximum to 1."""
    lo = np.array([[JOINT_LIMITS[j][0] for j in JOINT_NAMES]])
    hi = np.array([[JOINT_LIMITS[j][1] for j in JOINT_NAMES]])
    np.testing.assert_allclose(normalise_joints(lo), 0.0, atol=1e-12)
    np.testing.assert_allclose(normalise_joints(hi), 1.0, atol=1e-12)


def test_recordings_normalise_into_unit_interval(rebl_dir):
    """Every recorded joint value lands in [0, 1] (up to the sensors' float32 rounding)."""
    u = normalise_joints(load_rebl(rebl_dir).joints)
    assert u.min() > -1e-6 and u.max() < 1 + 1e-6


def test_model_input_layout(rebl_dir):
    """A model sample is 66 values: 17 normalised joints, 48 LEDs, the valence label."""
    ds = load_rebl(rebl_dir)
    x = to_model_input(ds.joints, ds.leds, ds.valence)
    assert x.shape == (5074, 66) and len(FEATURE_NAMES) == 66 and FEATURE_NAMES[-1] == "valence"
    np.testing.assert_array_equal(x[:, 17:65], ds.leds)
    np.testing.assert_array_equal(x[:, 65], ds.valence)
    joints, leds, c = from_model_output(x)
    assert np.max(np.abs(joints - ds.joints)) < 1e-6
    np.testing.assert_array_equal(leds, ds.leds)
    np.testing.assert_array_equal(c, ds.valence)


def test_scaler_dict_round_trip():
    """The limits a checkpoint stores rebuild the same scaler."""
    assert JointScaler.from_dict(NAOQI_SCALER.to_dict()) == NAOQI_SCALER


def test_bad_scaler_and_output():
    """Inconsistent limits or a wrongly shaped model output are refused."""
    with pytest.raises(ValueError, match="upper limit"):
        JointScaler((1.0,) * 17, (0.0,) * 17)
    with pytest.raises(ValueError, match="lack joint"):
        JointScaler.from_dict({"HeadYaw": [-1, 1]})
    with pytest.raises(ValueError, match=r"expected \(n, 66\)"):
        from_model_output(np.zeros((3, 65)))
