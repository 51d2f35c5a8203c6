"""Online studies (issue 16): the open link with each platform preset, resume by id, the cap,
abandonment, the completion redirect, the device check, external ids as personal data, and
attention checks."""
from __future__ import annotations

import threading
from datetime import timedelta

import pytest
from django.db import connection
from django.test import Client
from django.utils import timezone

from study import protocol
from study.models import ExternalId, OpenLinkSlots, Participant, Trial
from study.online import recruitment
from study.participant.plan import rebuild_plan, start_participant
from tests.study.helpers import advance, run_to, url

pytestmark = pytest.mark.django_db

BROWSER = "Mozilla/5.0 (X11; Linux x86_64) AppleWebKit/537.36 (KHTML, like Gecko) Chrome/131.0 Safari/537.36"
PASSING = {"checked": "1", "webgl2": "true", "module_worker": "true", "width": "1280", "height": "800"}
PID = "5f1e2d3c4b5a697887766554"


@pytest.fixture(autouse=True)
def fresh_limits():
    """Each test counts guesses from zero and leaves none behind (the test cache is per process)."""
    from django.core.cache import cache

    cache.clear()
    yield
    cache.clear()


def client() -> Client:
    return Client(HTTP_USER_AGENT=BROWSER)


def join_url(study, **params) -> str:
    from urllib.parse import urlencode
    return f"/s/{study.name}/join/?{urlencode(params)}"


def arrive(c: Client, study, device=PASSING, **params):
    """What the browser does: open the link (device check page), post the check's result."""
    page = c.get(join_url(study, **params))
    if page.status_code != 200:
        return page
    return c.post(join_url(study, **params), device)


@pytest.fixture
def open_study(study):
    study.open_link, study.participant_cap = True, 5
    study.save()
    return study


def code_of(response) -> str:
    assert response.status_code == 302, response.content.decode()[:500]
    return response["Location"].split("/")[2]


@pytest.mark.parametrize("preset,params", [
    ("prolific", {"PROLIFIC_PID": PID, "STUDY_ID": "64a0aa", "SESSION_ID": "sess01"}),
    ("sona", {"id": "48213"}),
    ("mturk", {"workerId": "A1B2C3D4E5F6G7", "assignmentId": "3XYZASSIGN"}),
])
def test_the_open_link_gives_each_preset_a_participant(open_study, preset, params):
    """With each platform preset, an arrival that passes the device check gets a new participant
    (a fresh code, not started), its id stored apart with the preset's other parameters, and is
    sent to its participant page."""
    open_study.id_parameters = list(protocol.RECRUITMENT_PRESETS[preset])
    open_study.save()
    c = client()
    page = c.get(join_url(open_study, **params))
    assert page.status_code == 200 and b'id="device-check"' in page.content
    assert not Participant.objects.exists()  # nothing before the check passes
    code = code_of(c.post(join_url(open_study, **params), PASSING))
    p = Participant.objects.get(code=code)
    assert p.status == Participant.Status.NEW and p.study == open_study
    first = protocol.RECRUITMENT_PRESETS[preset][0]
    ext = ExternalId.objects.get(participant=p)
    assert (ext.parameter, ext.external_id) == (first, params[first])
    assert ext.parameters == {k: v for k, v in params.items() if k != first}
    assert c.get(f"/p/{code}/").status_code == 200


def test_the_same_id_resumes_the_same_participant(open_study):
    """The same id coming back (later, after Start) in the browser that arrived with it, or with
    the same SESSION_ID from another browser, resumes its participant: no second participant, no
    second plan, no second slot."""
    c = client()
    code = code_of(arrive(c, open_study, PROLIFIC_PID=PID, SESSION_ID="sess01"))
    c.post(f"/p/{code}/start/")
    plan = Participant.objects.get(code=code).plan
    assert code_of(c.get(join_url(open_study, PROLIFIC_PID=PID))) == code
    assert code_of(client().get(join_url(open_study, PROLIFIC_PID=PID, SESSION_ID="sess01"))) == code
    assert code_of(arrive(client(), open_study, PROLIFIC_PID=PID, SESSION_ID="sess01")) == code
    assert Participant.objects.count() == 1 and Participant.objects.get(code=code).plan == plan
    assert OpenLinkSlots.objects.get(study=open_study).taken == 1


