"""Every error a participant can meet is the study's own page: styled like the participant pages,
in the language of the study the address belongs to (else the browser's), never Django's
technical page, also under quickstart (which serves with DEBUG off)."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
import requests
from django.test import Client

from study.participant.plan import create_participants
from study.quickstart import MANAGE_PY, serve_command
from tests.study.factories import create_study
from tests.study.helpers import free_port

pytestmark = pytest.mark.django_db
ROOT = Path(__file__).resolve().parents[2]


def assert_own_page(response, status: int, heading: str):
    page = response.content.decode()
    assert response.status_code == status
    assert f'data-status="{status}"' in page and f"<h1>{heading}</h1>" in page, page[:2000]
    assert "participant.css" in page  # the participant pages' style
    for technical in ("URLconf", "Traceback", "Using the URLconf", "DEBUG = True", "Server Error (500)", "<h1>Not Found</h1>"):
        assert technical not in page


def test_a_mistyped_link_gets_the_sites_404_in_the_browsers_language():
    """An unknown address is a styled 404 in English, or in German for a German browser."""
    assert_own_page(Client().get("/p/no-such-code/"), 404, "This page does not exist")
    assert_own_page(Client().get("/no/such/page/", HTTP_ACCEPT_LANGUAGE="de-DE,de;q=0.9"), 404, "Diese Seite gibt es nicht")


def test_a_german_studys_addresses_give_german_error_pages_whatever_the_browser(stimuli):
    """A 404 under a German study's participant link or open link is German for an English browser."""
    study = create_study("studie", language="de", open_link=True)
    code = create_participants(study, 1)[0].code
    english = {"HTTP_ACCEPT_LANGUAGE": "en-US,en;q=0.9"}
    assert_own_page(Client().get(f"/p/{code}/trial/999/animation/0.json", **english), 404, "Diese Seite gibt es nicht")
    assert_own_page(Client().get("/s/studie/no-such-page/", **english), 404, "Diese Seite gibt es nicht")


def test_the_code_guess_limit_answers_429_with_the_sites_page_and_no_hint_whether_a_code_exists(settings, stimuli):
    """Past the code-guess limit a real German participant's code and a made-up one get the same
    styled 429 page (the browser's language: the code is not looked up), with Retry-After."""
    settings.CODE_GUESS_LIMIT = 2
    real = create_participants(create_study("studie", language="de"), 1)[0].code
    client = Client(REMOTE_ADDR="203.0.113.9", HTTP_ACCEPT_LANGUAGE="en")
    for i in range(2):
        assert client.get(f"/p/guess{i}/").status_code == 404
    refused_real, refused_fake = client.get(f"/p/{real}/"), client.get("/p/guess9/")
    assert_own_page(refused_real, 429, "Too many attempts")
    assert refused_real.content == refused_fake.content and refused_real["Retry-After"]


def test_an_expired_form_gets_the_sites_403(participant):
    """A POST without a valid CSRF token (a tab left open past its cookie) is the styled 403 page
    in the participant's study language."""
    response = Client(enforce_csrf_checks=True).post(f"/p/{participant.code}/", {"step": "0"})
    assert_own_page(response, 403, "This page is not available")


def test_a_bad_host_gets_the_sites_400():
    """A request for a host the server does not serve is the styled 400 page."""
    assert_own_page(Client(HTTP_HOST="evil.example").get("/"), 400, "This request could not be understood")


def test_a_server_error_gets_the_sites_500_without_touching_the_database(monkeypatch, participant):
    """An exception in a participant view is the styled 500 page in the browser's language; the
    page itself is made without a database query (the database may be what failed)."""
    from django.db import connection
    from django.test import RequestFactory
    from django.test.utils import CaptureQueriesContext

    from study import site
    from study.participant import views

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(views, "show", broken)
    client = Client(raise_request_exception=False, HTTP_ACCEPT_LANGUAGE="de")
    assert_own_page(client.get(f"/p/{participant.code}/"), 500, "Bei uns ist ein Fehler aufgetreten")
    with CaptureQueriesContext(connection) as queries:
        page = site.server_error(RequestFactory().get(f"/p/{participant.code}/", HTTP_ACCEPT_LANGUAGE="de"))
    assert not queries.captured_queries
    assert_own_page(page, 500, "Bei uns ist ein Fehler aufgetreten")


def test_quickstart_serves_with_debug_off():
    """quickstart starts the development server in a new process with DEBUG off."""
    argv, env = serve_command("127.0.0.1:8123")
    assert argv == [sys.executable, str(MANAGE_PY), "runserver", "127.0.0.1:8123", "--noreload"]
    assert env["DEBUG"] == "false"


@pytest.mark.slow
def test_the_quickstart_server_shows_the_sites_404_and_serves_static_files(tmp_path):
    """The server quickstart starts (its command line and environment, on a scratch database)
    answers a mistyped link with the site's 404 page, not Django's technical one, and serves the
    participant pages' style sheet without collectstatic."""
    argv, env = serve_command(f"127.0.0.1:{free_port()}")
    env = {**env, "DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}"}
    subprocess.run([sys.executable, str(MANAGE_PY), "migrate", "-v", "0"], cwd=ROOT, env=env, check=True, timeout=300)
    server = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    base = f"http://{argv[3]}"
    try:
        for _ in range(300):
            try:
                missing = requests.get(f"{base}/p/mistyped/", timeout=5)
                break
            except requests.ConnectionError:
                time.sleep(0.2)
        else:
            pytest.fail("the quickstart server did not answer")
        assert missing.status_code == 404 and 'data-status="404"' in missing.text
        assert "URLconf" not in missing.text and "technical" not in missing.text.lower()
        css = requests.get(f"{base}/static/study/participant.css", timeout=5)
        assert css.status_code == 200 and "text/css" in css.headers["Content-Type"]
    finally:
        server.terminate()
        server.wait(timeout=30)
