"""What a participant's requests cost the server: the queries of a page load, a heartbeat and a
submit, the writes they leave out, and the resume cookie's signature checked once per value
(issue 21's load figures: bench/participant_requests.py, bench/load_study.py)."""
from __future__ import annotations

import time
from datetime import timedelta

import pytest
from django.db import connection
from django.http import HttpRequest, HttpResponse
from django.test import Client, RequestFactory
from django.test.utils import CaptureQueriesContext
from django.utils import timezone

from study.models import GodspeedAnswer, Participant
from study.online import resume
from study.participant.views import SEEN_RESOLUTION
from tests.study.helpers import answers_for, run_to, url

pytestmark = pytest.mark.django_db


def statements(queries: CaptureQueriesContext) -> list[str]:
    """The captured SQL without the savepoints of the test's own transaction."""
    return [q["sql"] for q in queries.captured_queries if "SAVEPOINT" not in q["sql"]]


def seen_now(participant: Participant) -> None:
    Participant.objects.filter(pk=participant.pk).update(last_seen_at=timezone.now())


def test_a_page_load_soon_after_the_last_is_one_query_and_writes_nothing(participant, monkeypatch):
    """A started participant's page loaded within SEEN_RESOLUTION of the last one heard is one
    query (the participant with its study; the plan comes from the process' cache), leaves
    last_seen_at as it was and writes nothing to the shared cache."""
    from django.core.cache import caches

    client = Client()
    assert client.get(url(participant)).status_code == 200  # the process reads the unchanging part once
    seen_now(participant)
    before = Participant.objects.get(pk=participant.pk).last_seen_at
    written = []
    shared = caches["default"]
    for name in ("set", "add", "incr", "set_many", "delete"):
        real = getattr(shared, name)
        monkeypatch.setattr(shared, name, lambda *a, _real=real, _name=name, **k: written.append(_name) or _real(*a, **k))
    with CaptureQueriesContext(connection) as queries:
        assert client.get(url(participant)).status_code == 200
    assert len(statements(queries)) == 1 and statements(queries)[0].startswith("SELECT")
    assert Participant.objects.get(pk=participant.pk).last_seen_at == before
    assert written == []


def test_a_heartbeat_soon_after_the_last_writes_nothing_and_a_later_one_does(participant):
    """A heartbeat within SEEN_RESOLUTION of the last time the participant was heard is one
    SELECT and writes nothing; one after it writes last_seen_at (two queries)."""
    client = Client()
    seen_now(participant)
    before = Participant.objects.get(pk=participant.pk).last_seen_at
    with CaptureQueriesContext(connection) as queries:
        assert client.post(f"/p/{participant.code}/heartbeat/").json() == {"step": 0, "status": "started"}
    assert len(statements(queries)) == 1
    assert Participant.objects.get(pk=participant.pk).last_seen_at == before

    long_ago = timezone.now() - SEEN_RESOLUTION - timedelta(seconds=1)
    Participant.objects.filter(pk=participant.pk).update(last_seen_at=long_ago)
    with CaptureQueriesContext(connection) as queries:
        assert client.post(f"/p/{participant.code}/heartbeat/").status_code == 200
    assert len(statements(queries)) == 2
    assert Participant.objects.get(pk=participant.pk).last_seen_at > long_ago


def test_a_submit_takes_no_row_lock_query_of_its_own(participant):
    """An intro's submit is the participant's SELECT and one conditional UPDATE of its row (the
    lock, the step check and the advance in one statement), not a SELECT ... FOR UPDATE before it."""
    client = Client()
    run_to(client, participant, "intro")
    data = answers_for(participant)
    client.get(url(participant))
    with CaptureQueriesContext(connection) as queries:
        assert client.post(url(participant), data).status_code == 302
    sql = statements(queries)
    assert len(sql) == 2 and "FOR UPDATE" not in " ".join(sql)
    assert sql[1].startswith('UPDATE "study_participant"') and '"step" =' in sql[1].split("WHERE", 1)[1]
    participant.refresh_from_db()
    assert participant.step == data["step"] + 1


