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
from django.utils import timezone
from django.urls import URLPattern, URLResolver, get_resolver

from study.models import Participant, Stimulus
from study.participant.plan import create_participants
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


# --- issue 13, item 1: a robot shared by two experimenters leaks nothing of one to the other --------

def _robot_play(client: Client, participant: Participant) -> dict:
    """Press Play on the lab robot at the participant's first Part B rating trial."""
    from study.participant.steps import trial_of

    client.post(f"/p/{participant.code}/start/")
    participant.refresh_from_db()
    participant.step = next(i for i, s in enumerate(participant.steps) if s["kind"] == "rate" and s["part"] == "B")
    participant.save()
    trial = trial_of(participant, participant.current_step)
    return client.post(f"/p/{participant.code}/play/", json.dumps({"event": "robot", "trial": trial.pk, "index": 0}),
                       content_type="application/json").json()


@pytest.fixture
def shared_robot(db):
    """Alice's study on a robot address whose play failed for her participant; then Bob creates a
    study with the same address through the form."""
    from study.lab import plays as lab_plays

    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    address = "tcp://127.0.0.1:1"  # nothing listens: the play fails at once
    alice_study = create_study("alice-lab", owner_name="alice", robot_address=address,
                               counts={"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1})
    participant = create_participants(alice_study, 1)[0]
    assert _robot_play(Client(), participant)["completed"] is False
    bob = login_client("bob")
    response = bob.post("/experimenter/new/", {"name": "bob-lab", "robot_address": address, "seed": "1",
                                               **SMALL_COUNTS, "consent_text": "x"})
    assert response.status_code == 302, response.content.decode()[:2000]
    yield address, participant, bob
    for a in list(lab_plays._robots):
        lab_plays.forget_robot(a)


def test_shared_robot_dashboard_shows_no_other_experimenters_participant(shared_robot):
    """Bob's dashboard for his study on Alice's robot address shows no failure of hers and nowhere
    her participant's code; Alice's own dashboard still shows her participant's failure."""
    address, participant, bob = shared_robot
    response = bob.get("/experimenter/bob-lab/dashboard.json")
    assert response.status_code == 200
    assert response.json()["robot"]["last_failure"] is None
    assert participant.code not in response.content.decode()
    assert participant.code.encode() not in bob.get("/experimenter/bob-lab/").content
    alice = login_client("alice").get("/experimenter/alice-lab/dashboard.json").json()
    assert alice["robot"]["last_failure"]["participant"] == participant.code


def test_shared_robot_busy_text_says_only_in_use_by_another_study(shared_robot):
    """While Alice's participant's play holds the shared robot, Bob's dashboard and his refused test
    play say only "in use by another study"; Alice's dashboard names her animation and participant."""
    from datetime import timedelta

    from django.utils import timezone

    from study.models import Play, RobotLock

    address, participant, bob = shared_robot
    play = Play.objects.filter(participant=participant).first()
    RobotLock.objects.filter(robot=address).update(play=play, expires_at=timezone.now() + timedelta(seconds=60))
    busy = bob.get("/experimenter/bob-lab/dashboard.json").json()["robot"]["busy"]
    assert busy == "in use by another study"
    refused = bob.post("/experimenter/bob-lab/robot/test-play/", {"animation": ""})
    assert refused.status_code == 409 and participant.code not in refused.content.decode()
    assert "in use by another study" in refused.json()["reason"]
    mine = login_client("alice").get("/experimenter/alice-lab/dashboard.json").json()["robot"]["busy"]
    assert mine.endswith(participant.code)


def test_shared_robot_test_play_waits_for_another_experimenters_session(shared_robot):
    """Bob cannot test-play the shared robot while Alice's participant is in a session on it (heard
    from within ACTIVE_SESSION_S): the robot would move between her trials. Once her participant has
    gone quiet, his test play is allowed through to the robot (which here does not answer)."""
    from datetime import timedelta

    from django.utils import timezone

    from study.lab.robot import ACTIVE_SESSION_S

    address, participant, bob = shared_robot
    Participant.objects.filter(pk=participant.pk).update(last_seen_at=timezone.now())
    refused = bob.post("/experimenter/bob-lab/robot/test-play/", {"animation": ""})
    assert refused.status_code == 409 and refused.json()["reason"] == "the robot is busy: in use by another study"
    Participant.objects.filter(pk=participant.pk).update(
        last_seen_at=timezone.now() - timedelta(seconds=ACTIVE_SESSION_S + 1))
    tried = bob.post("/experimenter/bob-lab/robot/test-play/", {"animation": ""})
    assert tried.status_code == 502 and not tried.json()["busy"]
    # Bob's failed test play is on his dashboard only.
    alice = login_client("alice").get("/experimenter/alice-lab/dashboard.json").json()["robot"]
    assert alice["last_failure"]["participant"] == participant.code
    assert bob.get("/experimenter/bob-lab/dashboard.json").json()["robot"]["last_failure"]["participant"] == "(test play)"


# --- issue 13, item 2: robot addresses are confined to ROBOT_ALLOWED_NETWORKS ------------------------

# Counts the small synthetic library of ``create_stimuli`` allows (the form checks them against it).
SMALL_COUNTS = {"godspeed_animations": "2", "practice_trials": "1", "trials_per_cell": "1"}


def _study_form(client: Client, name: str, address: str):
    if not Stimulus.objects.exists():
        create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    return client.post("/experimenter/new/", {"name": name, "robot_address": address, "seed": "1", **SMALL_COUNTS,
                                              "consent_text": "x"})


@pytest.mark.django_db
def test_robot_addresses_outside_the_allowed_networks_are_refused(settings):
    """Under the default ROBOT_ALLOWED_NETWORKS (private ranges) the new-study form refuses a
    link-local metadata address, loopback by name and by number, and a public address, naming the
    setting; a lab LAN address and "virtual" are accepted; loopback is accepted once listed."""
    from study.lab.addresses import DEFAULT_ROBOT_ALLOWED_NETWORKS

    settings.ROBOT_ALLOWED_NETWORKS = list(DEFAULT_ROBOT_ALLOWED_NETWORKS)
    client = login_client("alice")
    for i, address in enumerate(["tcp://169.254.169.254:80", "tcp://localhost:22", "tcp://127.0.0.1:9559",
                                 "tcp://127.1:9559", "tcp://0.0.0.0:9559", "tcp://8.8.8.8:9559", "tcp://192.168.1.10:0"]):
        response = _study_form(client, f"refused-{i}", address)
        assert response.status_code == 400, address
        assert "robot_address" in response.context["form"].errors, address
        if not address.endswith(":0"):
            assert "ROBOT_ALLOWED_NETWORKS" in response.content.decode(), address
    assert not get_user_model().objects.get(username="alice").studies.exists()
    for i, address in enumerate(["tcp://192.168.1.10:9559", "tcp://10.0.0.7:9559", "virtual"]):
        assert _study_form(client, f"lan-{i}", address).status_code == 302, address
    settings.ROBOT_ALLOWED_NETWORKS = [*DEFAULT_ROBOT_ALLOWED_NETWORKS, "127.0.0.1/32"]
    assert _study_form(client, "loopback", "tcp://localhost:9559").status_code == 302


class _Listener:
    """A TCP port on loopback that counts the connections made to it (and closes each at once)."""

    def __init__(self) -> None:
        import socket
        import threading

        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.accepted = 0
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        import socket

        while self.running:
            try:
                conn, _ = self.sock.accept()
            except (socket.timeout, OSError):
                continue
            self.accepted += 1
            conn.close()

    def close(self) -> None:
        self.running = False
        self.thread.join(2)
        self.sock.close()


@pytest.fixture
def listener():
    server = _Listener()
    yield server
    server.close()


@pytest.mark.django_db
def test_a_stored_address_outside_the_allowed_networks_is_never_dialled(settings, listener):
    """A study whose address was stored before the setting refused it (loopback here): the dashboard
    poll, the test play, a participant's play and the twin view open no connection to it and say
    it is outside ROBOT_ALLOWED_NETWORKS."""
    from study.lab import plays as lab_plays
    from study.lab.addresses import DEFAULT_ROBOT_ALLOWED_NETWORKS

    settings.ROBOT_ALLOWED_NETWORKS = list(DEFAULT_ROBOT_ALLOWED_NETWORKS)
    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    address = f"tcp://127.0.0.1:{listener.port}"
    study = create_study("old", owner_name="alice", robot_address=address,
                         counts={"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1})
    alice = login_client("alice")
    robot = alice.get("/experimenter/old/dashboard.json").json()["robot"]
    assert robot["ok"] is False and "ROBOT_ALLOWED_NETWORKS" in robot["detail"]
    played = alice.post("/experimenter/old/robot/test-play/", {"animation": ""}).json()
    assert not played["ok"] and "ROBOT_ALLOWED_NETWORKS" in played["reason"]
    assert _robot_play(Client(), create_participants(study, 1)[0])["completed"] is False
    twin = alice.get("/robot/twin/state.json", {"robot": address}).json()
    assert twin["connected"] is False and "ROBOT_ALLOWED_NETWORKS" in twin["detail"]
    assert listener.accepted == 0
    assert address not in lab_plays._robots


@pytest.mark.django_db
def test_robot_connection_failures_give_one_generic_message(listener):
    """A port where nothing listens and a port that accepts and hangs up (no NAOqi there) look the
    same on the dashboard, in the test play's answer and in the twin view: one generic text with no
    network error in it, so the server cannot be used to scan ports."""
    from study.lab import plays as lab_plays, views as lab_views
    from study.lab.plays import UNREACHABLE

    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    closed = "tcp://127.0.0.1:1"
    open_port = f"tcp://127.0.0.1:{listener.port}"
    create_study("closed", owner_name="alice", robot_address=closed)
    create_study("open", owner_name="alice", robot_address=open_port)
    alice = login_client("alice")
    seen = {}
    for name, address in (("closed", closed), ("open", open_port)):
        robot = alice.get(f"/experimenter/{name}/dashboard.json").json()["robot"]
        played = alice.post(f"/experimenter/{name}/robot/test-play/", {"animation": ""}).json()
        twin = alice.get("/robot/twin/state.json", {"robot": address}).json()
        seen[name] = (robot["ok"], robot["detail"], played["reason"], twin["connected"], twin["detail"])
    assert listener.accepted >= 1  # the open port was really dialled
    assert seen["closed"] == seen["open"] == (False, UNREACHABLE, UNREACHABLE, False, UNREACHABLE)
    for a in list(lab_plays._robots):
        lab_plays.forget_robot(a)
    lab_views._twins.clear()


# --- issue 13, item 3: a real participant's own 404s do not count as code guesses ---------------------

@pytest.mark.django_db
def test_a_real_participants_own_404s_do_not_count_as_guesses(settings, stimuli):
    """Far more than CODE_GUESS_LIMIT requests for a previous trial's animation (404: not the
    current trial) from one address leave that participant's page, and another's behind the same
    NAT address, answering 200; unknown codes from it are still counted and refused."""
    from study.participant.plan import start_participant

    settings.CODE_GUESS_LIMIT = 5
    study = create_study("nat", owner_name="alice", counts={"godspeed_animations": 2, "practice_trials": 1,
                                                              "trials_per_cell": 1})
    real, neighbour = (start_participant(p) for p in create_participants(study, 2))
    old_trial = real.trials.order_by("id").last().pk  # not the current trial: 404
    lab = Client(REMOTE_ADDR="192.0.2.50")
    for _ in range(3 * 5):
        assert lab.get(f"/p/{real.code}/trial/{old_trial}/animation/0.json").status_code == 404
    assert lab.get(f"/p/{real.code}/").status_code == 200
    assert lab.get(f"/p/{neighbour.code}/").status_code == 200
    for i in range(5):
        assert lab.get(f"/p/guess{i:04d}/").status_code == 404
    assert lab.get(f"/p/{real.code}/").status_code == 429


# --- issue 13, item 6: huge or off-grid slider values ------------------------------------------------

@pytest.mark.django_db
@pytest.mark.parametrize("field, value, message", [
    ("valence", "1e308", b"less than or equal to 1"),
    ("valence", "-1e308", b"greater than or equal to 0"),
    ("arousal", "1e307", b"less than or equal to 1"),
    ("valence_first", "1e308", b"less than or equal to 1"),
    ("dominance", "1e309", b"Enter a number"),  # inf
])
def test_huge_slider_values_are_a_clear_400(participant, field, value, message):
    """A slider value of +-1e308 (whose grid check overflowed to a 500) is refused with 400 and
    the range it must lie in; nothing is stored."""
    from study.models import Trial
    from tests.study.helpers import answers_for, run_to, url

    client = Client()
    run_to(client, participant, "rate")
    participant.refresh_from_db()
    response = client.post(url(participant), {**answers_for(participant), field: value})
    assert response.status_code == 400 and message in response.content
    assert not Trial.objects.filter(participant=participant, rated_at__isnull=False).exists()


@pytest.mark.django_db
def test_an_almost_on_grid_slider_value_is_stored_on_the_grid(participant):
    """0.1000000001 (float noise around a step) is stored as the step itself, 0.1, as are the
    first-touch values; a value between steps is still refused."""
    from study.models import Trial
    from tests.study.helpers import answers_for, run_to, url

    client = Client()
    run_to(client, participant, "rate")
    participant.refresh_from_db()
    assert client.post(url(participant), {**answers_for(participant), "valence": "0.105"}).status_code == 400
    response = client.post(url(participant), {**answers_for(participant), "valence": "0.1000000001",
                                              "arousal_first": "0.69999999999"})
    assert response.status_code == 302
    trial = Trial.objects.filter(participant=participant, rated_at__isnull=False).get()
    assert trial.valence == 0.1 and trial.arousal_first == 0.7


# --- issue 13, item 5: CSV formula injection ------------------------------------------------------------

FORMULA = '=HYPERLINK("http://evil.example","x")'


@pytest.mark.django_db
def test_free_text_is_neutralised_in_the_export_and_read_back_unchanged(tmp_path):
    """A participant's play-end reason that is a spreadsheet formula, and exclusion reasons starting
    with + - @ tab and "'", land in the export's CSVs with a leading "'" (OWASP), so no spreadsheet
    runs them; the analysis reads the exclusion reasons back exactly as entered."""
    import csv
    import io
    import zipfile

    from analysis.io import load_study_dir
    from study.models import Play

    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    study = create_study("csv", owner_name="alice")
    reasons = ["+1+2", "-2", "@SUM(A1)", "\tx", "'quoted'", "plain - text"]
    people = [answered_participant(study) for _ in reasons]
    answered_participant(study)  # one left to analyse
    for p, reason in zip(people, reasons):
        Participant.objects.filter(pk=p.pk).update(excluded=True, exclusion_reason=reason)
    p = people[0]
    Participant.objects.filter(pk=p.pk).update(status="started", step=next(
        i for i, s in enumerate(Participant.objects.get(pk=p.pk).steps) if s["kind"] == "rate"))
    start = Client().post(f"/p/{p.code}/play/", json.dumps({"event": "start", "trial": _current_trial(p), "index": 0}),
                          content_type="application/json")
    play_id = start.json()["play"]
    end = Client().post(f"/p/{p.code}/play/", json.dumps({"event": "end", "play": play_id, "completed": False,
                                                           "reason": FORMULA}), content_type="application/json")
    # The page's reasons are a fixed vocabulary now (issue 20): a formula is refused there, and
    # one stored before (or a robot's failure text) is still neutralised in the export.
    assert end.status_code == 400 and Play.objects.get(pk=play_id).reason == ""
    Play.objects.filter(pk=play_id).update(ended_at=timezone.now(), completed=False, reason=FORMULA)
    archive = zipfile.ZipFile(io.BytesIO(login_client("alice").get("/experimenter/csv/export.zip").content))
    plays = list(csv.DictReader(io.StringIO(archive.read("plays.csv").decode())))
    assert [r["reason"] for r in plays if r["reason"].endswith('"x")')] == ["'" + FORMULA]
    exported = {r["participant"]: r["exclusion_reason"]
                for r in csv.DictReader(io.StringIO(archive.read("participants.csv").decode()))}
    assert [exported[q.code] for q in people] == ["'+1+2", "'-2", "'@SUM(A1)", "'\tx", "''quoted'", "plain - text"]
    for name in ("participants.csv", "ratings.csv", "godspeed.csv", "stimuli.csv", "presentations.csv"):
        (tmp_path / name).write_bytes(archive.read(name))
    notes = load_study_dir(tmp_path).notes  # the analysis states each exclusion with its reason
    for q, reason in zip(people, reasons):
        assert f"excluded {q.code}: marked excluded by the experimenter: {reason}" in notes


def _current_trial(participant: Participant) -> int:
    from study.participant.steps import trial_of

    participant = Participant.objects.get(pk=participant.pk)
    return trial_of(participant, participant.current_step).pk


# --- issue 13, item 4: login throttling -----------------------------------------------------------------

@pytest.fixture
def fast_hasher(settings):
    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]  # fast; same flow


def _account(name: str, password: str, **flags):
    user = get_user_model().objects.create_user(name, password=password, **flags)
    return user


def _login(client: Client, url: str, username: str, password: str):
    return client.post(url, {"username": username, "password": password})


@pytest.mark.django_db
@pytest.mark.parametrize("url", ["/experimenter/login/", "/admin/login/"])
def test_wrong_passwords_lock_the_account_out_with_a_message_and_a_log_line(url, fast_hasher, settings, caplog):
    """After LOGIN_FAILURE_LIMIT wrong passwords for one account from one address, that login
    page answers 429 with the lockout message to that address, also for the right password, and a
    line naming the account and address is logged; the limit is not reached one failure earlier.
    The same account from another address still logs in (issue 21: the pair is locked, not the name)."""
    _account("experimenter", "the right password 42", is_staff=True)
    limit = settings.AXES_FAILURE_LIMIT
    attacker = Client(REMOTE_ADDR="203.0.113.9")
    with caplog.at_level(logging.WARNING, logger="study.security"):
        for _ in range(limit - 1):
            # A refused login: 400 on the experimenter's page, 200 on the admin's (Django's own)
            assert _login(attacker, url, "experimenter", "wrong").status_code == (400 if url.startswith("/exp") else 200)
        locked = _login(attacker, url, "experimenter", "wrong")
    assert locked.status_code == 429 and b"Too many failed logins" in locked.content
    assert any("login locked out" in r.getMessage() and "'experimenter'" in r.getMessage() and "203.0.113.9" in r.getMessage()
               for r in caplog.records)
    assert _login(attacker, url, "experimenter", "the right password 42").status_code == 429
    elsewhere = _login(Client(REMOTE_ADDR="198.51.100.20"), url, "experimenter", "the right password 42")
    assert elsewhere.status_code == 302 and "_auth_user_id" in elsewhere.client.session


@pytest.mark.django_db
def test_wrong_passwords_from_one_address_over_many_names_slow_that_address_down(fast_hasher, settings):
    """Failures spread over many account names from one address (LOGIN_ADDRESS_FAILURE_LIMIT of
    them) put that address in the back-off: its next attempt is refused (429, password not
    checked), even for a real account's right password; another address logs in to that account.
    A forged X-Forwarded-For does not get round it, since no trusted proxy is configured."""
    settings.LOGIN_ADDRESS_FAILURE_LIMIT = 12
    _account("alice", "alice's password 42")
    attacker = Client(REMOTE_ADDR="203.0.113.10")
    for i in range(settings.LOGIN_ADDRESS_FAILURE_LIMIT):
        _login(attacker, "/experimenter/login/", f"user{i}", "wrong")
    _login(attacker, "/experimenter/login/", "user-next", "wrong")  # takes the address's one slot
    forged = Client(REMOTE_ADDR="203.0.113.10", HTTP_X_FORWARDED_FOR=f"192.0.2.{secrets.randbelow(250)}")
    refused = _login(forged, "/experimenter/login/", "alice", "alice's password 42")
    assert refused.status_code == 429 and b"Please wait" in refused.content
    ok = _login(Client(REMOTE_ADDR="198.51.100.21"), "/experimenter/login/", "alice", "alice's password 42")
    assert ok.status_code == 302 and ok["Location"] == "/experimenter/"


@pytest.mark.django_db
def test_a_successful_login_clears_the_failures(fast_hasher, settings):
    """An experimenter who mistypes a few times and then logs in starts again from zero: as many
    failures again as were left before the limit do not lock the account."""
    _account("bob", "bob's password 4242")
    limit = settings.AXES_FAILURE_LIMIT
    client = Client(REMOTE_ADDR="192.0.2.77")
    for _ in range(limit - 1):
        _login(client, "/experimenter/login/", "bob", "typo")
    assert _login(client, "/experimenter/login/", "bob", "bob's password 4242").status_code == 302
    client.post("/experimenter/logout/")
    for _ in range(limit - 1):
        assert _login(client, "/experimenter/login/", "bob", "typo").status_code == 400
    assert _login(client, "/experimenter/login/", "bob", "bob's password 4242").status_code == 302


# --- issue 13, item 9: headers -----------------------------------------------------------------------------

def test_pages_with_every_code_are_not_stored_by_any_cache(two_experimenters):
    """The export zip, the links page and CSV (every code and completion code), the dashboard and
    its JSON, and a participant's page and CSV (their answers) answer with Cache-Control no-store."""
    study, participant = two_experimenters
    alice = login_client("alice")
    base = f"/experimenter/{study.name}/"
    for url in [base + "export.zip", base + "links/", base + "links/?format=csv", base + "dashboard.json", base,
                base + f"participant/{participant.code}/", base + f"participant/{participant.code}/?format=csv"]:
        response = alice.get(url)
        assert response.status_code == 200 and "no-store" in response["Cache-Control"], url


def test_every_page_carries_a_content_security_policy_with_a_fresh_nonce(two_experimenters):
    """Participant, experimenter, robot and admin pages carry the policy (scripts from the server
    or with this response's nonce, no plugins, no framing); the page's inline scripts carry that
    nonce, and two responses never share one."""
    import re

    study, participant = two_experimenters
    alice = login_client("alice")
    nonces = []
    for client, url in [(Client(), f"/p/{participant.code}/"), (alice, f"/experimenter/{study.name}/"),
                        (alice, "/robot/virtual/"), (alice, "/robot/viewer/"), (Client(), "/admin/login/"),
                        (alice, f"/experimenter/{study.name}/")]:
        response = client.get(url)
        policy = response["Content-Security-Policy"]
        nonce = re.search(r"'nonce-([^']+)'", policy).group(1)
        assert "default-src 'self'" in policy and "object-src 'none'" in policy and "frame-ancestors 'none'" in policy
        assert "'unsafe-inline'" not in policy.split("script-src")[1].split(";")[0], url
        html = response.content.decode()
        inline = re.findall(r"<script(?![^>]*\bsrc=)(?![^>]*application/json)[^>]*>", html)
        assert all(f'nonce="{nonce}"' in tag for tag in inline), (url, inline)
        nonces.append(nonce)
    assert len(set(nonces)) == len(nonces)


@pytest.mark.django_db
def test_a_study_name_taken_by_another_experimenter_is_not_revealed():
    """Bob can create a study of the name Alice's study has (the form refuses nothing that would
    tell him it exists), and each sees only their own; a second study of one of his own names is
    refused with a message about his own study. Commands then ask for the owner."""
    from django.core.management import CommandError, call_command

    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    create_study("pilot", owner_name="alice")
    bob = login_client("bob")
    form = {"robot_address": "virtual", "seed": "1", **SMALL_COUNTS, "consent_text": "x"}
    assert bob.post("/experimenter/new/", {"name": "pilot", **form}).status_code == 302
    again = bob.post("/experimenter/new/", {"name": "pilot", **form})
    assert again.status_code == 400 and b"You have a study named pilot already" in again.content
    assert get_user_model().objects.get(username="bob").studies.count() == 1
    assert login_client("alice").get("/experimenter/pilot/").context["study"].owner.username == "alice"
    assert bob.get("/experimenter/pilot/").context["study"].owner.username == "bob"
    with pytest.raises(CommandError, match=r"2 studies are named 'pilot' \(owners: alice, bob\): give the owner"):
        call_command("export_responses", study="pilot", out="/nonexistent")
