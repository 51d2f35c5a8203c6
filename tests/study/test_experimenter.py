"""The experimenter pages: create a study, participant links in bulk, the live dashboard,
participant detail with flags, exclusion with a reason."""
from __future__ import annotations

from datetime import timedelta

import pytest
from django.utils import timezone

from study.models import Participant, Play, Study, Trial
from study.participant.plan import create_participants, start_participant
from tests.study.experimenter_helpers import answered_participant, login_client
from tests.study.factories import create_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def stimuli():
    return create_stimuli(n_frames=50, n_designed=18, longitudes=range(2))


STUDY_FORM = {"name": "s1", "robot_address": "virtual", "seed": "1", "godspeed_animations": "9",
              "practice_trials": "3", "trials_per_cell": "2", "consent_text": "ok"}


def test_create_a_study_with_robot_seed_counts_and_consent(stimuli):
    """The form creates a study owned by the logged-in experimenter with its robot, seed, counts
    (one field each; only those that differ from the paper's are stored) and consent text, then
    shows its dashboard."""
    client = login_client("alice")
    form = client.get("/experimenter/new/").content.decode()
    assert 'name="trials_per_cell"' in form and 'value="2"' in form and 'name="counts"' not in form
    response = client.post("/experimenter/new/", {
        **STUDY_FORM, "name": "lab-2026", "robot_address": "tcp://127.0.0.1:9559", "seed": "42",
        "trials_per_cell": "1", "consent_text": "You agree to watch a robot.",
    })
    assert response.status_code == 302 and response["Location"] == "/experimenter/lab-2026/"
    study = Study.objects.get(name="lab-2026")
    assert study.owner.username == "alice"
    assert (study.robot_address, study.seed, study.counts) == ("tcp://127.0.0.1:9559", 42, {"trials_per_cell": 1})
    assert study.consent_text == "You agree to watch a robot."
    assert study.protocol.rating_trials == 9
    assert client.get(response["Location"]).status_code == 200


@pytest.mark.parametrize("field, value, message", [
    ("robot_address", "ssh://pepper", "is not a robot address"),
    ("practice_trials", "0", "greater than or equal to 1"),
    ("trials_per_cell", "two", "Enter a whole number"),
    ("name", "has spaces", "becomes the study"),
    # The library of the fixture: 18 designed, 6 generated per cell (54).
    ("trials_per_cell", "100", "100 is too many for the stored library: at most 5 (Part B draws"),
    ("godspeed_animations", "100", "100 is too many for the stored library: at most 9 (Parts A and C"),
    ("practice_trials", "100", "100 is too many for the stored library: at most 43 (the practice"),
    ("practice_trials", "100000", "less than or equal to 100"),
    ("godspeed_animations", "10", "(18 in the library)"),
    # Each possible alone, not together: 9 x 5 + 3 + 2 x 9 = 66 generated needed, 54 stored.
    ("trials_per_cell", "5", "Together these counts need 66 distinct generated animations"),
])
def test_bad_study_form_is_refused_with_a_message(stimuli, field, value, message):
    """A bad robot address, a count that is not a whole number >= 1 or that the stored library
    cannot satisfy (the message names the limit), or a bad name: nothing is stored and the page
    says what was wrong."""
    client = login_client("alice")
    response = client.post("/experimenter/new/", {**STUDY_FORM, field: value})
    assert response.status_code == 400
    assert message in response.content.decode()
    assert not Study.objects.exists()


def test_counts_posted_as_json_are_refused(stimuli):
    """The old JSON counts (``counts={"trials_per_cell": 100000}``) without the count fields store
    nothing and name the missing fields."""
    data = {k: v for k, v in STUDY_FORM.items() if k not in ("godspeed_animations", "practice_trials", "trials_per_cell")}
    response = login_client("alice").post("/experimenter/new/", {**data, "counts": '{"trials_per_cell": 100000}'})
    assert response.status_code == 400 and response.content.decode().count("This field is required.") == 3
    assert not Study.objects.exists()