@pytest.mark.parametrize("params,named", [
    ({}, "PROLIFIC_PID"),
    ({"PROLIFIC_PID": "not-an-id"}, "PROLIFIC_PID"),
    ({"PROLIFIC_PID": "5f1e2d3c4b5a69788776655"}, "PROLIFIC_PID"),  # 23 digits
    ({"PROLIFIC_PID": PID, "SESSION_ID": "x y<script>"}, "SESSION_ID"),
])
def test_a_missing_or_malformed_id_gets_a_clear_page_not_a_participant(open_study, params, named):
    """A link without the id, or with an id (or another parameter) that is not what the platform
    sends, gets a 400 page naming the parameter; no participant is made, on GET or on POST."""
    c = client()
    for response in (c.get(join_url(open_study, **params)), c.post(join_url(open_study, **params), PASSING)):
        assert response.status_code == 400
        assert named in response.content.decode()
    assert not Participant.objects.exists() and not ExternalId.objects.exists()


def test_a_study_without_an_open_link_has_no_join_page(study):
    """The open link is off by default: its address is a 404 and makes no participant."""
    assert client().get(join_url(study, PROLIFIC_PID=PID)).status_code == 404
    assert not Participant.objects.exists()


def test_arrivals_past_the_cap_get_the_study_is_full_page(open_study):
    """Up to the cap each new id gets a participant; the next gets "this study is full"
    (403) and none; a returning id still resumes."""
    open_study.participant_cap = 2
    open_study.save()
    browsers = [client() for _ in range(2)]
    codes = [code_of(arrive(b, open_study, PROLIFIC_PID=f"{i:024x}")) for i, b in enumerate(browsers)]
    full = arrive(client(), open_study, PROLIFIC_PID=f"{99:024x}")
    assert full.status_code == 403 and b"This study is full" in full.content
    assert Participant.objects.count() == 2
    assert code_of(browsers[1].get(join_url(open_study, PROLIFIC_PID=f"{1:024x}"))) == codes[1]


def test_an_abandoned_participant_frees_the_slot_and_is_marked_in_the_export(open_study, tmp_path):
    """A participant not heard from for longer than the study's abandon_after_minutes frees
    their slot for the next arrival; their link and id no longer continue; participants.csv
    marks them abandoned."""
    from study.export.responses import export_responses

    open_study.participant_cap, open_study.abandon_after_minutes = 1, 120
    open_study.save()
    c = client()
    code = code_of(arrive(c, open_study, PROLIFIC_PID=PID))
    c.post(f"/p/{code}/start/")
    assert arrive(client(), open_study, PROLIFIC_PID=f"{7:024x}").status_code == 403  # full
    Participant.objects.filter(code=code).update(last_seen_at=timezone.now() - timedelta(minutes=119))
    assert arrive(client(), open_study, PROLIFIC_PID=f"{7:024x}").status_code == 403  # not yet
    Participant.objects.filter(code=code).update(last_seen_at=timezone.now() - timedelta(minutes=121))
    newcomer = code_of(arrive(client(), open_study, PROLIFIC_PID=f"{7:024x}"))
    assert newcomer != code and OpenLinkSlots.objects.get(study=open_study).taken == 1
    assert Participant.objects.get(code=code).abandoned_at is not None
    assert c.get(f"/p/{code}/").status_code == 410
    assert arrive(c, open_study, PROLIFIC_PID=PID).status_code == 410  # their own browser is told why
    assert arrive(client(), open_study, PROLIFIC_PID=PID).status_code == 409  # another is told nothing more
    rows = (tmp_path / "participants.csv")
    export_responses(open_study, tmp_path)
    import csv
    by_code = {r["participant"]: r for r in csv.DictReader(rows.open())}
    assert by_code[code]["abandoned"] == "true"


def test_a_completed_participant_is_never_abandoned(open_study):
    """Finishing keeps the participant's slot: only unfinished participants are abandoned."""
    code = code_of(arrive(client(), open_study, PROLIFIC_PID=PID))
    Participant.objects.filter(code=code).update(status=Participant.Status.COMPLETED,
                                                 last_seen_at=timezone.now() - timedelta(days=3))
    assert recruitment.free_abandoned(open_study) == 0


