"""What the robot layer says after a stop and a rest is what it saw on the robot: against the
simulated Pepper over libqi, a robot slow to cancel, one whose ALMotion answers calls one at a
time, one that drops the connection mid-stop or mid-rest, and an operator who stops waiting."""
from __future__ import annotations

import socket
import threading
import time

import pytest

from robot.base import RobotError
from robot.naoqi import NaoqiRobot
from robot.pepper import JOINT_NAMES

from .conftest import wave_animation

# Wall-clock bounds on the robot's replies: bin/test runs these alone, after the parallel pass.
pytestmark = pytest.mark.timing

UNCONFIRMED = "the robot did not confirm the stop within 1 s: use the robot's chest button"


@pytest.fixture
def real_time(fake_pepper):
    """The fake Pepper in real time: the 285-frame wave's 11.9 s timeline outlasts every wait."""
    fake_pepper.speed = 1.0
    return fake_pepper


def _robot(pepper, **options) -> NaoqiRobot:
    robot = NaoqiRobot(pepper.endpoint, **{"connect_timeout": 1.0, "call_timeout": 1.0, "end_margin": 1.0,
                                           "stop_timeout": 1.0, **options})
    robot.prepare()
    return robot


def _stop_after(robot: NaoqiRobot, seconds: float) -> list[float]:
    """Call robot.stop() ``seconds`` from now on another thread; the list gets the time it did."""
    when: list[float] = []

    def stop() -> None:
        when.append(time.monotonic())
        robot.stop()

    threading.Timer(seconds, stop).start()
    return when


def test_a_robot_slow_to_cancel_is_watched_until_it_is_still(real_time):
    """A robot whose motion goes on 0.6 s after the kill: the play waits until it shows no motion
    task and still joints, then reports "stopped" (not before the motion really ended)."""
    real_time.cancel_delay = 0.6
    robot = _robot(real_time, stop_timeout=2.0)
    stopped = _stop_after(robot, 0.5)
    report = robot.play(wave_animation())
    ended = time.monotonic()
    assert report.reason == "stopped"
    assert 0.6 <= ended - stopped[0] < 2.5  # the delay, then two readings (a loaded machine adds some)
    assert not real_time.snapshot()["playing"]
    assert len(real_time.calls_to("ALMotion.getTaskList")) >= 3  # asked while it still moved, then twice still
    robot.close()


def test_a_robot_that_cancels_too_late_is_not_reported_stopped(real_time):
    """A robot whose motion goes on 3 s after the kill, against a 1 s stop timeout: the report
    says the stop was not confirmed, names the running task and the chest button, within about
    the stop timeout; the robot is indeed still moving."""
    real_time.cancel_delay = 3.0
    robot = _robot(real_time)
    stopped = _stop_after(robot, 0.5)
    report = robot.play(wave_animation())
    assert time.monotonic() - stopped[0] < 1.0 + 1.5
    assert report.reason == f"{UNCONFIRMED} (motion tasks still running: angleInterpolation)"
    assert real_time.snapshot()["playing"]
    robot.close()


def test_a_robot_that_answers_one_call_at_a_time(real_time):
    """ALMotion runs one call at a time, so the kill waits behind the running motion: the report
    says the stop was not confirmed (the robot did not answer) and the robot is still moving;
    rest() does not wait on its motion, says so, and still restores autonomous life."""
    real_time.serial = ("ALMotion",)
    robot = _robot(real_time)
    _stop_after(robot, 0.5)
    t0 = time.monotonic()
    report = robot.play(wave_animation())
    assert time.monotonic() - t0 < 0.5 + 1.0 + 1.5
    assert report.reason.startswith(f"{UNCONFIRMED} (it did not answer")
    assert real_time.snapshot()["playing"]
    with pytest.raises(RobotError, match=r"not put to rest: .* did not answer when it was last stopped; "
                                         r"autonomous life 'solitary' restored"):
        robot.rest()
    assert real_time.life_state == "solitary" and all(real_time.abilities.values())
    assert real_time.calls_to("ALMotion.rest") == []
    robot.close()


def test_a_connection_dropped_mid_stop_is_opened_again_and_the_stop_confirmed(real_time):
    """The robot drops every connection as the kill arrives: the stop connects again, sends the
    kill again, and reports "stopped" only once it has seen the robot still."""
    real_time.drop_on = {"ALMotion.killTasksUsingResources": 1}
    robot = _robot(real_time, stop_timeout=3.0)
    _stop_after(robot, 0.5)
    report = robot.play(wave_animation())
    assert report.reason == "stopped", report.reason
    assert len(real_time.calls_to("ALMotion.killTasksUsingResources")) == 2
    assert not real_time.snapshot()["playing"]
    robot.close()


