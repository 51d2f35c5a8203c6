"""The robot as a person operates it: Ctrl-C and SIGTERM stop it, a restarted robot is prepared
again, the eyes end every play in the neutral colour, a session ends with the robot at rest and
its autonomous life restored, and a frozen robot is given up in bounded time. Against the
simulated Pepper over libqi and its fault modes."""
from __future__ import annotations

import ast
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from robot.base import RobotError
from robot.naoqi import NaoqiRobot
from robot.pepper import AUTONOMOUS_ABILITIES, LED_COLUMNS, NEUTRAL_EYES, NEUTRAL_FADE_S
from robot.virtual import VirtualRobot

from tests.conftest import FAKE_PEPPER_SPEED as SPEED

from .conftest import wave_animation

# Wall-clock bounds on the robot's replies: bin/test runs these alone, after the parallel pass.
pytestmark = pytest.mark.timing

ROOT = Path(__file__).resolve().parents[2]
NEUTRAL_48 = list(NEUTRAL_EYES) * (len(LED_COLUMNS) // 3)


def _red(n_frames: int = 50):
    """The wave animation with the eyes red in every frame."""
    anim = wave_animation(n_frames, id="red")
    anim.leds[:] = [1.0 if c.endswith("R") else 0.0 for c in LED_COLUMNS]
    return anim


def _wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_play_stops_the_robot_and_exits_with_one_line(fake_pepper, tmp_path, signum):
    """SIGINT (Ctrl-C) or SIGTERM a moment into `manage.py play` cancels the robot's motion task,
    fades its eyes to neutral, rests it with autonomous life restored, and exits with 128 + the
    signal's number and one line (no traceback, no libqi log line) naming the signal and what was
    seen: the robot stopped, rests with its stiffness off, autonomous life back."""
    fake_pepper.speed = 1.0  # real time: the 11.9 s timeline is still running when the signal comes
    path = tmp_path / "wave.json"
    path.write_text(wave_animation(285).to_json())
    process = subprocess.Popen([sys.executable, "manage.py", "play", str(path), "--robot", fake_pepper.endpoint],
                               cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        _wait_for(lambda: fake_pepper.calls_to("ALMotion.angleInterpolation"), 60, "the motion to start")
        time.sleep(0.5)
        signalled = len(fake_pepper.calls)
        process.send_signal(signum)
        out, err = process.communicate(timeout=20)
    finally:
        process.kill()
    assert process.returncode == 128 + signum, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"interrupted by {signal.Signals(signum).name}" in lines[0] and "into wave" in lines[0]
    assert ("stopped (no motion task left, joints still); it rests (stiffness off); "
            "autonomous life 'solitary' restored") in lines[0]
    after = [f"{c['service']}.{c['method']}" for c in fake_pepper.calls[signalled:]]
    assert "ALMotion.killTasksUsingResources" in after
    assert fake_pepper.calls_to("ALLeds.fadeRGB")[-1]["args"] == ("FaceLeds", *NEUTRAL_EYES, NEUTRAL_FADE_S)
    assert after.index("ALMotion.killTasksUsingResources") < after.index("ALMotion.rest")
    assert fake_pepper.calls_to("ALAutonomousLife.setState")[-1]["args"] == ("solitary",)
    snapshot = fake_pepper.snapshot()
    assert not snapshot["playing"] and not snapshot["awake"] and snapshot["life_state"] == "solitary"


def test_a_restarted_robot_is_prepared_again_before_the_next_play(fake_pepper, naoqi_robot):
    """The robot reboots on the same port (back asleep, autonomous life on): the next play
    finds out, turns autonomous life off, wakes it and goes to StandInit before playing, and
    its report says so."""
    naoqi_robot.prepare()
    assert naoqi_robot.play(wave_animation(50)).completed
    fake_pepper.restart()
    assert fake_pepper.listening.wait(2.0)
    assert not fake_pepper.awake and fake_pepper.life_state == "solitary"
    report = naoqi_robot.play(wave_animation(50))
    assert report.completed, report.reason
    assert len(fake_pepper.calls_to("ALMotion.wakeUp")) == 2
    assert [c["args"] for c in fake_pepper.calls_to("ALAutonomousLife.setState")] == [("disabled",), ("disabled",)]
    assert fake_pepper.awake and fake_pepper.life_state == "disabled"
    assert not any(fake_pepper.abilities.values())
    assert any("asleep" in w and "prepared again" in w for w in report.warnings)
    # The motion came after the robot was ready again.
    methods = [f"{c['service']}.{c['method']}" for c in fake_pepper.calls]
    assert methods.index("ALMotion.wakeUp", methods.index("ALMotion.wakeUp") + 1) < len(methods) - 1 - methods[::-1].index("ALMotion.angleInterpolation")


def test_a_robot_that_rested_itself_is_prepared_again(fake_pepper, naoqi_robot):
    """A robot that went to rest while connected (its safety reflex, the chest button) is woken
    again before the next play: the check before each play asks, it does not wait for a reconnect."""
    naoqi_robot.prepare()
    fake_pepper.awake = False
    report = naoqi_robot.play(wave_animation(50))
    assert report.completed and fake_pepper.awake
    assert len(fake_pepper.calls_to("ALMotion.wakeUp")) == 2


def test_a_ready_robot_is_only_asked_not_prepared_again(fake_pepper, naoqi_robot):
    """Before each play a prepared robot gets one state query (ALMemory: wake and autonomous life
    state), and nothing else of prepare()."""
    naoqi_robot.prepare()
    naoqi_robot.play(wave_animation(50))
    report = naoqi_robot.play(wave_animation(50))
    assert report.completed and not any("prepared again" in w for w in report.warnings)
    assert len(fake_pepper.calls_to("ALMotion.wakeUp")) == 1
    assert [c["args"] for c in fake_pepper.calls_to("ALMemory.getListData")] == [(["robotIsWakeUp", "AutonomousLife/State"],)] * 2


def test_the_eyes_fade_to_neutral_after_each_play(fake_pepper, naoqi_robot):
    """After a play whose eyes are red to the last frame, the robot's eyes fade to the neutral
    colour (white) over NEUTRAL_FADE_S: no animation's colour stays on through the rating."""
    naoqi_robot.prepare()
    report = naoqi_robot.play(_red())
    assert report.completed
    assert fake_pepper.calls_to("ALLeds.fadeRGB")[-1]["args"] == ("FaceLeds", *NEUTRAL_EYES, NEUTRAL_FADE_S)
    time.sleep(NEUTRAL_FADE_S / SPEED + 0.1)
    np.testing.assert_allclose(fake_pepper.snapshot()["leds"], NEUTRAL_48)


def test_rest_restores_autonomous_life_as_prepare_found_it(fake_pepper, naoqi_robot):
    """rest() sends ALMotion.rest and puts autonomous life and each of its abilities back to
    what prepare() found (here: interactive, BasicAwareness off)."""
    fake_pepper.life_state = "interactive"
    fake_pepper.abilities["BasicAwareness"] = False
    found = dict(fake_pepper.abilities)
    naoqi_robot.prepare()
    assert fake_pepper.life_state == "disabled" and not any(fake_pepper.abilities.values())
    naoqi_robot.play(wave_animation(20))
    naoqi_robot.rest()
    assert len(fake_pepper.calls_to("ALMotion.rest")) == 1 and not fake_pepper.awake
    assert fake_pepper.life_state == "interactive"
    assert fake_pepper.abilities == found and set(found) == set(AUTONOMOUS_ABILITIES)
    # The next play wakes it and turns autonomous life off again.
    assert naoqi_robot.play(wave_animation(20)).completed
    assert fake_pepper.awake and fake_pepper.life_state == "disabled"


def test_a_frozen_robot_is_given_up_within_timeline_plus_margins(fake_pepper):
    """A robot that stops answering 0.3 s into the motion (connection open, nothing answered):
    the report fails at the timeline + end_margin + stop_timeout, says the stop was not
    confirmed, and rest() then does not wait on its motion: it only tries autonomous life, for
    stop_timeout, and says both."""
    robot = NaoqiRobot(fake_pepper.endpoint, connect_timeout=1.0, call_timeout=2.0, end_margin=1.0, stop_timeout=0.5)
    robot.prepare()
    fake_pepper.speed = 1.0
    fake_pepper.freeze_after = 0.3
    t0 = time.monotonic()
    report = robot.play(wave_animation(25))
    elapsed = time.monotonic() - t0
    assert not report.completed and "did not finish" in report.reason
    assert "the robot did not confirm the stop within 0.5 s: use the robot's chest button" in report.reason
    assert report.nominal + 1.0 <= elapsed < report.nominal + 1.0 + 0.5 + 0.5
    assert fake_pepper.calls_to("ALMotion.killTasksUsingResources")  # it was asked to stop
    t1 = time.monotonic()
    with pytest.raises(RobotError, match="not put to rest: .* did not answer when it was last stopped; "
                                         "ALAutonomousLife.setAutonomousAbilityEnabled .* no answer within 0.5 s"):
        robot.rest()
    assert time.monotonic() - t1 < 1.0
    assert fake_pepper.calls_to("ALMotion.rest") == []
    robot.close()


def test_the_virtual_robot_ends_plays_with_neutral_eyes_and_rests(tmp_path):
    """The server's virtual robot reports neutral eyes at rest and after a play, and rest()
    leaves it idle at StandInit."""
    robot = VirtualRobot(state_path=tmp_path / "state.json")
    assert robot.status().leds == NEUTRAL_48
    robot.prepare()
    assert robot.play(_red(5)).completed
    assert robot.status().leds == NEUTRAL_48
    robot.rest()
    status = robot.status()
    assert not status.playing and status.leds == NEUTRAL_48


def test_the_robot_layer_imports_nothing_from_the_study_app():
    """No module of robot/ imports study (the study app registers its catalogue with the robot
    layer instead, and the views that need studies live in study/)."""
    offenders = []
    for path in sorted((ROOT / "robot").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            offenders += [f"{path.relative_to(ROOT)}: {n}" for n in names if n == "study" or n.startswith("study.")]
    assert offenders == []


def test_a_second_sigint_stops_waiting_with_one_line_and_restores_autonomous_life(fake_pepper, tmp_path):
    """`manage.py play` on a robot whose ALMotion answers one call at a time (the stop cannot be
    confirmed while the motion runs): the first SIGINT starts the stop, the second one ends the
    waiting at once. One line, no traceback, exit 130; it says the stop was not confirmed and
    names the chest button, and autonomous life is restored all the same."""
    fake_pepper.speed = 1.0
    fake_pepper.serial = ("ALMotion",)
    path = tmp_path / "wave.json"
    path.write_text(wave_animation(285).to_json())
    process = subprocess.Popen([sys.executable, "manage.py", "play", str(path), "--robot", fake_pepper.endpoint],
                               cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        _wait_for(lambda: fake_pepper.calls_to("ALMotion.angleInterpolation"), 60, "the motion to start")
        time.sleep(0.5)
        process.send_signal(signal.SIGINT)
        _wait_for(lambda: fake_pepper.calls_to("ALMotion.killTasksUsingResources"), 10, "the stop")
        time.sleep(0.3)
        process.send_signal(signal.SIGINT)
        second = time.monotonic()
        out, err = process.communicate(timeout=20)
        left = time.monotonic() - second
    finally:
        process.kill()
    assert process.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "interrupted by SIGINT, then SIGINT (stopped waiting on the robot)" in lines[0]
    assert ("the operator stopped waiting before the robot confirmed the stop: use the robot's chest button"
            in lines[0])
    assert "not put to rest (the operator stopped waiting); autonomous life 'solitary' restored" in lines[0]
    assert left < 3.0  # not the 2 s stop timeout plus the rest of the 11.9 s motion
    assert fake_pepper.life_state == "solitary" and all(fake_pepper.abilities.values())
    assert fake_pepper.snapshot()["playing"]  # it is honest: the motion was still running