def _gone(study, minutes: int) -> str:
    """An open-link participant of ``study`` who started and was last heard from ``minutes`` ago."""
    c = client()
    code = code_of(arrive(c, study, PROLIFIC_PID=f"{minutes:024x}"))
    c.post(f"/p/{code}/start/")
    Participant.objects.filter(code=code).update(last_seen_at=timezone.now() - timedelta(minutes=minutes))
    return code


def test_the_export_reads_without_writing(open_study, tmp_path):
    """export_responses and the experimenter's zip send no INSERT, UPDATE or DELETE, even with a
    participant gone long enough to be abandoned: they stay unmarked and keep their slot until an
    arrival or manage.py free_abandoned frees it."""
    from django.test.utils import CaptureQueriesContext

    from study.export.archive import study_zip_bytes
    from study.export.responses import export_responses

    open_study.abandon_after_minutes = 120
    open_study.save()
    gone = _gone(open_study, 500)
    with CaptureQueriesContext(connection) as queries:
        export_responses(open_study, tmp_path, with_external_ids=True)
        study_zip_bytes(open_study)
    writes = [q["sql"] for q in queries.captured_queries
              if q["sql"].lstrip().split(None, 1)[0].upper() in ("INSERT", "UPDATE", "DELETE", "REPLACE")]
    assert queries.captured_queries and writes == []
    assert Participant.objects.get(code=gone).abandoned_at is None
    assert OpenLinkSlots.objects.get(study=open_study).taken == 1


def test_the_free_abandoned_command_frees_every_studys_slots(open_study, capsys):
    """manage.py free_abandoned marks each study's participants gone longer than its
    abandon_after_minutes (not the recent ones, not the finished ones, not another study's recent
    ones), gives their slots back and says how many; run again, it frees nothing."""
    from django.core.management import call_command

    from tests.study.factories import create_study

    open_study.abandon_after_minutes = 120
    open_study.save()
    other = create_study("other", counts=open_study.counts, open_link=True, participant_cap=5, abandon_after_minutes=600)
    gone, recent = _gone(open_study, 121), _gone(open_study, 60)
    finished = _gone(open_study, 300)
    Participant.objects.filter(code=finished).update(status=Participant.Status.COMPLETED)
    other_recent, other_gone = _gone(other, 500), _gone(other, 601)
    call_command("free_abandoned")
    out = capsys.readouterr().out
    marked = set(Participant.objects.filter(abandoned_at__isnull=False).values_list("code", flat=True))
    assert marked == {gone, other_gone}
    assert {recent, finished, other_recent}.isdisjoint(marked)
    assert [OpenLinkSlots.objects.get(study=s).taken for s in (open_study, other)] == [2, 1]
    assert f"/{open_study.name}: 1 abandoned" in out and "2 participants abandoned in 2 studies" in out
    call_command("free_abandoned")
    assert "0 participants abandoned in 0 studies" in capsys.readouterr().out
    assert [OpenLinkSlots.objects.get(study=s).taken for s in (open_study, other)] == [2, 1]


@pytest.mark.parametrize("device,problem", [
    ({**PASSING, "webgl2": "false"}, "webgl2"),
    ({**PASSING, "module_worker": "false"}, "module_worker"),
    ({**PASSING, "width": "320"}, "window"),
    ({**PASSING, "height": "500"}, "window"),
    ({}, "no_check"),
])
def test_a_failing_browser_gets_a_page_naming_what_failed_and_no_participant(open_study, device, problem):
    """The device check's result decides: a browser without WebGL 2, without module workers,
    with a window under 360 x 600, or that did not run the check, gets a 403 page naming what
    failed, and no participant is created."""
    response = arrive(client(), open_study, device, PROLIFIC_PID=PID)
    assert response.status_code == 403
    assert f'data-problem="{problem}"' in response.content.decode()
    assert not Participant.objects.exists() and not ExternalId.objects.exists()


