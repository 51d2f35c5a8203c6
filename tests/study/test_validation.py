"""Every submission is validated on the server: bad ones are refused with a message and store
nothing; one participant can never read or change another's data."""
from __future__ import annotations

import json

import pytest
from django.core.cache import cache
from django.test import Client

from study.models import GodspeedAnswer, Participant, Play, Stimulus, Trial
from study.participant.plan import create_participants, start_participant
from study.participant.steps import trial_of
from tests.study.helpers import answers_for, run_to, url

pytestmark = pytest.mark.django_db


@pytest.fixture(autouse=True)
def fresh_rate_limit():
    """The code-guess counter lives in the cache: start every test with none."""
    cache.clear()


def refused(client: Client, participant: Participant, message: bytes, **overrides) -> None:
    """Post the current step with ``overrides``: expect 400 with ``message`` and no advance."""
    participant.refresh_from_db()
    before = participant.step
    data = {k: v for k, v in answers_for(participant, **overrides).items() if v is not None}
    response = client.post(url(participant), data)
    assert response.status_code == 400, response.status_code
    assert message in response.content, response.content.decode()[:3000]
    participant.refresh_from_db()
    assert participant.step == before


@pytest.mark.parametrize("overrides, message", [
    ({"valence": "1.5"}, b"less than or equal to 1"),
    ({"arousal": "-0.01"}, b"greater than or equal to 0"),
    ({"dominance": "abc"}, b"Enter a number"),
    ({"valence": "nan"}, b"Enter a number"),
    ({"valence": "0.123"}, b"one of its 100 steps"),
    ({"arousal": None}, b"Please set the Inactive"),
    ({"valence_touch_ms": "-5"}, b"greater than or equal to 0"),
    ({"trial": "999999"}, b"belongs to a different trial"),
])
def test_bad_slider_submissions_are_refused_and_store_nothing(participant, overrides, message):
    """Out of range, not a number, off the 100-step grid, untouched, bad timing, wrong trial: refused."""
    client = Client()
    run_to(client, participant, "rate")
    refused(client, participant, message, **overrides)
    assert not Trial.objects.filter(participant=participant, rated_at__isnull=False).exists()


def test_untouched_sliders_show_each_error_once(participant):
    """Three sliders left untouched (value, first value and touch time all missing) are refused
    with one message per slider, each once, and no bare "This field is required."."""
    from study import protocol

    client = Client()
    run_to(client, participant, "rate")
    participant.refresh_from_db()
    data = {k: v for k, v in answers_for(participant).items()
            if not any(k.startswith(name) for name, _, _ in protocol.SLIDERS)}
    page = client.post(url(participant), data).content.decode()
    for _, left, right in protocol.SLIDERS:
        assert page.count(f"Please set the {left} – {right} slider.") == 1, page
    assert "This field is required" not in page
    assert page.count("<li>") == len(protocol.SLIDERS)


def test_a_slider_missing_only_its_first_touch_says_so_once(participant):
    """A slider whose value came but whose first value and touch time did not (a tampered or
    broken page) reads as that slider not set, once."""
    client = Client()
    run_to(client, participant, "rate")
    participant.refresh_from_db()
    data = {k: v for k, v in answers_for(participant).items() if k not in ("arousal_first", "arousal_touch_ms")}
    response = client.post(url(participant), data)
    page = response.content.decode()
    assert response.status_code == 400
    assert page.count("Please set the Inactive – Active slider.") == 1 and "This field is required" not in page
    assert "Displeased – Pleased slider" not in page


@pytest.mark.parametrize("overrides, message", [
    ({"attention": "0"}, b"Select a valid choice"),
    ({"emotion": "6"}, b"Select a valid choice"),
    ({"attention": "x"}, b"Select a valid choice"),
    ({"emotion": None}, b"expression was emotional"),
])
def test_bad_likert_submissions_are_refused(participant, overrides, message):
    """Likert answers outside 1-5, not numbers, or missing: refused, nothing stored."""
    client = Client()
    run_to(client, participant, "likert")
    refused(client, participant, message, **overrides)
    assert not Trial.objects.filter(participant=participant, answered_at__isnull=False, kind="rating").exists()


