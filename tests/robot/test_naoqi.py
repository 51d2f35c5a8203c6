"""NaoqiRobot against the fake Pepper on loopback, over libqi's real protocol."""
from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest

from robot.base import RobotError
from robot.naoqi import NaoqiRobot
from robot.pepper import (AUTONOMOUS_ABILITIES, JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS, NEUTRAL_EYES,
                          NEUTRAL_FADE_S, STAND_INIT)
from robot.qi_link import Link
from robot.timeline import int_rgb

from tests.conftest import FAKE_PEPPER_SPEED as SPEED

from .conftest import wave_animation

# Wall-clock bounds on the robot's replies: bin/test runs these alone, after the parallel pass.
pytestmark = pytest.mark.timing


def _methods(pepper) -> list[str]:
    return [f"{c['service']}.{c['method']}" for c in pepper.calls]


def test_motion_timeline_equals_the_clamped_animation(fake_pepper, naoqi_robot):
    """The angle lists the robot receives are the animation's joints after clamping (1e-6)."""
    anim = wave_animation(amplitude=1.2)  # swings LShoulderPitch beyond its limit
    report = naoqi_robot.play(anim)
    assert report.completed, report.reason
    (call,) = fake_pepper.calls_to("ALMotion.angleInterpolation")
    names, angle_lists, time_lists, absolute = call["args"]
    assert list(names) == list(JOINT_NAMES) and absolute is True
    lower = np.array([JOINT_LIMITS[n][0] for n in JOINT_NAMES])
    upper = np.array([JOINT_LIMITS[n][1] for n in JOINT_NAMES])
    expected = np.clip(anim.joints, lower, upper)
    assert (expected != anim.joints).any()  # the test really exercises clamping
    np.testing.assert_allclose(np.array(angle_lists).T, expected, atol=1e-6)
    for times in time_lists:
        np.testing.assert_allclose(np.diff(times), 1 / anim.fps, atol=1e-6)
    assert any("clamped" in w for w in report.warnings)


def test_led_timelines_equal_the_animation(fake_pepper, naoqi_robot):
    """Each of the 16 eye LEDs receives the animation's colours (to 1/255) at the motion's key
    times, counted from the motion's start, then one more key: the neutral colour NEUTRAL_FADE_S
    after the last frame (the eyes' fade on the robot's own timeline)."""
    anim = wave_animation()
    assert naoqi_robot.play(anim).completed
    (motion,) = fake_pepper.calls_to("ALMotion.angleInterpolation")
    led_calls = fake_pepper.calls_to("ALLeds.fadeListRGB")
    assert len(led_calls) == 16
    for call in led_calls:
        group, colours, times = call["args"]
        eye, k = ("R" if group.startswith("Right") else "L"), int(group[-1]) - 1
        cols = [LED_COLUMNS.index(f"{eye}{k}{c}") for c in "RGB"]
        decoded = np.array([int_rgb(int(c)) for c in colours])
        np.testing.assert_allclose(decoded[:-1], np.round(anim.leds[:, cols] * 255) / 255, atol=1e-6)
        assert decoded[-1] == pytest.approx(NEUTRAL_EYES)
        assert times[-1] - times[-2] == pytest.approx(NEUTRAL_FADE_S)
        # Timed from the motion's start: the same keys, earlier by how long after the motion
        # this list was sent (well under the 0.5 s ramp).
        offset = np.array(motion["args"][2][0]) - np.array(times[:-1])
        np.testing.assert_allclose(offset, offset[0], atol=1e-6)
        assert 0 <= offset[0] < 0.5