@pytest.mark.parametrize("agent", ["Googlebot/2.1 (+http://www.google.com/bot.html)", "curl/8.5.0",
                                   "Slackbot-LinkExpanding 1.0", ""])
def test_crawlers_are_refused_on_the_server(open_study, agent):
    """A crawler, link previewer or script (by user agent, or with none) is refused on GET and
    on POST, whatever its posted check says; no participant."""
    c = Client(HTTP_USER_AGENT=agent)
    assert c.get(join_url(open_study, PROLIFIC_PID=PID)).status_code == 403
    response = c.post(join_url(open_study, PROLIFIC_PID=PID), PASSING)
    assert response.status_code == 403 and 'data-problem="crawler"' in response.content.decode()
    assert not Participant.objects.exists()


def test_the_open_link_is_not_a_way_around_the_code_guess_limit(open_study, settings):
    """An address over the code-guess limit is refused on the open link too (429, nothing
    made), and the open link's arrivals and its refusals of malformed ids are not counted as
    guesses (a started id without its credential is: tests/study/test_resume.py)."""
    from study.security import ratelimit

    settings.CODE_GUESS_LIMIT = 3
    c = client()
    for _ in range(5):
        c.get(join_url(open_study, PROLIFIC_PID="bad"))
    arrive(c, open_study, PROLIFIC_PID=PID)
    assert ratelimit.guesses("127.0.0.1") == 0
    for _ in range(3):
        c.get("/p/unknowncode0000000000/")
    response = c.post(join_url(open_study, PROLIFIC_PID=f"{5:024x}"), PASSING)
    assert response.status_code == 429 and Participant.objects.count() == 1


def test_the_debrief_redirects_to_the_completion_url_with_the_code(open_study):
    """With a completion URL the debrief sends the participant there (a refresh and a link)
    with the study's completion code in place of {code}; without one it shows the code."""
    open_study.completion_url = "https://app.prolific.com/submissions/complete?cc={code}"
    open_study.completion_code = "C1A2B3XY"
    open_study.save()
    c = client()
    code = code_of(arrive(c, open_study, PROLIFIC_PID=PID))
    c.post(f"/p/{code}/start/")
    p = Participant.objects.get(code=code)
    run_to(c, p, "debrief")
    page = c.get(url(p)).content.decode()
    target = "https://app.prolific.com/submissions/complete?cc=C1A2B3XY"
    assert f'<meta http-equiv="refresh" content="5; url={target}">' in page
    assert f'href="{target}"' in page
    open_study.completion_url, open_study.completion_code = "", ""
    open_study.save()
    page = c.get(url(p)).content.decode()
    assert "http-equiv" not in page and p.completion_code in page


def test_a_completion_url_is_checked(open_study):
    """A completion URL must be http(s) and may hold only the {code} placeholder."""
    from django.core.exceptions import ValidationError

    for bad in ("javascript:alert(1)", "https://x.org/?cc={cc}", "ftp://x.org"):
        open_study.completion_url = bad
        with pytest.raises(ValidationError):
            open_study.full_clean()


# --- attention checks ---------------------------------------------------------------------------
def attention_study(study, n=2):
    study.attention_checks = n
    study.save()
    return study


def run_all(c: Client, participant, attention_values: list[float]) -> None:
    """Answer every step to the debrief; the k-th attention check gets every slider at
    ``attention_values[k]``."""
    seen = 0
    for _ in range(500):
        participant.refresh_from_db()
        step = participant.current_step
        if step["kind"] == "debrief":
            return
        overrides = {}
        if step.get("part") == "attention":
            v = attention_values[seen]
            seen += 1
            overrides = {name: v for name, _, _ in protocol.SLIDERS}
        response = advance(c, participant, **overrides)
        assert response.status_code == 302, response.content.decode()[:1000]
    raise AssertionError("never reached the debrief")