def test_a_robot_that_drops_every_stop_is_not_reported_stopped(real_time):
    """A robot that drops the connection on every kill: the stop keeps reconnecting until the
    stop timeout, then says it saw the connection lost, not "stopped"."""
    real_time.drop_on = {"ALMotion.killTasksUsingResources": 10 ** 6}
    robot = _robot(real_time)
    stopped = _stop_after(robot, 0.5)
    report = robot.play(wave_animation())
    assert time.monotonic() - stopped[0] < 1.0 + 2.0
    assert report.reason.startswith(f"{UNCONFIRMED} (connection lost")
    assert len(real_time.calls_to("ALMotion.killTasksUsingResources")) >= 2
    robot.close()


def test_rest_after_dropped_connections_is_retried(fake_pepper):
    """The robot drops the connection on the first two ALMotion.rest calls: rest() connects and
    tries again, and says that it rests (stiffness off, as read back) after 2 dropped
    connections, with autonomous life as prepare() found it."""
    robot = _robot(fake_pepper)
    assert robot.play(wave_animation(20)).completed
    fake_pepper.drop_on = {"ALMotion.rest": 2}
    seen = robot.rest()
    assert seen == "it rests (stiffness off) (after 2 dropped connections); autonomous life 'solitary' restored"
    assert len(fake_pepper.calls_to("ALMotion.rest")) == 3
    assert fake_pepper.calls_to("ALMotion.getStiffnesses")[-1]["args"] == (list(JOINT_NAMES),)
    assert not fake_pepper.awake and fake_pepper.stiffness == [0.0] * len(JOINT_NAMES)
    assert fake_pepper.life_state == "solitary"
    robot.close()


def test_rest_gives_up_at_its_bound_and_still_restores_autonomous_life(fake_pepper):
    """A robot that drops the connection on every ALMotion.rest: rest() retries for rest_retry
    seconds, then raises saying how often it tried; autonomous life is restored all the same."""
    robot = _robot(fake_pepper, rest_retry=1.0)
    fake_pepper.drop_on = {"ALMotion.rest": 10 ** 6}
    t0 = time.monotonic()
    with pytest.raises(RobotError, match=r"lost .*\(tried \d+ times over 1 s\); autonomous life 'solitary' restored"):
        robot.rest()
    assert time.monotonic() - t0 < 2 * 1.0 + 2.0  # each step's rest_retry, and the last attempt
    assert len(fake_pepper.calls_to("ALMotion.rest")) >= 3
    assert fake_pepper.awake and fake_pepper.life_state == "solitary"
    robot.close()


def test_abandon_ends_the_stop_at_once(real_time):
    """On a robot that cannot confirm the stop (ALMotion one call at a time), abandon() ends the
    wait at once, long before the stop timeout, and the report says the operator stopped
    waiting; rest() then only restores autonomous life."""
    real_time.serial = ("ALMotion",)
    robot = _robot(real_time, stop_timeout=10.0)
    _stop_after(robot, 0.3)
    abandoned: list[float] = []
    threading.Timer(0.8, lambda: (abandoned.append(time.monotonic()), robot.abandon())).start()
    report = robot.play(wave_animation())
    assert time.monotonic() - abandoned[0] < 1.0  # the polling's slices, on a loaded machine
    assert report.reason.startswith("the operator stopped waiting before the robot confirmed the stop: "
                                    "use the robot's chest button")
    with pytest.raises(RobotError, match=r"not put to rest \(the operator stopped waiting\); "
                                         r"autonomous life 'solitary' restored"):
        robot.rest()
    assert real_time.life_state == "solitary"
    robot.close()


def test_rest_of_a_robot_never_reached_is_not_retried():
    """rest() of a robot that this object never reached (nobody listens) fails at once, naming
    the address, instead of retrying for rest_retry seconds: only a dropped connection is retried."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    robot = NaoqiRobot(f"tcp://127.0.0.1:{port}", connect_timeout=0.5, rest_retry=5.0)
    robot.found_life = ("solitary", {})
    t0 = time.monotonic()
    with pytest.raises(RobotError, match=f"cannot connect to the robot at tcp://127.0.0.1:{port}"):
        robot.rest()
    assert time.monotonic() - t0 < 1.0


def test_a_stop_while_preparing_halts_the_robot_and_says_what_was_seen(real_time):
    """stop() while prepare() waits on goToPosture (2 s at half speed): the posture motion is
    killed, the robot watched until still, and prepare() raises saying so, at once."""
    robot = NaoqiRobot(real_time.endpoint, connect_timeout=1.0, call_timeout=1.0, stop_timeout=1.0)
    stopped = _stop_after(robot, 0.3)  # prepare() takes over 2 s: the stop comes while it runs
    with pytest.raises(RobotError, match=r"stopped while preparing \(no motion task left, joints still\)"):
        robot.prepare()
    assert time.monotonic() - stopped[0] < 1.5
    assert real_time.calls_to("ALMotion.killTasksUsingResources")
    assert not real_time.snapshot()["playing"]
    robot.close()