def test_study_form_without_a_library_says_to_import_it():
    """With no stimuli stored, no study can run: the form says to import them, marks each count
    (none possible) and stores nothing."""
    response = login_client("alice").post("/experimenter/new/", STUDY_FORM)
    page = response.content.decode()
    assert response.status_code == 400 and "No stimuli are stored yet" in page and "quickstart --no-serve" in page
    assert page.count("none possible") == 3
    assert not Study.objects.exists()


def test_start_refused_by_the_library_is_logged_and_shown_on_the_dashboard(stimuli, caplog):
    """A study whose counts the library cannot satisfy (e.g. after stimuli were removed) answers
    Start with the "not open yet" page, logs why, and the dashboard names the shortfall."""
    study = create_study(counts={"trials_per_cell": 7})  # more than the 6 per cell stored
    p = create_participants(study, 1)[0]
    response = login_client("x").post(f"/p/{p.code}/start/")
    assert response.status_code == 503 and b"not open yet" in response.content
    assert "cannot start" in caplog.text and "Part B needs 7 per cell" in caplog.text
    client = login_client("experimenter")
    assert "Part B needs 7 per cell" in client.get(f"/experimenter/{study.name}/dashboard.json").json()["cannot_start"]
    assert "Part B needs 7 per cell" in client.get(f"/experimenter/{study.name}/").content.decode()
    assert Participant.objects.get(pk=p.pk).status == "new"


def test_participant_links_in_bulk_with_completion_codes():
    """Creating 25 links gives 25 distinct unguessable codes, each with a completion code, listed
    to print, to paste (one link a line) and as CSV."""
    create_study("s1", owner_name="alice")
    client = login_client("alice")
    response = client.post("/experimenter/s1/participants/", {"number": "25"})
    assert response.status_code == 302 and response["Location"] == "/experimenter/s1/links/"
    participants = list(Participant.objects.filter(study__name="s1"))
    assert len(participants) == 25 and len({p.code for p in participants}) == 25
    assert all(len(p.code) >= 20 and len(p.completion_code) >= 8 for p in participants)
    page = client.get("/experimenter/s1/links/").content.decode()
    for p in participants:
        assert f"http://testserver/p/{p.code}/" in page and p.completion_code in page
    csv_text = client.get("/experimenter/s1/links/?format=csv").content.decode()
    lines = csv_text.strip().splitlines()
    assert lines[0] == "participant,link,completion_code" and len(lines) == 26
    assert client.post("/experimenter/s1/participants/", {"number": "0"}).status_code == 400
    assert client.post("/experimenter/s1/participants/", {"number": "5000"}).status_code == 400
    assert Participant.objects.count() == 25


def test_dashboard_hears_a_page_by_its_play_reports(stimuli):
    """The page skips its heartbeat after a play report, so the dashboard counts the latest play
    start or end as the page being there: not away, the heartbeat age from the play."""
    study = create_study("s1", owner_name="alice")
    started = start_participant(create_participants(study, 1)[0])
    Participant.objects.filter(pk=started.pk).update(last_seen_at=timezone.now() - timedelta(seconds=600))
    client = login_client("alice")

    def row():
        return client.get("/experimenter/s1/dashboard.json").json()["participants"][0]

    assert row()["away"] and row()["heartbeat_age_s"] >= 600
    trial = Trial.objects.filter(participant=started, kind="rating").first()
    Play.objects.create(participant=started, trial=trial, stimulus=trial.stimulus, phase="rating", index=0,
                        robot="virtual", started_at=timezone.now() - timedelta(seconds=30),
                        ended_at=timezone.now() - timedelta(seconds=5), completed=True)
    assert not row()["away"] and 4 <= row()["heartbeat_age_s"] < 60
    detail = client.get(f"/experimenter/s1/participant/{started.code}/")
    assert detail.status_code == 200 and not detail.context["row"]["away"]


