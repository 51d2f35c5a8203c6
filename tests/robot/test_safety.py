"""The safety layer: refuse NaN, clamp, slow what is too fast, ramp in, KneePitch setting."""
from __future__ import annotations

import numpy as np
import pytest

from robot.pepper import JOINT_LIMITS, JOINT_NAMES, MAX_VELOCITY, STAND_INIT
from robot.safety import SafetySettings, UnsafeAnimationError, make_safe

from .conftest import wave_animation


def test_nan_is_refused_with_frame_and_column():
    """A NaN joint value is refused, naming the frame and the joint."""
    anim = wave_animation(50)
    anim.joints[7, JOINT_NAMES.index("RElbowRoll")] = np.nan
    with pytest.raises(UnsafeAnimationError, match=r"frame 7, column RElbowRoll"):
        make_safe(anim)


def test_infinite_led_is_refused():
    """An infinite LED value is refused too."""
    anim = wave_animation(20)
    anim.leds[3, 5] = np.inf
    with pytest.raises(UnsafeAnimationError, match=r"frame 3, column L0B"):
        make_safe(anim)


def test_joints_are_clamped_to_the_limits_and_reported():
    """Values beyond the NAOqi limits are clamped and the warning names the joint."""
    anim = wave_animation(50)
    j = JOINT_NAMES.index("LShoulderRoll")
    anim.joints[10:12, j] = 2.5
    safe = make_safe(anim)
    assert safe.joints[10, j] == JOINT_LIMITS["LShoulderRoll"][1]
    assert (safe.joints >= np.array([JOINT_LIMITS[n][0] for n in JOINT_NAMES])).all()
    assert (safe.joints <= np.array([JOINT_LIMITS[n][1] for n in JOINT_NAMES])).all()
    assert any("LShoulderRoll clamped" in w for w in safe.warnings)


def test_within_limits_nothing_changes():
    """A slow animation inside the limits plays at 1/fps per frame, unchanged."""
    anim = wave_animation(100, amplitude=0.2)
    safe = make_safe(anim)
    np.testing.assert_array_equal(safe.joints, anim.joints)
    np.testing.assert_allclose(np.diff(safe.times), 1 / 25, atol=1e-12)
    assert safe.warnings == []


def test_a_segment_too_fast_is_slowed_there_only_with_smooth_ramps():
    """By default a jump that would exceed 70 % of the URDF's maximum velocity is slowed locally:
    its segment gets just the time it needs, the RAMP_SEGMENTS segments on each side ease the rate
    in and out (monotonically), the rest keeps 1/fps, and the warning names the frames, the joint
    and the seconds added."""
    from robot.safety import RAMP_SEGMENTS

    anim = wave_animation(40, amplitude=0.0)
    j = JOINT_NAMES.index("HipRoll")  # max 2.27032 rad/s: 0.4 rad in 40 ms would be 10 rad/s
    anim.joints[20:, j] = 0.4
    safe = make_safe(anim)
    dt = np.diff(safe.times)
    assert dt[19] == pytest.approx(0.4 / (0.7 * MAX_VELOCITY["HipRoll"]))
    ramp_in, ramp_out = dt[19 - RAMP_SEGMENTS:20], dt[19:20 + RAMP_SEGMENTS]
    assert (np.diff(ramp_in) > 0).all() and (np.diff(ramp_out) < 0).all() and (ramp_in > 1 / 25).all()
    untouched = np.r_[0:19 - RAMP_SEGMENTS, 20 + RAMP_SEGMENTS:len(dt)]
    np.testing.assert_allclose(dt[untouched], 1 / 25)
    added = (dt - 1 / 25).sum()
    [warning] = [w for w in safe.warnings if "slowed" in w]
    assert f"slowed frames {19 - RAMP_SEGMENTS}-{20 + RAMP_SEGMENTS}" in warning and "HipRoll" in warning
    assert f"adding {added:.3f} s" in warning
    speeds = np.abs(np.diff(safe.joints, axis=0)) / dt[:, None]
    assert (speeds <= 0.7 * np.array([MAX_VELOCITY[n] for n in JOINT_NAMES]) + 1e-9).all()


def test_two_far_apart_glitches_are_two_stretches():
    """Two too-fast segments far apart are slowed as two stretches, each named in its own warning;
    the frames between them keep their designed timing."""
    anim = wave_animation(80, amplitude=0.0)
    j = JOINT_NAMES.index("HeadYaw")
    anim.joints[20:, j] = 0.3
    anim.joints[60:, j] = 0.0
    safe = make_safe(anim)
    dt = np.diff(safe.times)
    assert len([w for w in safe.warnings if "slowed frames" in w]) == 2
    np.testing.assert_allclose(dt[30:50], 1 / 25)


def too_fast_animation(n_frames: int = 100, peak: float = 3.6) -> "Animation":
    """A synthetic generated-like animation: HipRoll swinging sinusoidally with peak speed ``peak``
    rad/s (the new library's peak; HipRoll's URDF maximum is 2.27 rad/s, 70 % of it 1.59),
    the arms slower, LEDs changing every frame."""
    anim = wave_animation(n_frames, amplitude=0.3, id="too_fast")
    t = np.arange(n_frames) / anim.fps
    omega = 2 * np.pi * 1.5  # 1.5 Hz
    anim.joints[:, JOINT_NAMES.index("HipRoll")] = (peak / omega) * np.sin(omega * t)
    return anim