def test_standinit_before_and_after_and_few_calls(fake_pepper, naoqi_robot):
    """prepare() turns autonomy off, wakes and goes to StandInit; play() of a prepared robot sends
    20 calls (one ALMemory query for wake and life state, getAngles, the motion, 16 LED lists
    ending in the neutral colour, StandInit), counted as the simulated Pepper received them, and
    ends in StandInit with the eyes neutral."""
    naoqi_robot.prepare()
    assert fake_pepper.life_state == "disabled"
    assert not any(fake_pepper.abilities[a] for a in AUTONOMOUS_ABILITIES)
    assert fake_pepper.awake
    before = len(fake_pepper.calls)
    report = naoqi_robot.play(wave_animation())
    assert report.completed
    played = _methods(fake_pepper)
    assert "ALRobotPosture.goToPosture" in played[:before][-2:]
    assert played[before:] == ["ALMemory.getListData", "ALMotion.getAngles", "ALMotion.angleInterpolation",
                               *["ALLeds.fadeListRGB"] * 16, "ALRobotPosture.goToPosture"]
    assert fake_pepper.calls_to("ALRobotPosture.goToPosture")[-1]["args"][0] == "StandInit"
    assert report.calls == len(played) - before == 20
    snapshot = fake_pepper.snapshot()
    assert all(abs(snapshot["posture"][n] - STAND_INIT[n]) < 1e-6 for n in JOINT_NAMES)
    np.testing.assert_allclose(snapshot["leds"], list(NEUTRAL_EYES) * 16)


def test_timing_follows_the_robot_clock(fake_pepper, naoqi_robot):
    """The play waits for the robot's timeline (ramp included) at the fake's speed, and ends
    soon after it (a loaded machine adds some overhead, not per-frame delays)."""
    report = naoqi_robot.play(wave_animation())
    assert report.nominal == pytest.approx(0.5 + 284 / 25)
    posture_time = 2.0 / SPEED  # goToPosture at half speed
    assert report.nominal / SPEED + posture_time <= report.duration < report.nominal / SPEED + posture_time + 2.0
    (motion,) = [f for f in fake_pepper.finished if f["kind"] == "motion" and f["nominal"] > 0.5]
    assert motion["end"] - motion["start"] == pytest.approx(report.nominal / SPEED, abs=0.1)


def test_dropped_connection_mid_play_fails_within_the_timeout(fake_pepper):
    """The robot drops the connection 0.3 s into the motion: the report fails, says so, quickly;
    the next play reconnects and completes."""
    robot = NaoqiRobot(fake_pepper.endpoint, connect_timeout=2.0, call_timeout=2.0, end_margin=1.0)
    robot.prepare()
    fake_pepper.speed = 1.0  # real time: the animation alone would take 11.9 s
    fake_pepper.drop_after = 0.3
    t0 = time.monotonic()
    report = robot.play(wave_animation())
    elapsed = time.monotonic() - t0
    assert not report.completed
    assert "lost" in report.reason
    assert elapsed < 3.0
    fake_pepper.drop_after = None
    fake_pepper.speed = SPEED
    assert fake_pepper.listening.wait(2.0)  # the robot is back
    again = robot.play(wave_animation(50))
    assert again.completed, again.reason
    robot.close()


def test_slow_robot_gives_a_failed_report_not_a_hang(fake_pepper):
    """A robot that answers after 3 s against a 0.5 s call timeout: failed report within ~1 s."""
    fake_pepper.latency = 3.0
    robot = NaoqiRobot(fake_pepper.endpoint, connect_timeout=1.0, call_timeout=0.5, end_margin=0.5)
    t0 = time.monotonic()
    report = robot.play(wave_animation(50))
    assert not report.completed and "no answer within 0.5 s" in report.reason
    assert time.monotonic() - t0 < 1.5
    robot.close()


def test_unreachable_and_silent_robots_fail_at_the_connect_timeout():
    """A socket that accepts but never speaks fails at the connect timeout, and so does a port
    where nobody listens (refused at once, the failure waits out the timeout: the two cannot be
    told apart by time), each no sooner and not much later."""
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen()
        port = listener.getsockname()[1]
        robot = NaoqiRobot(f"tcp://127.0.0.1:{port}", connect_timeout=0.5)
        t0 = time.monotonic()
        report = robot.play(wave_animation(20))
        assert not report.completed and "no answer" in report.reason
        assert 0.5 <= time.monotonic() - t0 < 1.5
    t0 = time.monotonic()
    refused = NaoqiRobot(f"tcp://127.0.0.1:{port}", connect_timeout=0.5).play(wave_animation(20))
    assert not refused.completed and "cannot connect" in refused.reason
    assert 0.5 <= time.monotonic() - t0 < 1.5
    with pytest.raises(RobotError):
        NaoqiRobot(f"tcp://127.0.0.1:{port}", connect_timeout=0.5).prepare()


