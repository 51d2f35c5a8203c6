"""A lab robot driven by the server: a whole participant run against the simulated Pepper over
libqi, one animation at a time per robot, failures on the dashboard, automatic reconnection."""
from __future__ import annotations

import json
import threading
from datetime import timedelta

import pytest
from django.core.cache import cache
from django.db import connection
from django.test import Client
from django.utils import timezone

from robot.fake_pepper import FakePepper
from study.lab import plays as lab_plays, robot as lab_robot, session_end
from study.models import Participant, Play, RobotLock
from study.participant.plan import create_participants
from study.participant.steps import trial_of
from tests.conftest import FAKE_PEPPER_SPEED as SPEED
from tests.study.experimenter_helpers import login_client
from tests.study.factories import create_stimuli, create_study
from tests.study.helpers import answer_data

SMALL = {"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1}


@pytest.fixture(autouse=True)
def fresh_state():
    """No robot status cached and no robot object kept from another test: a port freed by one
    test's simulated Pepper may be given to the next one's."""
    cache.clear()
    yield
    cache.clear()
    for address in list(lab_plays._robots):
        lab_plays.forget_robot(address)


@pytest.fixture
def pepper(fake_pepper):
    """The simulated Pepper of ``tests/conftest.py``, under this module's name."""
    return fake_pepper


@pytest.fixture
def lab_study(db, pepper):
    create_stimuli(n_frames=10, n_designed=18, longitudes=range(2))
    return create_study("lab", owner_name="alice", robot_address=pepper.endpoint, counts=SMALL)


def robot_play(client: Client, participant: Participant, trial_id: int, index: int):
    return client.post(f"/p/{participant.code}/play/", json.dumps({"event": "robot", "trial": trial_id, "index": index}),
                       content_type="application/json")


def run_participant(client: Client, participant: Participant) -> int:
    """Start, then answer every step, playing each animation on the robot through the play
    endpoint as the participant's page does. Returns the number of plays asked for."""
    assert client.post(f"/p/{participant.code}/start/").status_code == 302
    plays = 0
    while True:
        participant.refresh_from_db()
        step = participant.current_step
        if step["kind"] == "debrief":
            return plays
        assert client.get(f"/p/{participant.code}/").status_code == 200
        trial = trial_of(participant, step)
        if step["kind"] in ("watch", "rate"):
            for index in range(len(trial.stimuli())):
                response = robot_play(client, participant, trial.pk, index)
                assert response.status_code == 200 and response.json()["completed"], response.content
                plays += 1
        response = client.post(f"/p/{participant.code}/", answer_data(participant, step, trial))
        assert response.status_code == 302, response.content.decode()[:1000]


@pytest.mark.django_db(transaction=True)  # the robot rests in a thread of its own, on its own connection
def test_whole_participant_run_on_the_simulated_pepper(lab_study, pepper):
    """A participant goes from consent to debrief with every animation played on the simulated
    Pepper over libqi: each play is recorded complete on that robot, the robot received one
    timed motion per play, the session's end (after the final submit's response) put it to rest
    with autonomous life restored, and the dashboard shows the robot connected and the run complete."""
    participant = create_participants(lab_study, 1)[0]
    n = run_participant(Client(), participant)
    assert session_end.wait_for_rests(30.0)
    participant.refresh_from_db()
    assert participant.status == Participant.Status.COMPLETED
    assert n == 2 * 2 * 2 + 1 + 9
    plays = Play.objects.filter(participant=participant)
    assert plays.count() == n and all(p.completed and p.robot == pepper.endpoint and p.ended_at > p.started_at for p in plays)
    assert len(pepper.calls_to("ALMotion.angleInterpolation")) == n
    # prepare() took autonomous life off; the end of the session rested the robot and gave it back.
    assert [c["args"] for c in pepper.calls_to("ALAutonomousLife.setState")] == [("disabled",), ("solitary",)]
    # The last calls: autonomous life set back, then read back to check it.
    assert len(pepper.calls_to("ALMotion.rest")) == 1 and [c["method"] for c in pepper.calls[-2:]] == ["setState", "getState"]
    assert pepper.snapshot()["life_state"] == "solitary" and not pepper.snapshot()["awake"]
    data = login_client("alice").get("/experimenter/lab/dashboard.json").json()
    assert data["robot"]["ok"] and data["robot"]["busy"] is None and data["robot"]["heartbeat"]
    assert data["participants"][0]["status"] == "completed" and data["participants"][0]["plays"] == n


def _at_rating_trial(client: Client, participant: Participant):
    client.post(f"/p/{participant.code}/start/")
    participant.refresh_from_db()
    participant.step = next(i for i, s in enumerate(participant.steps) if s["kind"] == "rate" and s["part"] == "B")
    participant.save()
    return trial_of(participant, participant.current_step)


def test_one_animation_at_a_time_per_robot(lab_study):
    """While the robot is claimed, by the experimenter's test play or a participant's play, a
    participant's play and a test play are refused as busy and record nothing; once free, they play."""
    client = Client()
    participant = create_participants(lab_study, 1)[0]
    trial = _at_rating_trial(client, participant)
    address = lab_study.robot_address
    token = lab_robot.claim_robot(address, 60)
    assert token is not None and lab_robot.claim_robot(address, 60) is None
    response = robot_play(client, participant, trial.pk, 0)
    assert response.status_code == 409 and "busy" in response.json()["error"]
    assert not Play.objects.filter(participant=participant).exists()
    lab_robot.release_robot(address, token)
    # A participant's play holds it now (as while it moves): the test play must wait.
    other = create_participants(lab_study, 1)[0]
    other_trial = _at_rating_trial(client, other)
    play = Play.objects.create(participant=other, trial=other_trial, stimulus=other_trial.stimulus, phase="rating",
                               robot=address, started_at=timezone.now())
    RobotLock.objects.filter(robot=address).update(play=play, expires_at=timezone.now() + timedelta(seconds=60))
    alice = login_client("alice")
    busy = alice.post("/experimenter/lab/robot/test-play/", {"animation": ""})
    assert busy.status_code == 409 and other.code in busy.json()["reason"]
    assert alice.get("/experimenter/lab/dashboard.json").json()["robot"]["busy"].endswith(other.code)
    # An expired claim (its worker died) frees the robot.
    RobotLock.objects.filter(robot=address).update(expires_at=timezone.now() - timedelta(seconds=1))
    assert robot_play(client, participant, trial.pk, 0).json()["completed"]
    ok = alice.post("/experimenter/lab/robot/test-play/", {"animation": ""})
    assert ok.status_code == 200 and ok.json()["ok"], ok.content


@pytest.mark.django_db(transaction=True)
def test_concurrent_plays_on_one_robot_play_one_at_a_time(pepper):
    """Two participants pressing play at the same moment on one robot: one plays, the other is
    told the robot is busy; the robot never received overlapping motions."""
    if connection.vendor == "sqlite" and connection.is_in_memory_db():
        # SQLite's shared-cache memory database (the test database) locks whole tables and fails
        # at once instead of waiting; a file database (what the server runs on) waits. The
        # PostgreSQL pass of bin/test runs this race for real.
        pytest.skip("needs a database that lets two connections wait on each other")
    create_stimuli(n_frames=100, n_designed=18, longitudes=range(2))  # 4 s: 0.2 s on the fast clock
    study = create_study("lab2", owner_name="alice", robot_address=pepper.endpoint, counts=SMALL)
    a, b = create_participants(study, 2)
    ta, tb = _at_rating_trial(Client(), a), _at_rating_trial(Client(), b)
    lab_robot.robot_for(study.robot_address)  # connected and prepared before the race
    results = {}
    barrier = threading.Barrier(2)

    def press(participant, trial):
        barrier.wait()
        results[participant.code] = robot_play(Client(), participant, trial.pk, 0).status_code

    threads = [threading.Thread(target=press, args=args) for args in ((a, ta), (b, tb))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    assert sorted(results.values()) == [200, 409]
    assert Play.objects.count() == 1 and Play.objects.get().completed
    assert len(pepper.calls_to("ALMotion.angleInterpolation")) == 1


def test_robot_failure_reaches_the_dashboard_and_the_robot_reconnects(lab_study, pepper):
    """The connection dropping mid-play ends the play as failed (the participant is asked to
    wait for the experimenter), the failure shows on the dashboard, and the next play, a replay of
    the same trial, works without any restart: the robot layer reconnected by itself."""
    client = Client()
    participant = create_participants(lab_study, 1)[0]
    trial = _at_rating_trial(client, participant)
    lab_robot.robot_for(lab_study.robot_address)
    long = trial.stimulus
    long.n_frames, long.fps = 10, 0.5  # 20 s of timeline: 1 s on the fast clock
    long.animation_json = json.dumps({**json.loads(long.animation_json), "fps": 0.5})
    long.save()
    timer = threading.Timer(0.4, pepper.drop_connections)
    timer.start()
    response = robot_play(client, participant, trial.pk, 0)
    timer.join()
    assert response.status_code == 200
    assert not response.json()["completed"] and "wait for the experimenter" in response.json()["message"]
    failed = Play.objects.get(participant=participant)
    assert not failed.completed and failed.reason
    robot = login_client("alice").get("/experimenter/lab/dashboard.json").json()["robot"]
    assert robot["last_failure"]["participant"] == participant.code and robot["last_failure"]["reason"] == failed.reason
    replay = robot_play(client, participant, trial.pk, 0)
    assert replay.status_code == 200 and replay.json()["completed"], replay.content
    assert Play.objects.filter(participant=participant, completed=True).count() == 1


def test_dashboard_shows_a_robot_that_stopped_answering_and_its_return(db):
    """A robot that is down shows as not answering; once it is back on the same address the
    dashboard shows it connected again, and a test play works, with no restart of the server."""
    create_stimuli(n_frames=10, n_designed=18, longitudes=range(2))
    pepper = FakePepper(speed=SPEED)
    endpoint = pepper.serve("tcp://127.0.0.1:0")
    create_study("lab3", owner_name="alice", robot_address=endpoint, counts=SMALL)
    alice = login_client("alice")
    assert alice.get("/experimenter/lab3/dashboard.json").json()["robot"]["ok"]
    pepper.close()
    cache.clear()
    down = alice.get("/experimenter/lab3/dashboard.json").json()["robot"]
    assert not down["ok"] and down["detail"]
    failed = alice.post("/experimenter/lab3/robot/test-play/", {"animation": ""})
    assert failed.status_code == 502 and not failed.json()["ok"]
    assert alice.get("/experimenter/lab3/dashboard.json").json()["robot"]["last_failure"]["participant"] == "(test play)"
    back = FakePepper(speed=SPEED)
    back.serve(endpoint)
    try:
        cache.clear()
        assert alice.get("/experimenter/lab3/dashboard.json").json()["robot"]["ok"]
        played = alice.post("/experimenter/lab3/robot/test-play/", {"animation": ""})
        assert played.status_code == 200 and played.json()["ok"] and played.json()["calls"] >= 1
        assert len(back.calls_to("ALMotion.angleInterpolation")) == 1
    finally:
        back.close()
