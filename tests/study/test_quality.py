"""Data-quality flags per participant (study.experimenter.quality) and the visibility beacon that feeds one."""
from __future__ import annotations

from datetime import timedelta

import pytest
from django.test import Client
from django.utils import timezone

from study.experimenter import quality
from study.models import Play
from study.participant.plan import create_participants, start_participant
from tests.study.experimenter_helpers import answered_participant
from tests.study.factories import create_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def study():
    create_stimuli(n_frames=50, n_designed=18, longitudes=range(2))  # 2 s at 25 fps; the fewest a plan needs
    return create_study()


def codes(flags):
    return {f.code for f in flags}


def test_careful_participant_has_no_flags(study):
    """A participant who watched every animation to its end, varied their answers and moved the
    sliders after touching them gets no flag."""
    assert quality.participant_flags(answered_participant(study)) == []


def test_rating_before_the_animation_could_end_is_flagged(study):
    """Submitting the sliders 0.5 s after the first play of a 2 s animation started flags every
    such Part B trial, and names them."""
    p = answered_participant(study, rate_after_s=0.5)
    (flag,) = [f for f in quality.participant_flags(p) if f.code == "rated_early"]
    assert flag.count == 18
    assert "Part B trials 1, 2" in flag.detail


def test_rating_never_played_is_flagged():
    """A rating with no play of its animation at all could not have followed its end."""
    now = timezone.now()
    assert quality.rated_before_end(now, None, 2.0)
    assert quality.rated_before_end(now, now - timedelta(seconds=1.0), 2.0)
    assert not quality.rated_before_end(now, now - timedelta(seconds=2.0), 2.0)


def test_godspeed_all_in_one_column_is_flagged(study):
    """Every Godspeed item answered 3 flags each of the four questionnaires (A and C, both sets)."""
    p = answered_participant(study, straightline=True)
    (flag,) = [f for f in quality.participant_flags(p) if f.code == "straightlined"]
    assert flag.count == 4
    assert "A/designed: all 3" in flag.detail


def test_varied_godspeed_is_not_straightlined():
    """One differing item is enough not to be straight-lined; a single item is never flagged."""
    assert quality.straightlined([4] * 11)
    assert not quality.straightlined([4] * 10 + [5])
    assert not quality.straightlined([4])


def test_one_click_per_slider_is_no_flag(study):
    """A participant who does what the page says ("Click on each line where it fits": one click
    per slider, every slider left at its first value) in all 18 Part B trials gets no flag, and the
    dashboard counts them as unflagged; the count of such trials is described beside the flags."""
    p = answered_participant(study, first_touch=True)
    assert quality.participant_flags(p) == []
    assert quality.one_click_trials(p) == (18, 18)
    assert quality.one_click_trials(answered_participant(study)) == (0, 18)
    from study.experimenter.dashboard import study_dashboard
    from tests.study.experimenter_helpers import login_client
    assert study_dashboard(study)["counts"]["flagged"] == 0
    page = login_client("experimenter").get(f"/experimenter/{study.name}/participant/{p.code}/").content.decode()
    assert "one click per slider (the instructed way, not a flag): 18 of 18 Part B trials" in page


def test_the_instruction_the_flags_and_the_codebook_agree(study):
    """The rating page instructs a click on each line; no flag code punishes that, and the
    codebook's first-value columns say that a final value equal to the first is the intended answer."""
    from study.export.archive import COLUMNS
    from study.participant.plan import create_participants
    from tests.study.helpers import run_to

    p = start_participant(create_participants(study, 1)[0])
    client = Client()
    run_to(client, p, "rate")
    page = client.get(f"/p/{p.code}/").content.decode()
    assert "Click on each line where it fits" in page
    assert "first_touch" not in {f.code for f in quality.participant_flags(answered_participant(study, first_touch=True))}
    for name in ("valence", "arousal", "dominance"):
        meaning = COLUMNS["ratings.csv"][f"{name}_first"][2]
        assert "clicked once" in meaning and "not a data-quality sign" in meaning


def test_tab_hidden_during_a_play_is_flagged(study):
    """A play with the tab hidden flags the participant, naming the trial."""
    p = answered_participant(study, hidden_play=True)
    (flag,) = [f for f in quality.participant_flags(p) if f.code == "tab_hidden"]
    assert flag.count == 1 and flag.detail == "B #1"


def test_study_flags_match_participant_flags(study):
    """The dashboard's whole-study computation gives each participant the same flags as one by one."""
    ps = [answered_participant(study), answered_participant(study, straightline=True, hidden_play=True),
          answered_participant(study, rate_after_s=0.1, first_touch=True)]
    by_id = quality.study_flags(study)
    for p in ps:
        assert by_id[p.id] == quality.participant_flags(p)
    assert [codes(by_id[p.id]) for p in ps] == [set(), {"straightlined", "tab_hidden"}, {"rated_early"}]