def test_too_fast_animation_is_time_scaled_as_a_whole():
    """With slow_down="animation", an animation whose frames exceed 70 % of a joint's URDF velocity limit is
    slowed as a whole: every segment lengthened by the same factor, just enough that its fastest
    joint plays at 70 % of its limit; frames, joints and LEDs are unchanged, and the warning
    gives the factor and the joint."""
    anim = too_fast_animation()
    safe = make_safe(anim, settings=SafetySettings(slow_down="animation"))
    vmax = np.array([MAX_VELOCITY[n] for n in JOINT_NAMES])
    dt = np.diff(safe.times)
    scale = dt[0] * anim.fps
    np.testing.assert_allclose(dt, scale / anim.fps, rtol=1e-12)  # one factor for every segment
    speeds = np.abs(np.diff(safe.joints, axis=0)) / dt[:, None]
    assert (speeds <= 0.7 * vmax * (1 + 1e-9)).all()
    assert speeds[:, JOINT_NAMES.index("HipRoll")].max() == pytest.approx(0.7 * MAX_VELOCITY["HipRoll"])
    observed = (np.abs(np.diff(anim.joints, axis=0)) * anim.fps / vmax).max()
    assert scale == pytest.approx(observed / 0.7) and 2.0 < scale < 2.3  # ~3.6 / 1.59
    np.testing.assert_array_equal(safe.joints, anim.joints)
    np.testing.assert_array_equal(safe.leds, anim.leds)
    assert safe.duration == pytest.approx(safe.ramp + (anim.n_frames - 1) / anim.fps * scale)
    [warning] = [w for w in safe.warnings if "slowed" in w]
    assert f"x{scale:.3f}" in warning and "HipRoll" in warning and "70%" in warning


def test_time_scale_is_one_within_the_limit_and_the_factor_beyond():
    """robot.safety.time_scale: 1 for an animation within 70 % of every limit, else the factor
    make_safe applies; a raised velocity_fraction asks for less."""
    from robot.safety import time_scale

    slow = wave_animation(100, amplitude=0.2)
    assert time_scale(slow.joints, slow.fps) == 1.0 and make_safe(slow).warnings == []
    fast = too_fast_animation()
    safe = make_safe(fast, settings=SafetySettings(slow_down="animation"))
    assert time_scale(fast.joints, fast.fps) == pytest.approx(np.diff(safe.times)[0] * fast.fps)
    assert time_scale(fast.joints, fast.fps, 1.0) == pytest.approx(time_scale(fast.joints, fast.fps) * 0.7)


def test_too_fast_animation_played_slowed_with_the_warning_in_the_report(tmp_path):
    """The virtual robot plays a too-fast animation slowed where it is too fast and its play
    report carries the warning; the playback lasts the slowed timeline."""
    from robot.virtual import VirtualRobot

    robot = VirtualRobot(state_path=tmp_path / "state.json")
    robot.prepare()
    anim = too_fast_animation(n_frames=10)
    report = robot.play(anim)
    assert report.completed
    assert any("slowed frames" in w and "HipRoll" in w for w in report.warnings)
    assert report.nominal == pytest.approx(make_safe(anim).duration)
    assert report.nominal - make_safe(anim).ramp > 1.5 * (anim.n_frames - 1) / anim.fps


def test_bad_slow_down_mode_refused():
    """An unknown slow_down mode is refused, naming the choices."""
    with pytest.raises(UnsafeAnimationError, match="slow_down must be one of"):
        SafetySettings(slow_down="none")


def test_ramp_from_a_distant_posture_is_slow():
    """From a far-away posture the first key is late enough to move at a quarter of max speed."""
    anim = wave_animation(20, amplitude=0.0)
    current = dict(STAND_INIT, LShoulderPitch=-1.5)  # arm up; frame 0 has it down
    safe = make_safe(anim, current)
    distance = abs(anim.joints[0, JOINT_NAMES.index("LShoulderPitch")] + 1.5)
    assert safe.ramp == pytest.approx(distance / (0.25 * MAX_VELOCITY["LShoulderPitch"]))
    assert safe.times[0] == safe.ramp
    assert make_safe(anim).ramp == SafetySettings().min_ramp  # from StandInit: the minimum


def test_knee_can_be_held_at_standinit():
    """knee="standinit" holds KneePitch; the default plays the animation's KneePitch."""
    anim = wave_animation(20)
    k = JOINT_NAMES.index("KneePitch")
    anim.joints[:, k] = 0.1
    assert (make_safe(anim).joints[:, k] == 0.1).all()
    held = make_safe(anim, settings=SafetySettings(knee="standinit"))
    assert (held.joints[:, k] == STAND_INIT["KneePitch"]).all()
    with pytest.raises(UnsafeAnimationError, match="knee must be one of"):
        SafetySettings(knee="free")


def test_leds_are_clamped_to_unit_range():
    """LED values outside [0, 1] are clamped and reported."""
    anim = wave_animation(10)
    anim.leds[2, 0] = 1.3
    safe = make_safe(anim)
    assert safe.leds[2, 0] == 1.0
    assert any("eye LEDs clamped" in w for w in safe.warnings)
