"""The end of a participant's session on a lab robot (``study.lab.plays.end_lab_session``):
the robot rests with its autonomous life restored, never over another play, and the next play
prepares it again. Against the simulated Pepper over libqi."""
from __future__ import annotations

import threading

import pytest
from django.core.cache import cache

from study.lab import plays as lab_plays, robot as lab_robot, session_end
from tests.study.factories import create_stimuli


@pytest.fixture(autouse=True)
def fresh_state():
    """No robot object or cached robot state kept from another test."""
    cache.clear()
    yield
    cache.clear()
    for address in list(lab_plays._robots):
        lab_plays.forget_robot(address)


def test_the_end_of_a_session_rests_the_robot_and_restores_autonomous_life(db, fake_pepper):
    """After plays through the study's robot object, end_lab_session rests the robot and gives
    autonomous life back as the first prepare found it; the next play prepares it again."""
    fake_pepper.life_state = "interactive"
    lab_plays.robot_for(fake_pepper.endpoint)  # connected and prepared, as a first play does
    assert fake_pepper.life_state == "disabled"
    assert lab_plays.end_lab_session(fake_pepper.endpoint) is True
    assert len(fake_pepper.calls_to("ALMotion.rest")) == 1 and not fake_pepper.awake
    assert fake_pepper.life_state == "interactive"
    assert fake_pepper.endpoint not in lab_plays._robots  # the next play connects and prepares afresh
    create_stimuli(n_frames=10, n_designed=2, longitudes=range(1))
    from study.models import Stimulus

    report = lab_plays.robot_for(fake_pepper.endpoint).play(Stimulus.objects.first().to_animation())
    assert report.completed and fake_pepper.awake and fake_pepper.life_state == "disabled"


def test_another_workers_prepare_does_not_hide_the_autonomous_life_to_restore(db, fake_pepper):
    """Two server processes each prepare the robot: the second finds autonomous life already off,
    yet the session's end, handled by either, restores what the first found (kept in the cache)."""
    fake_pepper.life_state = "solitary"
    lab_plays.robot_for(fake_pepper.endpoint)
    lab_plays.forget_robot(fake_pepper.endpoint)  # as if the next request came to another worker
    second = lab_plays.robot_for(fake_pepper.endpoint)
    assert second.found_life[0] == "disabled"
    assert lab_plays.end_lab_session(fake_pepper.endpoint) is True
    assert fake_pepper.life_state == "solitary"


def test_a_busy_robot_is_not_rested(db, fake_pepper):
    """While another play holds the robot lock, the session's end leaves the robot alone."""
    token = lab_robot.claim_robot(fake_pepper.endpoint, 30.0)
    assert token is not None
    assert lab_plays.end_lab_session(fake_pepper.endpoint) is False
    assert fake_pepper.calls_to("ALMotion.rest") == []
    lab_robot.release_robot(fake_pepper.endpoint, token)


def test_an_unreachable_robot_does_not_fail_the_session_end(db):
    """A robot nobody answers for: end_lab_session logs it, returns False and frees the lock."""
    from study.models import RobotLock

    assert lab_plays.end_lab_session("tcp://127.0.0.1:1") is False
    assert RobotLock.objects.get(robot="tcp://127.0.0.1:1").expires_at is None


class HangingRobot:
    """A robot whose rest() hangs until the test lets it go (or 20 s pass), as a robot that has
    stopped answering holds a connection."""

    def __init__(self) -> None:
        self.resting, self.release, self.rested = threading.Event(), threading.Event(), threading.Event()

    def rest(self) -> None:
        self.resting.set()
        self.release.wait(20.0)
        self.rested.set()


@pytest.mark.django_db(transaction=True)  # the rest runs in a thread of its own, on its own connection
def test_the_debrief_never_waits_for_the_robot(stimuli):
    """The final submit of a participant on a lab robot answers, and the debrief page shows, while
    the robot's rest still hangs; the rest runs in the background, and once the robot answers it
    completes and frees the robot lock."""
    from django.test import Client

    from study.models import Participant, RobotLock
    from study.participant.plan import create_participants, start_participant
    from tests.study.conftest import SMALL
    from tests.study.factories import create_study
    from tests.study.helpers import advance, url

    address = "tcp://127.0.0.1:9"
    study = create_study(name="lab", counts=SMALL, robot_address=address)
    participant = start_participant(create_participants(study, 1)[0])
    hanging = HangingRobot()
    lab_plays._robots[address] = (address, hanging)  # the worker's robot object, as a first play leaves it
    client = Client()
    try:
        while participant.current_step["kind"] != "debrief":
            assert advance(client, participant).status_code == 302
            participant.refresh_from_db()
        assert participant.status == Participant.Status.COMPLETED
        debrief = client.get(url(participant))
        assert debrief.status_code == 200 and not hanging.rested.is_set()  # answered with the robot hanging
        assert hanging.resting.wait(10.0)  # the rest was asked for, in the background
        assert not session_end.wait_for_rests(0.2)
    finally:
        hanging.release.set()
    assert session_end.wait_for_rests(10.0) and hanging.rested.is_set()
    assert RobotLock.objects.get(robot=address).expires_at is None