def test_visibility_beacon_marks_the_running_play(study):
    """The page's 'hidden' beacon marks the participant's running play tab_hidden, not finished
    plays nor another participant's; a bad state is refused; it needs the CSRF token."""
    p = start_participant(create_participants(study, 1)[0])
    other = start_participant(create_participants(study, 1)[0])
    now = timezone.now()
    trial = p.trials.filter(part="B").first()
    done = Play.objects.create(participant=p, trial=trial, stimulus=trial.stimulus, phase="rating", robot="virtual",
                               started_at=now - timedelta(seconds=10), ended_at=now - timedelta(seconds=8), completed=True)
    running = Play.objects.create(participant=p, trial=trial, stimulus=trial.stimulus, phase="rating",
                                  robot="virtual", started_at=now)
    o_trial = other.trials.filter(part="B").first()
    theirs = Play.objects.create(participant=other, trial=o_trial, stimulus=o_trial.stimulus, phase="rating",
                                 robot="virtual", started_at=now)
    client = Client(enforce_csrf_checks=True)
    url = f"/p/{p.code}/visibility/"
    assert client.post(url, {"state": "hidden"}).status_code == 403  # no CSRF token
    client.get("/experimenter/login/")  # any page with a form sets the CSRF cookie
    token = client.cookies["csrftoken"].value
    assert client.post(url, {"state": "sideways", "csrfmiddlewaretoken": token}).status_code == 400
    assert client.post(url, {"state": "hidden", "csrfmiddlewaretoken": token}).status_code == 204
    assert Play.objects.get(pk=running.pk).tab_hidden
    assert not Play.objects.get(pk=done.pk).tab_hidden
    assert not Play.objects.get(pk=theirs.pk).tab_hidden
    assert client.post("/p/nosuchcode/visibility/", {"state": "hidden", "csrfmiddlewaretoken": token}).status_code == 404


def test_the_flags_are_in_the_export_and_its_codebook(study, tmp_path):
    """participants.csv lists each participant's flag codes (empty when none); flags.csv has a
    participant row per flag with its count and detail and a trial row per trial it concerns
    (here: Part B trial 1 for the hidden tab, both questionnaires of each Godspeed part for the
    straightlining); the codebook describes every new column and each flag code; the format's
    columns are unchanged."""
    import csv
    import io
    import zipfile

    from study.export import archive
    from study.export.responses import HEADERS

    careful = answered_participant(study)
    flagged = answered_participant(study, hidden_play=True, straightline=True)
    buffer = io.BytesIO()
    archive.write_study_zip(study, buffer)
    zf = zipfile.ZipFile(buffer)
    people = {r["participant"]: r for r in csv.DictReader(io.StringIO(zf.read("participants.csv").decode()))}
    assert people[careful.code]["flags"] == "" and people[flagged.code]["flags"] == "straightlined;tab_hidden"
    rows = list(csv.DictReader(io.StringIO(zf.read("flags.csv").decode())))
    assert {r["participant"] for r in rows} == {flagged.code}
    mine = [(r["flag"], r["scope"], r["part"], r["set"], r["trial"]) for r in rows]
    assert ("tab_hidden", "participant", "", "", "") in mine and ("tab_hidden", "trial", "B", "", "1") in mine
    straight = sorted(m[2:] for m in mine if m[0] == "straightlined" and m[1] == "trial")
    series = sorted((t.part, t.set, str(t.position)) for t in flagged.trials.filter(kind="godspeed"))
    assert straight == series and len(series) == 4
    count = next(r for r in rows if r["flag"] == "straightlined" and r["scope"] == "participant")
    assert count["count"] == "4" and "all 3" in count["detail"]
    codebook = list(csv.DictReader(io.StringIO(zf.read("codebook.csv").decode())))
    described = {(r["file"], r["column"]): r for r in codebook}
    for column in HEADERS["flags.csv"]:
        assert ("flags.csv", column) in described
    assert ("participants.csv", "flags") in described and ("participants.csv", "active_minutes") in described
    for code in quality.CODES:
        assert code in described[("flags.csv", "flag")]["coding"]
    # The format's own columns keep their names and order (additions sit between them and protocol_version).
    header = next(csv.reader(io.StringIO(zf.read("participants.csv").decode())))
    assert header[:7] == ["participant", "sex", "age", "robot_experience", "started_at", "completed_at", "completed"]
    assert header[-1] == "protocol_version"