def test_a_submit_read_before_another_landed_stores_nothing(participant, monkeypatch):
    """A Godspeed submit whose participant was read before the same answer was stored finds the
    step advanced by its conditional UPDATE and stores none of its answers (no duplicate, no
    error from the answers' unique constraint), landing on the next page."""
    from study.participant import views as participant_views

    client = Client()
    run_to(client, participant, "godspeed")
    data = answers_for(participant)
    stale = participant_views.get_participant(participant.code)  # read before the other submit lands
    assert client.post(url(participant), data).status_code == 302
    monkeypatch.setattr(participant_views, "get_participant", lambda code: stale)
    response = client.post(url(participant), data)
    assert response.status_code == 302 and response.headers["Location"] == url(participant)
    assert GodspeedAnswer.objects.filter(trial__participant=participant).count() == 11
    assert Participant.objects.get(pk=participant.pk).step == data["step"] + 1


def test_demographics_are_stored_with_the_advance(participant):
    """The demographics' answers on the participant's row are written in the submit's transaction
    after the advance: age, sex and experience as posted, and the step advanced once."""
    client = Client()
    run_to(client, participant, "demographics")
    data = answers_for(participant, age=41, sex="O", robot_experience=7)
    assert client.post(url(participant), data).status_code == 302
    participant.refresh_from_db()
    assert (participant.age, participant.sex, participant.robot_experience) == (41, "O", 7)
    assert participant.step == data["step"] + 1


def bound_request(participant: Participant, value: str) -> HttpRequest:
    request = RequestFactory().get(url(participant))
    request.COOKIES[resume.cookie_name(participant.study_id)] = value
    return request


def signed_for(participant: Participant) -> str:
    """The resume cookie value the server gives ``participant``'s browser."""
    response = resume.bind(HttpResponse(), participant)
    return response.cookies[resume.cookie_name(participant.study_id)].value


def test_a_resume_cookie_is_checked_once_per_value_and_tampered_or_old_ones_are_refused(participant, monkeypatch):
    """Django's signature check of a resume cookie runs once per value in a process: a bound
    browser's later pages take the kept verdict. A tampered value is refused every time, and a
    kept value is refused once it is older than MAX_AGE_S."""
    resume._verified.cache_clear()
    checks = []
    real = HttpRequest.get_signed_cookie

    def counted(self, *args, **kwargs):
        checks.append(args[0])
        return real(self, *args, **kwargs)

    monkeypatch.setattr(HttpRequest, "get_signed_cookie", counted)
    value = signed_for(participant)
    client = Client()
    client.cookies[resume.cookie_name(participant.study_id)] = value
    for _ in range(3):
        response = client.get(url(participant))
        assert response.status_code == 200
        assert resume.cookie_name(participant.study_id) not in response.cookies  # bound: not given it again
    assert len(checks) == 1

    tampered = value[:-1] + ("A" if value[-1] != "A" else "B")
    assert not resume.is_bound(bound_request(participant, tampered), participant)
    assert not resume.is_bound(bound_request(participant, tampered), participant)
    assert not resume.is_bound(bound_request(participant, "x" * (resume.MAX_VALUE_LENGTH + 1)), participant)

    assert resume.is_bound(bound_request(participant, value), participant)
    later = time.time() + resume.MAX_AGE_S + 5
    monkeypatch.setattr(resume.time, "time", lambda: later)
    assert not resume.is_bound(bound_request(participant, value), participant)


def test_a_resume_cookie_verdict_does_not_outlive_the_signing_key(participant, settings):
    """A value verified under one SECRET_KEY is checked again, and refused, under another."""
    resume._verified.cache_clear()
    value = signed_for(participant)
    assert resume.is_bound(bound_request(participant, value), participant)
    settings.SECRET_KEY = "another-key-" + "k" * 50
    assert not resume.is_bound(bound_request(participant, value), participant)