def test_dashboard_json_shows_position_plays_time_and_heartbeat(stimuli):
    """The dashboard poll lists every participant with status, part and trial, plays, active time,
    heartbeat age and flags, and counts them."""
    study = create_study("s1", owner_name="alice")
    fresh = create_participants(study, 1)[0]
    started = start_participant(create_participants(study, 1)[0])
    started.step = next(i for i, s in enumerate(started.steps) if s["kind"] == "rate" and s["part"] == "B" and s["position"] == 4)
    started.save()
    done = answered_participant(study, straightline=True)
    data = login_client("alice").get("/experimenter/s1/dashboard.json").json()
    rows = {r["participant"]: r for r in data["participants"]}
    assert rows[fresh.code]["status"] == "new" and rows[fresh.code]["position"]["kind"] == "not started"
    pos = rows[started.code]["position"]
    assert (pos["kind"], pos["part"], pos["trial"]) == ("rate", "B", 4)
    assert rows[started.code]["heartbeat_age_s"] is not None and rows[started.code]["active_minutes"] >= 0
    assert rows[done.code]["status"] == "completed" and rows[done.code]["plays"] == 18 + 3 + 4 * 9
    assert rows[done.code]["active_minutes"] > 0
    assert [f["code"] for f in rows[done.code]["flags"]] == ["straightlined"]
    assert data["counts"] == {"new": 1, "started": 1, "completed": 1, "excluded": 0, "flagged": 1, "bots": 0, "previews": 0}
    assert data["robot"]["address"] == "virtual"


def test_dashboard_page_renders_for_its_owner(stimuli):
    """The dashboard page embeds the same data it polls and polls the JSON URL."""
    study = create_study("s1", owner_name="alice")
    answered_participant(study)
    page = login_client("alice").get("/experimenter/s1/").content.decode()
    assert 'id="dashboard-data"' in page and "/experimenter/s1/dashboard.json" in page


def test_exclusion_needs_a_reason_and_reaches_the_participant(stimuli):
    """Excluding without a reason is refused; with one it is stored; including again clears it."""
    study = create_study("s1", owner_name="alice")
    p = answered_participant(study, rate_after_s=0.2)
    client = login_client("alice")
    url = f"/experimenter/s1/participant/{p.code}/"
    page = client.get(url).content.decode()
    assert "rated before the animation could have ended" in page
    response = client.post(url, {"excluded": "on", "exclusion_reason": "  "})
    assert response.status_code == 400 and "give the reason" in response.content.decode()
    assert not Participant.objects.get(pk=p.pk).excluded
    assert client.post(url, {"excluded": "on", "exclusion_reason": "rated too fast"}).status_code == 302
    p.refresh_from_db()
    assert p.excluded and p.exclusion_reason == "rated too fast"
    data = client.get("/experimenter/s1/dashboard.json").json()
    assert data["participants"][0]["excluded"] and data["counts"]["excluded"] == 1
    client.post(url, {"exclusion_reason": "whatever"})
    p.refresh_from_db()
    assert not p.excluded and p.exclusion_reason == ""


def test_study_list_shows_only_own_studies():
    """The list of studies holds the experimenter's own studies and none of another's."""
    create_study("mine", owner_name="alice")
    create_study("theirs", owner_name="bob")
    page = login_client("alice").get("/experimenter/").content.decode()
    assert "mine" in page and "theirs" not in page


def test_create_experimenter_command_makes_an_account_that_can_log_in(settings, monkeypatch):
    """`create_experimenter NAME` prints a password that logs in; a taken name or a weak password
    is refused with a message naming the problem."""
    import io

    from django.core.management import CommandError, call_command
    from django.test import Client

    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]  # fast; same flow
    out = io.StringIO()
    call_command("create_experimenter", "carol", stdout=out)
    password = out.getvalue().split("password: ")[1].split(";")[0]
    assert Client().post("/experimenter/login/", {"username": "carol", "password": password}).status_code == 302
    with pytest.raises(CommandError, match="exists already"):
        call_command("create_experimenter", "carol")
    monkeypatch.setenv("WEAK_PW", "123")
    with pytest.raises(CommandError, match="too short"):
        call_command("create_experimenter", "dave", password_env="WEAK_PW")
