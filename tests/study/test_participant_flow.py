"""A participant's way through the protocol over the real views: start, every step, resume,
double submits, completion."""
from __future__ import annotations

import re

import pytest
from django.test import Client

from study.models import GodspeedAnswer, Participant, Trial
from study.participant.plan import create_participants
from tests.study.helpers import answers_for, run_to, url

pytestmark = pytest.mark.django_db


def without_csrf(html: bytes) -> bytes:
    """The page without its CSRF tokens (masked afresh on every render) and its scripts' CSP nonces
    (fresh on every response)."""
    return re.sub(rb'(name="csrfmiddlewaretoken" value="|name="visibility-beacon-csrf" content="|nonce=")[^"]+', rb"\1", html)


def test_opening_a_link_does_not_start_it(study):
    """GET of a new link shows a Start button and changes nothing (link previews are harmless)."""
    participant = create_participants(study, 1)[0]
    response = Client().get(url(participant))
    assert response.status_code == 200 and b"Start" in response.content
    participant.refresh_from_db()
    assert participant.status == "new" and participant.plan == {} and not Trial.objects.exists()


def test_start_button_starts_and_shows_consent(study):
    """POST to start draws the plan and the page shows the consent step."""
    participant = create_participants(study, 1)[0]
    client = Client()
    response = client.post(f"/p/{participant.code}/start/", follow=True)
    assert b"Information and consent" in response.content
    participant.refresh_from_db()
    assert participant.status == "started" and participant.started_at is not None


def test_whole_flow_reaches_the_debrief_with_every_answer_stored(participant):
    """Answering every step ends on the debrief with the completion code; all answers are stored."""
    client = Client()
    run_to(client, participant, "debrief")
    participant.refresh_from_db()
    assert participant.status == "completed" and participant.completed_at is not None
    assert (participant.age, participant.sex, participant.robot_experience) == (30, "F", 4)
    page = client.get(url(participant)).content.decode()
    assert participant.completion_code in page
    rating = Trial.objects.filter(participant=participant, kind="rating")
    assert rating.count() == 10 and all(t.answered_at and t.rated_at and t.valence == 0.42 for t in rating)
    assert all(t.plays_rating == 1 and t.valence_touch_ms == 1500 and t.valence_first == 0.5 for t in rating)
    assert GodspeedAnswer.objects.filter(trial__participant=participant).count() == 4 * 11


def test_refresh_and_new_session_resume_at_the_current_step(participant):
    """A reload, or the link opened in another browser (closed tab), shows the same current step."""
    client = Client()
    run_to(client, participant, "rate", "B")
    first = client.get(url(participant)).content
    again = Client().get(url(participant)).content
    assert b"How does the robot feel?" in first and b"How does the robot feel?" in again
    participant.refresh_from_db()
    assert f'data-step="{participant.step}"'.encode() in again


def test_rating_page_starts_locked_so_a_resumed_trial_replays_first(participant):
    """The rating view is served with its sliders locked and submit disabled (they unlock only after
    a play in this page), and the server refuses a rating without a completed play."""
    client = Client()
    run_to(client, participant, "rate")
    page = client.get(url(participant)).content.decode()
    assert 'class="sliders locked"' in page and 'id="submit-button" disabled' in page
    participant.refresh_from_db()
    data = answers_for(participant)
    Trial.objects.get(pk=data["trial"]).plays.all().delete()
    response = client.post(url(participant), data)
    assert response.status_code == 400 and b"play the animation to its end" in response.content
    assert Trial.objects.get(pk=data["trial"]).rated_at is None


def test_double_submit_stores_one_answer_and_shows_the_same_next_page(participant):
    """The same Godspeed form posted twice stores one set of answers; both land on the same page."""
    client = Client()
    run_to(client, participant, "godspeed")
    data = answers_for(participant)
    first = client.post(url(participant), data, follow=True)
    second = client.post(url(participant), data, follow=True)
    assert GodspeedAnswer.objects.filter(trial__participant=participant).count() == 11
    assert without_csrf(first.content) == without_csrf(second.content)
    assert b'data-kind="watch"' in first.content


def test_a_double_submit_that_races_past_validation_stores_once(participant, monkeypatch):
    """Two posts of one Godspeed form validated side by side: the one that takes the lock second
    finds the step already answered, stores nothing and lands on the same next page."""
    from study.participant import views as participant_views

    client = Client()
    run_to(client, participant, "godspeed")
    data = answers_for(participant)
    real = participant_views.trial_of
    raced = []

    def first_post_lands_meanwhile(p, step):
        if not raced:  # this post has read the step; the other is stored before this one locks
            raced.append(True)
            assert Client().post(url(participant), data).status_code == 302
        return real(p, step)

    monkeypatch.setattr(participant_views, "trial_of", first_post_lands_meanwhile)
    response = client.post(url(participant), data)
    assert raced and response.status_code == 302
    assert GodspeedAnswer.objects.filter(trial__participant=participant).count() == 11
    participant.refresh_from_db()
    assert participant.step == data["step"] + 1


