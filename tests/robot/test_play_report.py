"""The play report says only what changed: no clamp by 0.0000 rad (float32 rounding at a limit),
no slowdown that reads x1.000, and no libqi log line around `manage.py play`."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from generator.designed import designed_animations
from robot.animation import Animation
from robot.naoqi import NaoqiRobot
from robot.pepper import JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS, MAX_VELOCITY, STAND_INIT
from robot.safety import SafetySettings, make_safe

ROOT = Path(__file__).resolve().parents[2]
ZERO_CLAMP = re.compile(r"by up to 0\.0+ rad")
UNIT_FACTOR = re.compile(r"x1\.0+(?![0-9])")


def _still(n_frames: int = 50, fps: float = 25.0) -> Animation:
    return Animation("still", np.tile([STAND_INIT[n] for n in JOINT_NAMES], (n_frames, 1)),
                     np.ones((n_frames, len(LED_COLUMNS))), fps)


def test_no_designed_animation_reports_a_zero_clamp_or_a_unit_factor(rebl_dir):
    """None of the 36 designed animations (nine of them hold a joint at a limit stored as
    float32) gets a report line with a clamp of 0.0000 rad or a slowdown of x1.000, and none
    is left beyond a limit."""
    lower = np.array([JOINT_LIMITS[n][0] for n in JOINT_NAMES])
    upper = np.array([JOINT_LIMITS[n][1] for n in JOINT_NAMES])
    at_limit = 0
    for animation in designed_animations(rebl_dir):
        safe = make_safe(animation)
        at_limit += bool(((animation.joints < lower) | (animation.joints > upper)).any())
        assert ((safe.joints >= lower) & (safe.joints <= upper)).all()
        for warning in safe.warnings:
            assert not ZERO_CLAMP.search(warning) and not UNIT_FACTOR.search(warning), (animation.id, warning)
    assert at_limit >= 5  # the data really holds such float32 rounding


def test_float32_rounding_past_a_limit_is_clamped_without_a_warning():
    """A joint 4e-8 rad past its limit (a float32 value recorded at the limit) is clamped, with
    no warning; 0.02 rad past it is clamped and reported as 0.0200 rad."""
    name = "LElbowYaw"
    j = JOINT_NAMES.index(name)
    limit = JOINT_LIMITS[name][1]
    rounding = _still()
    rounding.joints[:, j] = float(np.float32(limit)) + 1e-8
    assert (rounding.joints[:, j] > limit).any()
    safe = make_safe(rounding)
    assert safe.joints[:, j].max() <= limit and safe.warnings == []
    beyond = _still()
    beyond.joints[:10, j] = limit + 0.02
    beyond.joints[10:, j] = limit
    assert make_safe(beyond).warnings == [f"{name} clamped to its limits in 10 frames (by up to 0.0200 rad)"]


def test_a_slowdown_too_small_for_three_decimals_shows_its_digits():
    """An animation one segment of which needs 0.02 % more time than recorded reads
    "x1.0002" and the added milliseconds, not "x1.000" and an unchanged duration; slowed by
    segments, it reads the added milliseconds, not "adding 0.000 s"."""
    name = "HeadYaw"
    j = JOINT_NAMES.index(name)
    anim = _still()
    step = MAX_VELOCITY[name] * 0.7 / anim.fps * 1.0002  # 70.014 % of the limit for one frame
    anim.joints[25:, j] += step
    (warning,) = make_safe(anim, settings=SafetySettings(slow_down="animation")).warnings
    assert "x1.0002 (1.96 s -> 1.96 s, +0.4 ms;" in warning and not UNIT_FACTOR.search(warning)
    (warning,) = make_safe(anim, settings=SafetySettings(slow_down="segments")).warnings
    assert re.search(r"by up to x1\.0002, adding 0\.\d\d ms", warning) and "0.000 s" not in warning


def test_play_report_on_the_robot_has_no_noise(fake_pepper):
    """The summary of a play on the prepared simulated Pepper of an animation at a float32
    limit: the report lines are the state, the times and the 20 calls, and no warning."""
    anim = _still()
    anim.joints[:, JOINT_NAMES.index("RShoulderPitch")] = float(np.float32(JOINT_LIMITS["RShoulderPitch"][1]))
    robot = NaoqiRobot(fake_pepper.endpoint, connect_timeout=2.0, call_timeout=2.0)
    try:
        robot.prepare()
        report = robot.play(anim)
    finally:
        robot.close()
    lines = report.summary().splitlines()
    assert lines[0] == f"still on {fake_pepper.endpoint}: completed"
    assert report.completed and lines[2:] == ["  calls sent: 20"]


def test_manage_py_play_prints_the_report_and_no_libqi_line(fake_pepper, rebl_dir):
    """`manage.py play Loving_01` on the simulated Pepper: the report on stdout, nothing on
    stderr (libqi's "No Application was created" warning is silenced), no zero clamp in the
    report (Loving_01 holds RShoulderPitch at its float32 limit for 43 frames)."""
    result = subprocess.run([sys.executable, "manage.py", "play", "Loving_01", "--robot", fake_pepper.endpoint],
                            cwd=ROOT, capture_output=True, text=True, timeout=120,
                            env={**os.environ, "REBL_DATA": str(rebl_dir)})
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert result.stdout.splitlines()[0] == f"Loving_01 on {fake_pepper.endpoint}: completed"
    assert not re.search(r"^\[[WIE]\]", result.stdout, re.M)
    assert not ZERO_CLAMP.search(result.stdout) and not UNIT_FACTOR.search(result.stdout)
    assert "clamped" not in result.stdout