def test_attention_checks_are_placed_in_part_b_by_the_plans_seed(study):
    """A study with N checks gives each participant N instructed-response steps right after
    N distinct Part B trials, each replaying one of the participant's Part B animations; the
    placement follows (seed, code): the stored plan rebuilds identically, other codes differ;
    without checks the plan has none (as before)."""
    from study.participant.plan import create_participants

    plain = start_participant(create_participants(study, 1)[0])
    assert "attention" not in plain.plan and not any(s.get("part") == "attention" for s in plain.steps)
    attention_study(study, 3)
    people = [start_participant(p) for p in create_participants(study, 6)]
    placements = set()
    for p in people:
        checks = p.plan["attention"]
        assert len(checks) == 3 and len({c["after"] for c in checks}) == 3
        assert all(c["animation"] in p.plan["B"] for c in checks)
        steps = p.steps
        for k, c in enumerate(checks, start=1):
            i = steps.index({"kind": "rate", "part": "attention", "set": "", "position": k})
            assert steps[i - 1] == {"kind": "likert", "part": "B", "set": "", "position": c["after"]}
        assert rebuild_plan(p) == p.plan
        assert Trial.objects.filter(participant=p, part="attention").count() == 3
        placements.add(tuple(c["after"] for c in checks))
    assert len(placements) > 1


def test_attention_checks_are_shown_stored_exported_and_flagged(study, tmp_path):
    """A participant sees the instruction on each check's slider page; the answers are stored
    on the check's trial; attention.csv has one row per check with passed true/false, and
    ratings.csv keeps only the Part B ratings; a failed check flags the participant in the
    quality flags and on the dashboard."""
    import csv

    from study.experimenter import dashboard, quality
    from study.export.responses import export_responses
    from study.participant.plan import create_participants

    attention_study(study, 2)
    c = client()
    good, bad = (start_participant(p) for p in create_participants(study, 2))
    run_to(c, good, "rate", "attention")
    page = c.get(url(good)).content.decode()
    assert str(protocol.ATTENTION_INSTRUCTION) in page and 'data-testid="attention-instruction"' in page
    run_all(c, good, [1.0, 0.96])
    run_all(c, bad, [1.0, 0.5])
    checks = Trial.objects.filter(participant=bad, part="attention").order_by("position")
    assert [(t.valence, t.arousal, t.dominance) for t in checks] == [(1.0, 1.0, 1.0), (0.5, 0.5, 0.5)]
    export_responses(study, tmp_path)
    rows = list(csv.DictReader((tmp_path / "attention.csv").open()))
    assert [(r["participant"], r["check"], r["passed"]) for r in rows] == [
        (good.code, "1", "true"), (good.code, "2", "true"), (bad.code, "1", "true"), (bad.code, "2", "false")]
    assert [int(r["after_trial"]) for r in rows[2:]] == [x["after"] for x in bad.plan["attention"]]
    ratings = list(csv.DictReader((tmp_path / "ratings.csv").open()))
    assert len(ratings) == 2 * study.protocol.rating_trials
    # (the helpers answer every Godspeed item 3, which is flagged as straightlined too)
    assert [f.code for f in quality.participant_flags(bad)] == ["straightlined", "attention_failed"]
    assert "attention_failed" not in [f.code for f in quality.participant_flags(good)]
    board = dashboard.study_dashboard(study)
    assert board["online"]["attention_failed"] == 1
    row = next(r for r in board["participants"] if r["participant"] == bad.code)
    assert "attention_failed" in [f["code"] for f in row["flags"]]


def test_attention_checks_cannot_change_after_a_start(study, client, django_user_model):
    """The online settings form refuses to change the number of checks once a participant has
    started (their plans are drawn), and more checks than Part B trials."""
    from study.online.forms import OnlineSettingsForm
    from study.participant.plan import create_participants

    data = {"open_link": "on", "participant_cap": 10, "preset": "sona", "abandon_after_minutes": 120,
            "completion_url": "", "completion_code": "", "attention_checks": 99}
    form = OnlineSettingsForm(data, instance=study)
    assert not form.is_valid() and "attention_checks" in form.errors
    form = OnlineSettingsForm({**data, "attention_checks": 2}, instance=study)
    assert form.is_valid(), form.errors
    form.save()
    assert study.id_parameters == ["id"] and study.attention_checks == 2
    start_participant(create_participants(study, 1)[0])
    form = OnlineSettingsForm({**data, "attention_checks": 1}, instance=study)
    assert not form.is_valid() and "have started" in str(form.errors["attention_checks"])


