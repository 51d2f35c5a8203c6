"""The designed animations' recording glitches: found and repaired by one rule, and every designed
animation then plays at its designed speed within 70 % of each joint's limit."""
from __future__ import annotations

import hashlib

import numpy as np
import pytest

from generator.designed import designed_animations
from generator.repair import find_spikes, repaired
from robot.animation import Animation
from robot.pepper import JOINT_NAMES, MAX_VELOCITY, STAND_INIT
from robot.safety import make_safe

VMAX = np.array([MAX_VELOCITY[n] for n in JOINT_NAMES])


def still(n: int = 60) -> Animation:
    """StandInit held for ``n`` frames, the arms drifting slowly (0.2 rad/s)."""
    joints = np.tile([STAND_INIT[n_] for n_ in JOINT_NAMES], (n, 1))
    joints[:, JOINT_NAMES.index("LShoulderPitch")] += 0.2 * np.arange(n) / 25
    return Animation("still", joints, np.ones((n, 48)))


def test_a_one_frame_jump_beyond_the_limit_is_interpolated_from_its_neighbours():
    """A jump of 0.45 rad in one frame (11 rad/s, beyond LElbowYaw's 7.3 rad/s) between slow
    frames is a glitch: the frame after it becomes the mean of its neighbours, all joints, LEDs
    untouched, and the repair is listed with the joint, its speed and the frame."""
    anim = still()
    j = JOINT_NAMES.index("LElbowYaw")
    anim.joints[30:, j] += 0.45
    fixed = repaired(anim)
    assert fixed is not anim and len(fixed.meta["repairs"]) == 1
    [r] = fixed.meta["repairs"]
    assert (r["frame"], r["segment"], r["joint"]) == (30, 29, "LElbowYaw") and r["fraction"] > 1
    np.testing.assert_allclose(fixed.joints[30], (anim.joints[29] + anim.joints[31]) / 2)
    np.testing.assert_array_equal(np.delete(fixed.joints, 30, axis=0), np.delete(anim.joints, 30, axis=0))
    np.testing.assert_array_equal(fixed.leds, anim.leds)


def test_an_out_and_back_spike_is_removed():
    """A single frame that jumps away and back (0.4 rad) is replaced by its neighbours' mean."""
    anim = still()
    j = JOINT_NAMES.index("HeadYaw")
    anim.joints[20, j] += 0.4
    fixed = repaired(anim)
    assert [r["frame"] for r in fixed.meta["repairs"]] == [20]
    assert np.abs(np.diff(fixed.joints[:, j])).max() * 25 < 1.0


def test_a_fast_movement_over_several_frames_is_not_a_glitch():
    """Two consecutive segments beyond the limit in the same direction are a fast movement, not a
    single-frame spike: nothing is repaired (the safety layer slows it), and within the limit
    nothing is either."""
    anim = still()
    j = JOINT_NAMES.index("RShoulderPitch")
    anim.joints[20:, j] += 0.35
    anim.joints[21:, j] += 0.35
    assert find_spikes(anim.joints, anim.fps) == []
    assert repaired(anim) is anim
    calm = still()
    calm.joints[20:, j] += 0.9 * VMAX[j] / 25  # 90 % of the limit: fast, but a Pepper can do it
    assert repaired(calm) is calm


def test_the_rule_is_deterministic_and_leaves_the_input_alone():
    """Repairing twice gives the same frames, and the animation passed in is not modified."""
    anim = still()
    anim.joints[30:, JOINT_NAMES.index("LElbowYaw")] += 0.45
    before = anim.joints.copy()
    a, b = repaired(anim), repaired(anim)
    np.testing.assert_array_equal(a.joints, b.joints)
    np.testing.assert_array_equal(anim.joints, before)


def test_the_dataset_is_repaired_only_where_a_joint_beats_its_own_limit(rebl_dir):
    """The dataset's files are not changed; the raw frames (repair=False) are the recording; the
    repaired set differs from it only in the listed frames, each one whose jump exceeded the
    joint's URDF maximum."""
    data = rebl_dir / "original_animations" / "data_raw.csv"
    digest = hashlib.sha256(data.read_bytes()).hexdigest()
    raw = {a.id: a for a in designed_animations(rebl_dir, repair=False)}
    fixed = designed_animations(rebl_dir)
    assert hashlib.sha256(data.read_bytes()).hexdigest() == digest
    repaired_ids = [a.id for a in fixed if a.meta.get("repairs")]
    assert {"Joy_1", "Loving_01"} <= set(repaired_ids) and len(repaired_ids) <= 8
    for a in fixed:
        frames = [r["frame"] for r in a.meta.get("repairs", [])]
        assert all(r["fraction"] > 1 for r in a.meta.get("repairs", []))
        changed = np.flatnonzero((a.joints != raw[a.id].joints).any(axis=1)).tolist()
        assert changed == sorted(frames), a.id
        np.testing.assert_array_equal(a.leds, raw[a.id].leds)


def test_no_designed_animation_grows_by_more_than_5_percent_and_all_stay_within_70_percent(rebl_dir):
    """As the robot plays them (repaired, then the local time warp), each of the 36 designed
    animations lasts at most 5 % longer than recorded and no joint of any goes above 70 % of its
    URDF velocity limit in any segment."""
    for a in designed_animations(rebl_dir):
        safe = make_safe(a)
        played = safe.duration - safe.ramp
        recorded = (a.n_frames - 1) / a.fps
        assert played <= 1.05 * recorded, (a.id, played, recorded)
        speeds = np.abs(np.diff(safe.joints, axis=0)) / np.diff(safe.times)[:, None]
        assert (speeds <= 0.7 * VMAX * (1 + 1e-9)).all(), a.id


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_glitch_injected_into_a_clean_designed_animation_is_found_and_repaired(rebl_dir, seed):
    """On animations the rule was not written from: a one-frame jump injected at a random frame
    and joint of a designed animation without glitches is found at that frame and repaired, and
    the animation then plays within 5 % of its recorded duration."""
    rng = np.random.default_rng(seed)
    clean = [a for a in designed_animations(rebl_dir) if not a.meta.get("repairs")]
    anim = clean[int(rng.integers(len(clean)))]
    j = int(rng.choice([JOINT_NAMES.index(n) for n in ("HeadYaw", "LShoulderPitch", "RElbowYaw", "LElbowRoll")]))
    speed = np.abs(np.diff(anim.joints[:, j])) * anim.fps / VMAX[j]
    # A moment where the joint is slow (under 20 % of its limit around it), as the glitches are.
    calm = [f for f in range(10, anim.n_frames - 10) if speed[f - 3:f + 3].max() < 0.2]
    frame = int(calm[int(rng.integers(len(calm)))])
    joints = anim.joints.copy()
    joints[frame:, j] += np.sign(rng.standard_normal()) * 1.6 * VMAX[j] / anim.fps  # 160 % of the limit in one frame
    glitched = Animation(anim.id, joints, anim.leds, anim.fps, dict(anim.meta))
    fixed = repaired(glitched)
    assert frame in [r["frame"] for r in fixed.meta["repairs"]]
    safe = make_safe(fixed)
    assert safe.duration - safe.ramp <= 1.05 * (anim.n_frames - 1) / anim.fps