def test_a_submit_keeps_an_exclusion_made_while_it_was_validated(participant, monkeypatch):
    """An experimenter's exclusion stored while a submit is being validated survives the submit,
    which writes only its own fields, and the answer is stored."""
    from study.participant import views as participant_views

    client = Client()
    run_to(client, participant, "likert")
    data = answers_for(participant)
    real = participant_views.trial_of

    def excluded_meanwhile(p, step):
        Participant.objects.filter(pk=p.pk).update(excluded=True, exclusion_reason="left the room")
        return real(p, step)

    monkeypatch.setattr(participant_views, "trial_of", excluded_meanwhile)
    assert client.post(url(participant), data).status_code == 302
    participant.refresh_from_db()
    assert participant.excluded and participant.exclusion_reason == "left the room"
    assert participant.step == data["step"] + 1 and Trial.objects.get(pk=data["trial"]).attention is not None


def test_page_loads_close_together_write_last_seen_once(participant):
    """A page load within SEEN_RESOLUTION of the last one heard leaves last_seen_at alone (no
    write); a later one moves it."""
    from datetime import timedelta

    from django.utils import timezone

    from study.participant.views import SEEN_RESOLUTION

    client = Client()
    recent = timezone.now() - SEEN_RESOLUTION / 2
    Participant.objects.filter(pk=participant.pk).update(last_seen_at=recent)
    assert client.get(url(participant)).status_code == 200
    assert Participant.objects.get(pk=participant.pk).last_seen_at == recent
    old = timezone.now() - SEEN_RESOLUTION - timedelta(seconds=1)
    Participant.objects.filter(pk=participant.pk).update(last_seen_at=old)
    assert client.get(url(participant)).status_code == 200
    assert Participant.objects.get(pk=participant.pk).last_seen_at > recent


def test_answers_are_final(participant):
    """Posting a different answer for a step already answered changes nothing."""
    client = Client()
    run_to(client, participant, "likert")
    participant.refresh_from_db()
    data = answers_for(participant, attention=5)
    assert client.post(url(participant), data).status_code == 302
    client.post(url(participant), {**data, "attention": 1})
    assert Trial.objects.get(pk=data["trial"]).attention == 5


def test_watch_step_needs_every_animation_played(participant):
    """Continuing from a Godspeed trial's animations before all have played is refused."""
    client = Client()
    run_to(client, participant, "watch")
    participant.refresh_from_db()
    trial = Trial.objects.get(participant=participant, part="A", position=1)
    response = client.post(url(participant), {"step": participant.step, "trial": trial.pk})
    assert response.status_code == 400 and b"watch all the animations" in response.content
    participant.refresh_from_db()
    assert participant.current_step["kind"] == "watch"


def test_trial_shown_at_is_set_once(participant):
    """A rating trial's shown time is the first time it was shown, not a later reload."""
    client = Client()
    run_to(client, participant, "rate")
    client.get(url(participant))
    trial = Trial.objects.filter(participant=participant, kind="rating").order_by("id").first()
    shown = Trial.objects.get(pk=trial.pk).shown_at
    client.get(url(participant))
    assert shown is not None and Trial.objects.get(pk=trial.pk).shown_at == shown


def test_completed_participant_only_sees_the_debrief(participant):
    """After the end, old forms store nothing and the page stays the debrief."""
    client = Client()
    run_to(client, participant, "debrief")
    participant.refresh_from_db()
    response = client.post(url(participant), {"step": 0, "agree": "on"}, follow=True)
    assert b"Thank you" in response.content
    assert Participant.objects.get(pk=participant.pk).step == participant.step


def test_start_without_stimuli_says_the_study_is_not_open(db):
    """Pressing Start in a study whose stimuli are not imported shows a page saying so (503) and
    leaves the link unused."""
    from tests.study.factories import create_study

    participant = create_participants(create_study(name="empty"), 1)[0]
    response = Client().post(f"/p/{participant.code}/start/")
    assert response.status_code == 503 and b"not open yet" in response.content
    participant.refresh_from_db()
    assert participant.status == "new"


def test_heartbeat_reports_the_step_and_marks_the_participant_seen(participant):
    """The page's heartbeat updates last_seen_at and answers the current step."""
    Participant.objects.filter(pk=participant.pk).update(last_seen_at=None)
    response = Client().post(f"/p/{participant.code}/heartbeat/")
    assert response.json() == {"step": 0, "status": "started"}
    assert Participant.objects.get(pk=participant.pk).last_seen_at is not None