# --- external ids: personal data ----------------------------------------------------------------
def test_the_export_leaves_external_ids_out_unless_asked(open_study, tmp_path):
    """No default export file holds a platform id (the CSVs, and the zip with its codebook,
    which says where they are); `export_responses --with-external-ids` adds external_ids.csv
    with each arrival's code, id, other parameters and completion code."""
    import csv
    import io
    import zipfile

    from django.core.management import call_command

    from study.export.archive import study_zip_bytes

    c = client()
    code = code_of(arrive(c, open_study, PROLIFIC_PID=PID, STUDY_ID="st1", SESSION_ID="se1"))
    c.post(f"/p/{code}/start/")
    p = Participant.objects.get(code=code)
    run_to(c, p, "debrief")
    call_command("export_responses", "--study", open_study.name, "--out", str(tmp_path / "plain"), stdout=io.StringIO())
    assert not (tmp_path / "plain" / "external_ids.csv").exists()
    assert not any(PID in f.read_text() for f in (tmp_path / "plain").iterdir())
    archive = zipfile.ZipFile(io.BytesIO(study_zip_bytes(open_study)))
    assert "external_ids.csv" not in archive.namelist()
    assert not any(PID.encode() in archive.read(n) for n in archive.namelist())
    assert "personal data" in archive.read("codebook.md").decode()
    assert "--with-external-ids" in archive.read("codebook.csv").decode()

    call_command("export_responses", "--study", open_study.name, "--out", str(tmp_path / "ids"),
                 "--with-external-ids", stdout=io.StringIO())
    rows = list(csv.DictReader((tmp_path / "ids" / "external_ids.csv").open()))
    assert len(rows) == 1
    r = rows[0]
    assert (r["participant"], r["parameter"], r["external_id"], r["status"]) == (code, "PROLIFIC_PID", PID, "completed")
    assert r["other_parameters"] == '{"SESSION_ID": "se1", "STUDY_ID": "st1"}'
    assert r["completion_code"] == p.completion_code
    assert (tmp_path / "ids" / "participants.csv").read_text() == (tmp_path / "plain" / "participants.csv").read_text()


def test_the_codebook_describes_external_ids_csv():
    """Every column of external_ids.csv and attention.csv has a codebook row, and the id
    column is marked personal data."""
    from study.export.archive import codebook_rows
    from study.export.responses import HEADERS, PERSONAL_HEADERS

    rows = codebook_rows({**HEADERS, **PERSONAL_HEADERS})
    described = {(r["file"], r["column"]) for r in rows}
    for name in ("external_ids.csv", "attention.csv"):
        assert {(name, c) for c in {**HEADERS, **PERSONAL_HEADERS}[name]} <= described
    assert "PERSONAL DATA" in next(r["meaning"] for r in rows if r["column"] == "external_id")


