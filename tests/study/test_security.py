"""Security of the study server: deploy checks, HTTPS and cookies under the production settings,
CSRF on every form, participant codes that cannot be enumerated, experimenters confined to their
own studies, and the login in front of every experimenter page."""
from __future__ import annotations

import json
import logging
import os
import secrets
import subprocess
import sys
from pathlib import Path

import pytest
from django.contrib.auth import get_user_model
from django.contrib.auth.models import Permission
from django.core.cache import cache
from django.test import Client
from django.urls import URLPattern, URLResolver, get_resolver

from study.models import Participant
from study.plan import create_participants
from tests.study.experimenter_helpers import answered_participant, login_client
from tests.study.factories import create_stimuli, create_study

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def empty_cache():
    """Rate-limit counters live in the cache: every test starts from none."""
    cache.clear()
    yield
    cache.clear()


@pytest.fixture(scope="module")
def production(tmp_path_factory):
    """What a client sees of the app under config.settings_production (a child process on a
    scratch SQLite database, whatever DATABASE_URL the suite runs with)."""
    env = {k: v for k, v in os.environ.items() if k != "DATABASE_URL"}
    env.update(SECRET_KEY=secrets.token_urlsafe(50), ALLOWED_HOSTS="testserver",
               SQLITE_PATH=str(tmp_path_factory.mktemp("prod") / "db.sqlite3"))
    run = subprocess.run([sys.executable, "-W", "ignore", "-m", "tests.study.prod_probe", secrets.token_urlsafe(12)],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def test_check_deploy_is_clean_under_production_settings(production):
    """`manage.py check --deploy` reports no issue, not even a warning, and DEBUG is off."""
    assert production["check_deploy"].startswith("ok"), production["check_deploy"]
    assert production["debug"] is False


def test_production_redirects_to_https_with_hsts(production):
    """Plain HTTP is redirected to HTTPS; HTTPS responses carry HSTS for a year."""
    assert production["http_status"] == 301
    assert production["http_location"] == "https://testserver/experimenter/login/"
    assert production["https_status"] == 200
    assert production["hsts"].startswith("max-age=31536000")


def test_production_cookies_are_secure(production):
    """The CSRF and session cookies are sent only over HTTPS (Secure), with SameSite; the session
    cookie is out of JavaScript's reach (HttpOnly)."""
    assert production["login_status"] == 302
    assert production["csrf_cookie"] == {"secure": True, "samesite": True}
    assert production["session_cookie"] == {"secure": True, "httponly": True, "samesite": True}


def test_production_settings_refuse_to_start_without_a_secret_key():
    """Without SECRET_KEY (or with the development key) the production settings refuse to load,
    saying what to set."""
    env = {k: v for k, v in os.environ.items() if k != "SECRET_KEY"}
    env["DJANGO_SETTINGS_MODULE"] = "config.settings_production"
    run = subprocess.run([sys.executable, "-c", "import django; django.setup()"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode != 0 and "SECRET_KEY must be set" in run.stderr


def _patterns(resolver, prefix=""):
    for p in resolver.url_patterns:
        if isinstance(p, URLResolver):
            yield from _patterns(p, prefix + str(p.pattern))
        elif isinstance(p, URLPattern):
            yield prefix + str(p.pattern), p.callback


def test_no_view_is_exempt_from_csrf():
    """Every URL of the project (participant pages, beacon, experimenter pages, admin, login)
    goes through Django's CSRF protection: no view is marked csrf_exempt."""
    exempt = [route for route, view in _patterns(get_resolver()) if getattr(view, "csrf_exempt", False)]
    assert exempt == []


@pytest.mark.django_db
def test_every_experimenter_form_carries_a_csrf_token_and_posts_without_one_fail():
    """Each form on the experimenter pages and the login page holds the CSRF token, and each
    POST endpoint refuses a request without it (403), changing nothing."""
    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    study = create_study("s1", owner_name="alice", robot_address="tcp://127.0.0.1:1")
    p = answered_participant(study)
    client = login_client("alice", enforce_csrf_checks=True)
    pages = ["/experimenter/new/", "/experimenter/s1/", f"/experimenter/s1/participant/{p.code}/"]
    for url in pages + ["/experimenter/login/"]:
        html = (client if url != "/experimenter/login/" else Client()).get(url).content.decode()
        n_forms = html.count('method="post"')
        assert n_forms >= 1 and html.count('name="csrfmiddlewaretoken"') == n_forms, url
    posts = {
        "/experimenter/new/": {"name": "s2", "robot_address": "virtual", "seed": "1", "counts": "{}", "consent_text": "x"},
        "/experimenter/s1/participants/": {"number": "3"},
        f"/experimenter/s1/participant/{p.code}/": {"excluded": "on", "exclusion_reason": "x"},
        "/experimenter/s1/robot/test-play/": {"animation": ""},
        "/experimenter/logout/": {},
        f"/p/{p.code}/visibility/": {"state": "hidden"},
    }
    for url, data in posts.items():
        assert client.post(url, data).status_code == 403, url
    assert Participant.objects.count() == 1 and not Participant.objects.get().excluded
    assert not study.owner.studies.filter(name="s2").exists()


@pytest.mark.django_db
def test_guessing_participant_codes_is_rate_limited_and_logged(caplog, settings):
    """Unknown codes from one address are logged; past the limit that address gets 429 even for
    a real code, while another address is unaffected."""
    settings.CODE_GUESS_LIMIT = 5
    study = create_study("s1", owner_name="alice")
    real = create_participants(study, 1)[0]
    client = Client(REMOTE_ADDR="203.0.113.7")
    token = _csrf(client)
    assert client.get(f"/p/{real.code}/").status_code == 200  # the link page, before any guessing
    with caplog.at_level(logging.WARNING, logger="study.security"):
        for i in range(5):  # guesses on the participant's link page and on the beacon count alike
            if i % 2:
                response = client.post(f"/p/guess{i:04d}/visibility/", {"state": "hidden", "csrfmiddlewaretoken": token})
            else:
                response = client.get(f"/p/guess{i:04d}/")
            assert response.status_code == 404
        refused = client.get(f"/p/{real.code}/")
        refused_beacon = client.post(f"/p/{real.code}/visibility/", {"state": "hidden", "csrfmiddlewaretoken": token})
    assert refused.status_code == 429 and refused["Retry-After"] and real.code.encode() not in refused.content
    assert refused_beacon.status_code == 429
    misses = [r for r in caplog.records if "unknown code '" in r.getMessage()]
    assert len(misses) == 5 and "203.0.113.7" in misses[0].getMessage() and "guess0000" in misses[0].getMessage()
    assert any("refused 203.0.113.7" in r.getMessage() for r in caplog.records)
    other = Client(REMOTE_ADDR="198.51.100.1")
    assert other.post(f"/p/{real.code}/visibility/", {"state": "visible", "csrfmiddlewaretoken": _csrf(other)}).status_code == 204


def _csrf(client: Client) -> str:
    client.get("/experimenter/login/")
    return client.cookies["csrftoken"].value


@pytest.fixture
def two_experimenters(db):
    """Alice's study with a participant who answered everything; Bob owns another study."""
    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    alice = create_study("alice-study", owner_name="alice", robot_address="tcp://127.0.0.1:1")
    create_study("bob-study", owner_name="bob")
    return alice, answered_participant(alice)


def _experimenter_urls(study, participant):
    base = f"/experimenter/{study.name}/"
    return [base, base + "dashboard.json", base + "links/", base + "links/?format=csv",
            base + f"participant/{participant.code}/", base + "export.zip"]


def test_second_experimenter_cannot_read_or_change_the_first_ones_study(two_experimenters):
    """Bob, logged in, gets 404 for every page of Alice's study (as for one that does not exist)
    and cannot exclude her participant, create links in her study or play on her robot."""
    study, participant = two_experimenters
    bob = login_client("bob")
    for url in _experimenter_urls(study, participant):
        response = bob.get(url)
        assert response.status_code == 404, url
        assert participant.code.encode() not in response.content
    base = f"/experimenter/{study.name}/"
    assert bob.post(base + f"participant/{participant.code}/", {"excluded": "on", "exclusion_reason": "x"}).status_code == 404
    assert bob.post(base + "participants/", {"number": "2"}).status_code == 404
    assert bob.post(base + "robot/test-play/", {"animation": ""}).status_code == 404
    assert Participant.objects.filter(study=study).count() == 1 and not Participant.objects.get(pk=participant.pk).excluded
    # Bob's own participant URL cannot reach Alice's participant through his study either.
    assert bob.get(f"/experimenter/bob-study/participant/{participant.code}/").status_code == 404
    alice = login_client("alice")
    assert all(alice.get(url).status_code == 200 for url in _experimenter_urls(study, participant))


def test_the_admin_is_for_superusers_only(two_experimenters):
    """A staff account that is not a superuser, even with view permissions, gets no admin page
    (it is sent to the admin's login): experimenters see only their own studies, on the
    experimenter pages; the admin, which shows every study, is left to superusers."""
    study, participant = two_experimenters
    bob = get_user_model().objects.get(username="bob")
    bob.is_staff = True
    bob.save()
    bob.user_permissions.set(Permission.objects.filter(content_type__app_label="study"))
    client = Client()
    client.force_login(bob)
    for url in ["/admin/", "/admin/study/participant/", "/admin/study/study/", "/admin/study/trial/",
                "/admin/study/godspeedanswer/", f"/admin/study/participant/{participant.pk}/change/"]:
        response = client.get(url)
        assert response.status_code == 302 and response["Location"].startswith("/admin/login/"), url
    root = get_user_model().objects.create_superuser("root", "root@example.org", None)
    client.force_login(root)
    assert client.get("/admin/study/participant/").status_code == 200


def test_experimenter_pages_need_the_login(two_experimenters):
    """Anonymous requests for the dashboard, its JSON, links, participant pages and the export
    are sent to the login page, with no data in the answer."""
    study, participant = two_experimenters
    anonymous = Client()
    for url in ["/experimenter/", "/experimenter/new/"] + _experimenter_urls(study, participant):
        response = anonymous.get(url)
        assert response.status_code == 302 and response["Location"].startswith("/experimenter/login/?next="), url
    assert anonymous.post(f"/experimenter/{study.name}/robot/test-play/").status_code == 302


def test_login_through_the_form_then_logout(two_experimenters, settings):
    """The login form signs an experimenter in (wrong password refused) and logout ends it."""
    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]  # fast; same flow
    user = get_user_model().objects.get(username="alice")
    user.set_password("a long enough password 42")
    user.save()
    client = Client()
    assert b"did not match" in client.post("/experimenter/login/", {"username": "alice", "password": "nope"}).content
    response = client.post("/experimenter/login/", {"username": "alice", "password": "a long enough password 42"})
    assert response.status_code == 302 and response["Location"] == "/experimenter/"
    assert client.get("/experimenter/alice-study/").status_code == 200
    client.post("/experimenter/logout/")
    assert client.get("/experimenter/alice-study/").status_code == 302
