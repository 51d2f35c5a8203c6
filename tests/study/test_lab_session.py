"""The end of a participant's session on a lab robot (``study.lab.plays.end_lab_session``):
the robot rests with its autonomous life restored, never over another play, and the next play
prepares it again. Against the simulated Pepper over libqi."""
from __future__ import annotations

import pytest
from django.core.cache import cache

from study.lab import plays as robot_play, robot as lab_robot
from tests.study.factories import create_stimuli


@pytest.fixture(autouse=True)
def fresh_state():
    """No robot object or cached robot state kept from another test."""
    cache.clear()
    yield
    cache.clear()
    for address in list(robot_play._robots):
        robot_play.forget_robot(address)


def test_the_end_of_a_session_rests_the_robot_and_restores_autonomous_life(db, fake_pepper):
    """After plays through the study's robot object, end_lab_session rests the robot and gives
    autonomous life back as the first prepare found it; the next play prepares it again."""
    fake_pepper.life_state = "interactive"
    robot_play.robot_for(fake_pepper.endpoint)  # connected and prepared, as a first play does
    assert fake_pepper.life_state == "disabled"
    assert robot_play.end_lab_session(fake_pepper.endpoint) is True
    assert len(fake_pepper.calls_to("ALMotion.rest")) == 1 and not fake_pepper.awake
    assert fake_pepper.life_state == "interactive"
    assert fake_pepper.endpoint not in robot_play._robots  # the next play connects and prepares afresh
    create_stimuli(n_frames=10, n_designed=2, longitudes=range(1))
    from study.models import Stimulus

    report = robot_play.robot_for(fake_pepper.endpoint).play(Stimulus.objects.first().to_animation())
    assert report.completed and fake_pepper.awake and fake_pepper.life_state == "disabled"


def test_another_workers_prepare_does_not_hide_the_autonomous_life_to_restore(db, fake_pepper):
    """Two server processes each prepare the robot: the second finds autonomous life already off,
    yet the session's end, handled by either, restores what the first found (kept in the cache)."""
    fake_pepper.life_state = "solitary"
    robot_play.robot_for(fake_pepper.endpoint)
    robot_play.forget_robot(fake_pepper.endpoint)  # as if the next request came to another worker
    second = robot_play.robot_for(fake_pepper.endpoint)
    assert second.found_life[0] == "disabled"
    assert robot_play.end_lab_session(fake_pepper.endpoint) is True
    assert fake_pepper.life_state == "solitary"


def test_a_busy_robot_is_not_rested(db, fake_pepper):
    """While another play holds the robot lock, the session's end leaves the robot alone."""
    token = lab_robot.claim_robot(fake_pepper.endpoint, 30.0)
    assert token is not None
    assert robot_play.end_lab_session(fake_pepper.endpoint) is False
    assert fake_pepper.calls_to("ALMotion.rest") == []
    lab_robot.release_robot(fake_pepper.endpoint, token)


def test_an_unreachable_robot_does_not_fail_the_session_end(db):
    """A robot nobody answers for: end_lab_session logs it, returns False and frees the lock."""
    from study.models import RobotLock

    assert robot_play.end_lab_session("tcp://127.0.0.1:1") is False
    assert RobotLock.objects.get(robot="tcp://127.0.0.1:1").expires_at is None