@pytest.mark.parametrize("overrides, message", [
    ({"animacy__dead_alive": "6"}, b"Select a valid choice"),
    ({"anthropomorphism__rigid_elegant": None}, b"Please answer Moving rigidly"),
])
def test_bad_godspeed_submissions_are_refused(participant, overrides, message):
    """A Godspeed item out of 1-5 or left out: refused, no item stored."""
    client = Client()
    run_to(client, participant, "godspeed")
    refused(client, participant, message, **overrides)
    assert not GodspeedAnswer.objects.exists()


@pytest.mark.parametrize("overrides, message", [
    ({"age": "5"}, b"greater than or equal to 18"),
    ({"age": "thirty"}, b"Enter a whole number"),
    ({"sex": "Q"}, b"Select a valid choice"),
    ({"robot_experience": "11"}, b"Select a valid choice"),
])
def test_bad_demographics_are_refused(participant, overrides, message):
    """Age, sex and experience are checked against their ranges and choices."""
    client = Client()
    run_to(client, participant, "demographics")
    refused(client, participant, message, **overrides)
    assert Participant.objects.get(pk=participant.pk).age is None


def test_consent_must_be_given(participant):
    """Without ticking the consent box the participant cannot go on."""
    refused(Client(), participant, b"tick the box", agree=None)


def test_a_step_from_the_future_or_garbage_stores_nothing(participant):
    """A form naming a later step, or no step at all, stores nothing and says so."""
    client = Client()
    for step in ("7", "x"):
        response = client.post(url(participant), {"step": step, "agree": "on"}, follow=True)
        assert b"was not stored" in response.content
    assert Participant.objects.get(pk=participant.pk).step == 0


def test_unknown_code_is_404(db):
    """A code that is no participant's gets 404 on every participant address."""
    client = Client()
    assert client.get("/p/doesnotexist/").status_code == 404
    assert client.post("/p/doesnotexist/play/", "{}", content_type="application/json").status_code == 404


def test_another_participants_trial_cannot_be_read_or_answered(study):
    """With B's code, A's trial (animation, plays, answers) is refused and nothing of A changes."""
    a, b = (start_participant(p) for p in create_participants(study, 2))
    client = Client()
    run_to(client, a, "rate")
    run_to(client, b, "rate")
    a.refresh_from_db()
    a_trial = answers_for(a)["trial"]
    assert client.get(f"/p/{b.code}/trial/{a_trial}/animation/0.json").status_code == 404
    start = client.post(f"/p/{b.code}/play/", json.dumps({"event": "start", "trial": a_trial, "index": 0}),
                        content_type="application/json")
    assert start.status_code == 404
    a_play = Play.objects.filter(participant=a).first()
    Play.objects.filter(pk=a_play.pk).update(ended_at=None)
    end = client.post(f"/p/{b.code}/play/", json.dumps({"event": "end", "play": a_play.pk, "completed": True}),
                      content_type="application/json")
    assert end.status_code == 404 and Play.objects.get(pk=a_play.pk).ended_at is None
    b.refresh_from_db()
    refused(client, b, b"belongs to a different trial", trial=str(a_trial))
    assert Trial.objects.get(pk=a_trial).rated_at is None


def test_animation_of_the_current_trial_is_served_without_its_provenance(participant):
    """The page gets the frames, but not the stimulus id or its conditions."""
    client = Client()
    run_to(client, participant, "rate")
    participant.refresh_from_db()
    trial = Trial.objects.get(pk=answers_for(participant)["trial"])
    data = client.get(f"/p/{participant.code}/trial/{trial.pk}/animation/0.json").json()
    assert data["id"] == "animation-1" and data["meta"] == {}
    assert trial.stimulus.animation not in json.dumps(data) and len(data["frames"]) == trial.stimulus.n_frames
    assert client.get(f"/p/{participant.code}/trial/{trial.pk}/animation/1.json").status_code == 404