@pytest.mark.parametrize("kind", ["godspeed", "likert"])
def test_radios_are_written_as_django_renders_them(participant, kind):
    """The Godspeed and Likert pages write each radio out by hand (for speed); every one is the
    markup Django's own widget renders for that choice, unanswered and after a refused answer."""
    from study.participant.steps import HANDLERS

    client = Client()
    run_to(client, participant, kind)
    participant.refresh_from_db()
    form_class = HANDLERS[kind].form
    for response, form in (
        (client.get(url(participant)), form_class()),
        (client.post(url(participant), {"step": participant.step, **{n: "2" for n in list(form_class().fields)[3:]}}),
         form_class({"step": participant.step, **{n: "2" for n in list(form_class().fields)[3:]}})),
    ):
        page = response.content.decode()
        radios = [str(radio.tag()) for field in form if getattr(field.field.widget, "input_type", "") == "radio"
                  for radio in field]
        assert len(radios) >= 10
        assert re.findall(r'<input type="radio"[^>]*>', page) == radios


def progress_on(page: str) -> tuple[str, int, int]:
    """(label, value, max) of a page's progress line and bar."""
    label = re.search(r'data-testid="progress">([^<]*)<', page)
    bar = re.search(r'<progress class="progress-bar"[^>]*value="(\d+)" max="(\d+)"', page)
    assert label and bar, page[:3000]
    return label.group(1), int(bar.group(1)), int(bar.group(2))


def test_every_page_shows_its_progress_counted_from_one(participant):
    """Every step's page, consent to debrief, carries the progress bar at (step + 1) of the plan's
    steps and a line in the protocol's words: "Part B, trial 4 of 9"; the debrief's bar is full."""
    client = Client()
    participant.refresh_from_db()
    total = len(participant.steps)
    seen = {}
    for _ in range(total):
        participant.refresh_from_db()
        step = participant.current_step
        label, value, maximum = progress_on(client.get(url(participant)).content.decode())
        assert (value, maximum) == (participant.step + 1, total)
        seen[(step["kind"], step.get("part"), step.get("position"))] = label
        if step["kind"] == "debrief":
            break
        assert client.post(url(participant), answers_for(participant)).status_code == 302
    assert value == maximum  # the debrief: finished
    n_b = 9  # SMALL: one trial per cell
    assert seen[("consent", None, None)] == "Information and consent"
    assert seen[("demographics", None, None)] == "About you"
    assert seen[("intro", "A", None)] == "Part A" and seen[("intro", "practice", None)] == "Part B: practice"
    assert seen[("watch", "A", 2)] == "Part A, series 2 of 2" and seen[("godspeed", "C", 1)] == "Part C, series 1 of 2"
    assert seen[("rate", "practice", 1)] == "Part B: practice, trial 1 of 1"
    assert seen[("rate", "B", 4)] == seen[("likert", "B", 4)] == f"Part B, trial 4 of {n_b}"
    assert seen[("debrief", None, None)] == "Finished"
    assert len(seen) == total


def test_participant_pages_use_the_sliders_words(participant):
    """The practice intro and the debrief name valence and arousal with the sliders' own words
    (study.protocol.SLIDERS), not other words for them."""
    from study import protocol

    client = Client()
    run_to(client, participant, "intro", "practice")
    intro = client.get(url(participant)).content.decode()
    run_to(client, participant, "debrief")
    debrief = client.get(url(participant)).content.decode()
    for name, left, right in protocol.SLIDERS:
        assert f"{left} – {right}" in intro
    assert "valence (Displeased – Pleased)" in debrief and "arousal (Inactive – Active)" in debrief
    assert "unpleasant" not in debrief and "calm to excited" not in debrief


def test_watch_and_rating_pages_carry_their_first_animation_anonymised(participant):
    """A watch or rating page with the virtual Pepper carries its first animation as the animation
    address serves it (the same bytes: anonymised, no stimulus id), so its Play needs no request;
    a Likert page (its robot collapsed) carries none."""
    import json
    import re

    client = Client()
    for kind in ("watch", "rate", "likert"):
        run_to(client, participant, kind)
        page = client.get(url(participant)).content.decode()
        found = re.search(r'<script type="application/json" id="first-animation">(.*?)</script>', page, re.S)
        if kind == "likert":
            assert found is None
            continue
        trial = re.search(r'data-trial="(\d+)"', page).group(1)
        served = client.get(f"{url(participant)}trial/{trial}/animation/0.json").content.decode()
        assert found and json.loads(found.group(1)) == json.loads(served)
        assert json.loads(found.group(1))["id"] == "animation-1" and "Designed_" not in page and "gen_" not in page


def test_a_lab_robot_page_carries_no_animation(stimuli):
    """With a lab robot the page plays nothing itself: no animation in it."""
    from study.participant.plan import start_participant
    from tests.study.conftest import SMALL
    from tests.study.factories import create_study

    lab = start_participant(create_participants(create_study(name="lab", counts=SMALL, robot_address="tcp://127.0.0.1:9559"), 1)[0])
    client = Client()
    run_to(client, lab, "rate")
    assert b'id="first-animation"' not in client.get(url(lab)).content