# --- simultaneous arrivals (threads, one connection each) ---------------------------------------
def race_on(db_vendor_study, ids: list[str], cap: int, tmp_path) -> dict:
    """Run ``open_link_race`` on this test's PostgreSQL database, or on a scratch SQLite file."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    if connection.vendor == "postgresql":
        from tests.study.open_link_race import race

        study = db_vendor_study
        study.open_link, study.participant_cap = True, cap
        study.save()
        results = race(study, ids)
        return {"results": results, "participants": Participant.objects.filter(study=study).count(),
                "external_ids": ExternalId.objects.filter(study=study).count(),
                "taken": OpenLinkSlots.objects.get(study=study).taken}
    root = Path(__file__).resolve().parents[2]
    env = {k: v for k, v in os.environ.items() if k != "DATABASE_URL"}
    env["SQLITE_PATH"] = str(tmp_path / "race.sqlite3")
    out = subprocess.run([sys.executable, str(root / "tests" / "study" / "open_link_race.py"), str(cap), *ids],
                         env=env, cwd=root, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_simultaneous_arrivals_with_one_id_get_one_participant(study, tmp_path):
    """Ten arrivals with the same id and SESSION_ID at the same moment (threads, each on its own
    connection; PostgreSQL in-process, SQLite on a scratch file): exactly one participant, one id
    row, one slot, and every arrival gets that participant; no error."""
    got = race_on(study, [PID] * 10, cap=5, tmp_path=tmp_path)
    assert not [r for r in got["results"] if r.startswith("error")], got["results"]
    assert len(set(got["results"])) == 1
    assert (got["participants"], got["external_ids"], got["taken"]) == (1, 1, 1)


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_simultaneous_arrivals_never_overshoot_the_cap(study, tmp_path):
    """Twelve different ids at the same moment against a cap of 5: exactly 5 participants, each
    with its own code, and 7 "full"; the counter says 5."""
    got = race_on(study, [f"{i:024x}" for i in range(12)], cap=5, tmp_path=tmp_path)
    assert not [r for r in got["results"] if r.startswith("error")], got["results"]
    codes = [r for r in got["results"] if r != "full"]
    assert len(codes) == 5 and len(set(codes)) == 5 and got["results"].count("full") == 7
    assert (got["participants"], got["external_ids"], got["taken"]) == (5, 5, 5)


def test_the_online_settings_page_saves_for_the_owner_only(study):
    """/experimenter/NAME/online/ shows and saves the study's online settings for its owner (the
    preset fills the id parameters; the page then prints the link to give the platform);
    another experimenter gets a 404 and changes nothing."""
    from tests.study.experimenter_helpers import login_client

    owner = login_client(study.owner.username)
    page = owner.get(f"/experimenter/{study.name}/online/")
    assert page.status_code == 200 and b'id="online-settings"' in page.content
    data = {"open_link": "on", "participant_cap": 40, "preset": "mturk", "id_parameters": "",
            "abandon_after_minutes": 90, "completion_url": "https://example.org/done?c={code}",
            "completion_code": "", "attention_checks": 1}
    assert login_client("someone-else").post(f"/experimenter/{study.name}/online/", data).status_code == 404
    study.refresh_from_db()
    assert not study.open_link
    assert owner.post(f"/experimenter/{study.name}/online/", data).status_code == 302
    study.refresh_from_db()
    assert (study.open_link, study.participant_cap, study.id_parameters, study.abandon_after_minutes,
            study.attention_checks) == (True, 40, ["workerId", "assignmentId"], 90, 1)
    page = owner.get(f"/experimenter/{study.name}/online/").content.decode()
    assert f"/s/{study.name}/join/?workerId={{workerId}}&amp;assignmentId={{assignmentId}}" in page
    bad = owner.post(f"/experimenter/{study.name}/online/", {**data, "preset": "custom", "id_parameters": "a b"})
    assert bad.status_code == 400 and b"not a query parameter name" in bad.content


def test_an_open_link_name_names_one_study(study):
    """Study names are unique per experimenter only, but /s/<name>/join/ is one address: a second
    experimenter's study of the same name cannot open a link while the first's is open, and the
    form says why."""
    from tests.study.experimenter_helpers import login_client
    from tests.study.factories import second_owner_study

    study.open_link, study.participant_cap = True, 5
    study.save()
    other = second_owner_study(study)
    data = {"open_link": "on", "participant_cap": 10, "preset": "prolific", "id_parameters": "",
            "abandon_after_minutes": 120, "completion_url": "", "completion_code": "", "attention_checks": 0}
    page = login_client(other.owner.username).post(f"/experimenter/{other.name}/online/", data)
    assert page.status_code == 400 and b"has an open link" in page.content
    other.refresh_from_db()
    assert not other.open_link
    # the address still names the first study
    assert client().get(join_url(study, PROLIFIC_PID=PID)).context["study"].pk == study.pk


def test_the_open_link_speaks_the_study_language(open_study):
    """The device-check page and the refusals of the open link are in the study's language, not
    the browser's."""
    open_study.language = "de"
    open_study.save()
    page = Client(HTTP_USER_AGENT=BROWSER, HTTP_ACCEPT_LANGUAGE="en").get(join_url(open_study, PROLIFIC_PID=PID))
    text = page.content.decode()
    assert page.status_code == 200 and 'lang="de"' in text and "Zuerst prüfen wir" in text
    missing = client().get(join_url(open_study))
    assert missing.status_code == 400 and "Teilnehmerkennung" in missing.content.decode()
