"""generator.fidelity: the measures on synthetic animations whose answers are known."""
from __future__ import annotations

import numpy as np
import pytest

from robot.animation import Animation
from generator.fidelity import (ANGULAR, Group, animation_measures, arm_asymmetry, distinct_count, fidelity, figure,
                                markdown)
from robot.pepper import JOINT_NAMES, LED_COLUMNS, MAX_VELOCITY, STAND_INIT

J = JOINT_NAMES.index


def still(n: int = 100, id: str = "still", fps: float = 25.0) -> Animation:
    """StandInit held, eye LEDs off."""
    joints = np.tile([STAND_INIT[name] for name in JOINT_NAMES], (n, 1))
    return Animation(id, joints, np.zeros((n, len(LED_COLUMNS))), fps)


def sine(joint: str, amplitude: float, hz: float = 1.0, n: int = 250, id: str = "sine") -> Animation:
    anim = still(n, id)
    anim.joints[:, J(joint)] += amplitude * np.sin(2 * np.pi * hz * np.arange(n) / anim.fps)
    return anim


def test_range_speed_and_peak_velocity_of_a_sine():
    """A 1 Hz sine of amplitude A on HeadYaw over whole periods: range 2A over 15 angular joints,
    mean speed 4A over 15, peak |dq/dt| (2 pi A, as sampled at 25 fps) over HeadYaw's URDF
    maximum; no time-scaling while that is within 70 %, the factor beyond."""
    a = 0.5
    m = animation_measures(sine("HeadYaw", a))
    assert len(ANGULAR) == 15
    assert m["range"] == pytest.approx(2 * a / 15, rel=0.005)  # 25 samples a period miss the peaks slightly
    assert m["speed"] == pytest.approx(4 * a / 15, rel=0.01)
    def peak(amplitude, hz, fps=25.0):  # largest frame-to-frame step of the sampled sine, per second
        return 2 * amplitude * np.sin(np.pi * hz / fps) * fps  # -> 2 pi f A as fps grows

    assert m["peak_velocity_fraction"] == pytest.approx(peak(a, 1.0) / MAX_VELOCITY["HeadYaw"], rel=1e-3)
    assert m["time_scale"] == 1.0
    fast = animation_measures(sine("HipRoll", 0.4, hz=2.0))  # peak ~5 rad/s, HipRoll max 2.27
    assert fast["time_scale"] == pytest.approx(peak(0.4, 2.0) / (0.7 * MAX_VELOCITY["HipRoll"]), rel=1e-3)


def test_valence_measures_head_shoulders_and_eye_colour():
    """HeadPitch and ShoulderPitch are frame means (ShoulderPitch over both arms); blue eyes give
    blue minus yellow +1, yellow eyes -1."""
    anim = still(50)
    anim.joints[:, J("HeadPitch")] = 0.3
    anim.joints[:, J("LShoulderPitch")], anim.joints[:, J("RShoulderPitch")] = 1.0, 0.5
    blue = np.tile([0.0, 0.0, 1.0], (50, 16))
    m = animation_measures(Animation("a", anim.joints, blue))
    assert m["head_pitch"] == pytest.approx(0.3) and m["shoulder_pitch"] == pytest.approx(0.75)
    assert m["eye_blue_minus_yellow"] == pytest.approx(1.0)
    yellow = np.tile([1.0, 1.0, 0.0], (50, 16))
    assert animation_measures(Animation("b", anim.joints, yellow))["eye_blue_minus_yellow"] == pytest.approx(-1.0)


def test_mirror_symmetric_arms_have_no_asymmetry():
    """StandInit is mirror symmetric (asymmetry 0); raising one shoulder by 1 rad gives 1."""
    anim = still(10)
    np.testing.assert_allclose(arm_asymmetry(anim.joints), 0.0, atol=1e-6)
    anim.joints[:, J("LShoulderPitch")] -= 1.0
    np.testing.assert_allclose(arm_asymmetry(anim.joints), 1.0, atol=1e-6)


def test_distinct_count_merges_near_copies_only():
    """A copy shifted by 0.5 degree on every joint counts once with its original; one shifted by 2
    degrees counts again; a different length with the same motion over its duration is a copy."""
    base = sine("HeadYaw", 0.5)
    near, far = sine("HeadYaw", 0.5, id="near"), sine("HeadYaw", 0.5, id="far")
    near.joints[:, ANGULAR] += np.radians(0.5)
    far.joints[:, ANGULAR] += np.radians(2.0)
    longer = sine("HeadYaw", 0.5, hz=0.5, n=500, id="longer")  # the same period over twice the frames
    assert distinct_count([base, near]) == 1
    assert distinct_count([base, far]) == 2
    assert distinct_count([base, longer]) == 1
    assert distinct_count([base, near, far, longer]) == 2


def test_report_tables_markdown_and_figures(tmp_path):
    """fidelity() gives one summary row per source (counting the animations to slow), level means
    per factor, a Markdown section and small multiples as PNG and SVG."""
    slow = [sine("HeadYaw", 0.2, id=f"s{i}") for i in range(3)]
    fast = [sine("HipRoll", 0.4, hz=2.0, id="f0"), sine("HeadYaw", 0.3, id="f1")]
    groups = [Group("slow", slow, ["negative", "neutral", "positive"], ["low", "medium", "high"]),
              Group("fast", fast, ["negative", "positive"], ["high", "low"])]
    report = fidelity(groups)
    assert list(report.summary.source) == ["slow", "fast"]
    assert report.row("slow").distinct == 1 and report.row("fast").distinct == 2
    assert report.row("slow").needs_time_scaling == 0 and report.row("fast").needs_time_scaling == 1
    assert report.level("fast", "a_cond", "high", "range") > report.level("fast", "a_cond", "low", "range")
    text = markdown(report)
    assert "| fast | 2 | 2 |" in text and "per valence level" in text
    png, svg = figure(report, tmp_path / "fidelity")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "<svg" in svg.read_text()[:500]