def test_stop_cancels_motion_and_leds(fake_pepper, naoqi_robot):
    """stop() from another thread kills the robot's motion task and fades its eyes to the neutral
    colour; the play ends as "stopped" once the robot showed no motion task and still joints."""
    fake_pepper.speed = 1.0
    threading.Timer(0.5, naoqi_robot.stop).start()
    t0 = time.monotonic()
    report = naoqi_robot.play(wave_animation())
    assert not report.completed and report.reason == "stopped"
    assert time.monotonic() - t0 < 2.0
    methods = _methods(fake_pepper)
    assert "ALMotion.killTasksUsingResources" in methods
    assert methods.index("ALMotion.killTasksUsingResources") < methods.index("ALMotion.getTaskList")
    assert methods.count("ALMotion.getTaskList") >= 2  # the joints were seen still twice
    assert fake_pepper.calls_to("ALLeds.fadeRGB")[-1]["args"] == ("FaceLeds", *NEUTRAL_EYES, NEUTRAL_FADE_S)
    assert not fake_pepper.snapshot()["playing"]


def test_nan_animation_is_refused_before_moving(fake_pepper, naoqi_robot):
    """An animation with NaN is refused; nothing is sent to the motion."""
    anim = wave_animation(20)
    anim.joints[4, 0] = np.nan
    report = naoqi_robot.play(anim)
    assert not report.completed and "refused" in report.reason and "frame 4" in report.reason
    assert fake_pepper.calls_to("ALMotion.angleInterpolation") == []


@pytest.mark.parametrize("args, message", [
    ((["HeadYaw", "Elbow"], [[0.1], [0.2]], [[1.0], [1.0]], True), "unknown joint name 'Elbow'"),
    ((["HeadYaw", "HeadPitch"], [[0.1]], [[1.0], [1.0]], True), "2 joint names but 1 angle lists"),
    ((["HeadYaw"], [[0.1, 0.2]], [[1.0]], True), "2 angles but 1 times"),
    ((["HeadYaw"], [[0.1, 0.2]], [[1.0, 1.0]], True), "strictly increasing"),
])
def test_fake_pepper_checks_arguments_like_naoqi(fake_pepper, args, message):
    """angleInterpolation with a bad joint name, mismatched lists or non-increasing times is an
    error for the caller, over the protocol."""
    link = Link(fake_pepper.endpoint, 1.0, 1.0).connect()
    try:
        with pytest.raises(RobotError, match=message):
            link.call("ALMotion", "angleInterpolation", *args)
        with pytest.raises(RobotError, match="unknown LED or group name"):
            link.call("ALLeds", "fadeListRGB", "NoseLed", [0xFF0000], [1.0])
    finally:
        link.close()


def test_status_reads_posture_and_leds(fake_pepper, naoqi_robot):
    """status() reports the robot's posture and its 48 LED values (the twin view's data)."""
    fake_pepper.leds[LED_COLUMNS.index("L3G")] = 0.75
    status = naoqi_robot.status()
    assert status.connected and len(status.leds) == 48
    assert status.leds[LED_COLUMNS.index("L3G")] == 0.75
    assert status.posture["RShoulderPitch"] == pytest.approx(STAND_INIT["RShoulderPitch"])


def test_a_robot_without_the_memory_keys_is_asked_directly(fake_pepper, naoqi_robot):
    """A robot whose ALMemory holds no robotIsWakeUp key yet (never raised since it booted):
    the check before the play asks ALMotion and ALAutonomousLife instead (22 calls) and the
    play completes without preparing the ready robot again."""
    naoqi_robot.prepare()
    fake_pepper.memory_missing = {"robotIsWakeUp"}
    before = len(fake_pepper.calls)
    report = naoqi_robot.play(wave_animation(50))
    assert report.completed and not any("prepared again" in w for w in report.warnings)
    played = _methods(fake_pepper)[before:]
    assert played[:3] == ["ALMemory.getListData", "ALMotion.robotIsWakeUp", "ALAutonomousLife.getState"]
    assert report.calls == len(played) == 22
