"""Plays on a lab robot driven by the server: recorded, one at a time per robot, failures shown
as "please wait for the experimenter" and replayable with nothing of the trial lost."""
from __future__ import annotations

import json
import threading
import time
from datetime import timedelta

import pytest
from django.db import connection
from django.test import Client
from django.utils import timezone

from robot import PlaybackReport
from study.lab import plays as lab_plays
from study.models import Play, RobotLock, Trial
from study.participant.plan import create_participants, start_participant
from study.participant.steps import trial_of
from tests.study.conftest import SMALL
from tests.study.factories import create_study
from tests.study.helpers import answers_for, run_to

ADDRESS = "tcp://127.0.0.1:9559"


class FakeRobot:
    """Plays take ``seconds``; the next ``failures`` plays raise ConnectionError."""

    def __init__(self, seconds: float = 0.0, failures: int = 0) -> None:
        self.seconds, self.failures, self.played = seconds, failures, []

    def play(self, animation) -> PlaybackReport:
        start = timezone.now()
        if self.failures:
            self.failures -= 1
            raise ConnectionError("robot stopped answering")
        time.sleep(self.seconds)
        self.played.append(animation.id)
        return PlaybackReport(animation.id, ADDRESS, start, timezone.now(), True)


@pytest.fixture
def robot(monkeypatch):
    fake = FakeRobot()
    monkeypatch.setattr(lab_plays, "robot_for", lambda address: fake)
    return fake


@pytest.fixture
def lab_participant(stimuli):
    study = create_study(name="lab", counts=SMALL, robot_address=ADDRESS)
    return start_participant(create_participants(study, 1)[0])


def robot_play_request(client, participant, index=0):
    participant.refresh_from_db()
    trial = trial_of(participant, participant.current_step).pk
    return client.post(f"/p/{participant.code}/play/", json.dumps({"event": "robot", "trial": trial, "index": index}),
                       content_type="application/json")


def go_to_rating(client, participant):
    """Advance to the first rating step without recording plays for it."""
    run_to(client, participant, "rate")
    Play.objects.filter(participant=participant, phase="rating").delete()


@pytest.mark.django_db
def test_a_robot_play_is_recorded_with_start_end_and_completed(lab_participant, robot):
    """The play button asks the server; it plays the trial's animation and records the play."""
    client = Client()
    go_to_rating(client, lab_participant)
    response = robot_play_request(client, lab_participant)
    assert response.status_code == 200 and response.json()["completed"] is True
    play = Play.objects.get(participant=lab_participant, phase="rating")
    assert play.robot == ADDRESS and play.completed and play.ended_at >= play.started_at
    assert robot.played == [play.stimulus.animation]
    assert RobotLock.objects.get(robot=ADDRESS).play is None  # released


@pytest.mark.django_db
def test_a_failure_asks_to_wait_is_recorded_and_replayable(lab_participant, robot):
    """A robot failure answers "please wait for the experimenter", is recorded as not completed,
    keeps the sliders refused, and a replay then completes; the trial's answer is stored once."""
    client = Client()
    go_to_rating(client, lab_participant)
    robot.failures = 1
    failed = robot_play_request(client, lab_participant).json()
    assert failed["completed"] is False and "wait for the experimenter" in failed["message"]
    play = Play.objects.get(participant=lab_participant, phase="rating")
    assert not play.completed and "robot stopped answering" in play.reason and play.ended_at
    lab_participant.refresh_from_db()
    data = answers_for(lab_participant)
    Play.objects.filter(participant=lab_participant, phase="rating", completed=True).delete()
    assert client.post(f"/p/{lab_participant.code}/", data).status_code == 400  # no completed play yet
    assert robot_play_request(client, lab_participant).json()["completed"] is True
    assert client.post(f"/p/{lab_participant.code}/", data).status_code == 302
    trial = Trial.objects.get(pk=data["trial"])
    assert trial.plays_rating == 2 and trial.rated_at is not None


@pytest.mark.django_db
def test_a_busy_robot_refuses_a_second_play(lab_participant, robot):
    """While the robot's lock is held by a running play, another play is refused (409), records
    nothing and the robot is not asked; a lock whose time ran out is taken over."""
    client = Client()
    go_to_rating(client, lab_participant)
    other = start_participant(create_participants(lab_participant.study, 1)[0])
    trial = Trial.objects.filter(participant=other, kind="rating").first()
    running = Play.objects.create(participant=other, trial=trial, stimulus=trial.stimulus, phase="rating",
                                  robot=ADDRESS, started_at=timezone.now())
    RobotLock.objects.update_or_create(robot=ADDRESS, defaults={"play": running, "expires_at": timezone.now() + timedelta(seconds=60)})
    response = robot_play_request(client, lab_participant)
    assert response.status_code == 409 and "busy" in response.json()["error"]
    assert not Play.objects.filter(participant=lab_participant, phase="rating").exists() and robot.played == []
    RobotLock.objects.filter(robot=ADDRESS).update(expires_at=timezone.now() - timedelta(seconds=1))
    assert robot_play_request(client, lab_participant).json()["completed"] is True


@pytest.mark.django_db
def test_a_lab_study_refuses_browser_plays(lab_participant, robot):
    """With a lab robot, the browser cannot record a virtual play in its place."""
    client = Client()
    go_to_rating(client, lab_participant)
    lab_participant.refresh_from_db()
    trial = trial_of(lab_participant, lab_participant.current_step).pk
    r = client.post(f"/p/{lab_participant.code}/play/", json.dumps({"event": "start", "trial": trial, "index": 0}),
                    content_type="application/json")
    assert r.status_code == 400 and "lab robot" in r.json()["error"]


@pytest.mark.django_db(transaction=True)
def test_two_participants_at_once_get_one_play_at_a_time(monkeypatch, stimuli):
    """Two participants pressing Play at the same moment on one robot: one plays, the other is
    told the robot is busy (the lock row holds across threads and connections)."""
    if connection.vendor != "postgresql":
        pytest.skip("threads on the in-memory SQLite test database share one connection; runs on PostgreSQL")
    fake = FakeRobot(seconds=0.5)
    monkeypatch.setattr(lab_plays, "robot_for", lambda address: fake)
    study = create_study(name="lab2", counts=SMALL, robot_address=ADDRESS)
    people = [start_participant(p) for p in create_participants(study, 2)]
    trials = [Trial.objects.filter(participant=p, kind="rating").first() for p in people]
    outcomes = []

    def press(trial):
        try:
            outcomes.append(lab_plays.play_on_robot(trial, trial.stimulus, "rating", 0, ADDRESS).completed)
        except lab_plays.RobotBusy:
            outcomes.append("busy")
        finally:
            connection.close()

    threads = [threading.Thread(target=press, args=(t,)) for t in trials]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(map(str, outcomes)) == ["True", "busy"] and len(fake.played) == 1