def test_a_series_serves_each_of_its_animations_in_order_and_no_other(participant):
    """On a watch page, animation i is the series' i-th presentation, and a play of it records
    that stimulus; an index past either end of the series is 404."""
    client = Client()
    run_to(client, participant, "watch")
    participant.refresh_from_db()
    trial = trial_of(participant, participant.current_step)
    series = trial.stimuli()
    assert len(series) == trial.n_stimuli() > 1
    for i, stimulus in enumerate(series):
        data = client.get(f"/p/{participant.code}/trial/{trial.pk}/animation/{i}.json").json()
        assert data["id"] == f"animation-{i + 1}"
        assert data["frames"] == json.loads(Stimulus.objects.get(pk=stimulus.pk).animation_json)["frames"]
        start = client.post(f"/p/{participant.code}/play/", json.dumps({"event": "start", "trial": trial.pk, "index": i}),
                            content_type="application/json")
        assert Play.objects.get(pk=start.json()["play"]).stimulus_id == stimulus.pk
    assert client.get(f"/p/{participant.code}/trial/{trial.pk}/animation/{len(series)}.json").status_code == 404
    # Past the series: no such animation (404); a negative index is no index at all (400).
    for index, status in ((len(series), 404), (-1, 400)):
        start = client.post(f"/p/{participant.code}/play/", json.dumps({"event": "start", "trial": trial.pk, "index": index}),
                            content_type="application/json")
        assert start.status_code == status


def test_a_start_carries_the_end_of_the_series_previous_play(participant):
    """Between two animations of a series the page sends one request: the next start, with the
    previous play's end. Both are stored; an end that names no open play of the participant's
    (closed already, or another's) is answered ``"ended": false`` and changes nothing; a
    malformed one is refused and records nothing."""
    client = Client()
    run_to(client, participant, "watch")
    participant.refresh_from_db()
    trial = trial_of(participant, participant.current_step)

    def start(index, **extra):
        return client.post(f"/p/{participant.code}/play/", json.dumps({"event": "start", "trial": trial.pk, "index": index, **extra}),
                           content_type="application/json")

    first = start(0).json()["play"]
    second = start(1, ended={"play": first, "completed": True, "tab_hidden": True}).json()
    assert second["ended"] is True
    closed = Play.objects.get(pk=first)
    assert closed.completed and closed.tab_hidden and closed.ended_at is not None
    assert Play.objects.get(pk=second["play"]).ended_at is None and Play.objects.get(pk=second["play"]).index == 1
    again = start(1, ended={"play": first, "completed": False}).json()
    assert again["ended"] is False and Play.objects.get(pk=first).completed
    n = Play.objects.count()
    assert start(1, ended={"play": second["play"], "completed": "yes"}).status_code == 400
    assert start(1, ended=[second["play"]]).status_code == 400
    assert Play.objects.count() == n and Play.objects.get(pk=second["play"]).ended_at is None


@pytest.mark.parametrize("body, status", [
    ("not json", 400),
    ('{"event": "jump"}', 400),
    ('{"event": "start", "trial": "1", "index": 0}', 400),
    ('{"event": "robot", "trial": 1, "index": 0}', 400),
    ('{"event": "end", "play": 1, "completed": "yes"}', 400),
])
def test_bad_play_requests_are_refused(participant, body, status):
    """Play requests that are not JSON, name no known event, carry wrong types or ask a virtual
    study's server to drive a robot are refused with a message; nothing is recorded."""
    client = Client()
    run_to(client, participant, "rate")
    response = client.post(f"/p/{participant.code}/play/", body, content_type="application/json")
    assert response.status_code == status and response.json()["error"]
    assert not Play.objects.filter(participant=participant, phase="rating").exists()


def test_play_index_outside_the_trial_is_refused(participant):
    """A rating trial has one animation: index 1 does not exist."""
    client = Client()
    run_to(client, participant, "rate")
    participant.refresh_from_db()
    trial = answers_for(participant)["trial"]
    Play.objects.filter(participant=participant).delete()
    r = client.post(f"/p/{participant.code}/play/", json.dumps({"event": "start", "trial": trial, "index": 1}),
                    content_type="application/json")
    assert r.status_code == 404 and not Play.objects.filter(participant=participant).exists()
