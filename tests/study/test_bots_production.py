"""``run_bots`` as a smoke test of a deployment: the production server (``bin/serve``: gunicorn,
config.settings_production, HTTPS redirect and Secure cookies) on loopback, reached as its
TLS-terminating proxy reaches it (issue 13)."""
from __future__ import annotations

import os
import secrets
import subprocess
import sys
import time
from pathlib import Path

import pytest
import requests

from tests.study.helpers import free_port

ROOT = Path(__file__).resolve().parents[2]
HOST = "study.example.org"  # the server's only allowed host, as behind a proxy in production
SETUP = """
import django; django.setup()
from django.core.management import call_command
call_command("migrate", verbosity=0)
from tests.study.factories import create_stimuli, create_study
create_stimuli(n_frames=5, n_designed=6, longitudes=range(1))
create_study("smoke", owner_name="alice", counts={"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1})
"""

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def production_server(tmp_path_factory):
    """bin/serve (2 workers) on a free loopback port, BEHIND_PROXY=true, on a scratch SQLite
    database holding a small study; yields (base URL, the environment of its settings)."""
    tmp = tmp_path_factory.mktemp("serve")
    env = {k: v for k, v in os.environ.items() if k not in ("DATABASE_URL", "DJANGO_SETTINGS_MODULE")}
    env.update(DJANGO_SETTINGS_MODULE="config.settings_production", SECRET_KEY=secrets.token_urlsafe(50),
               ALLOWED_HOSTS=HOST, BEHIND_PROXY="true", SQLITE_PATH=str(tmp / "db.sqlite3"), VAR_DIR=str(tmp / "var"),
               PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, "-c", SETUP], cwd=ROOT, env=env, check=True, timeout=300)
    port = free_port()
    log = (tmp / "serve.log").open("w")
    server = subprocess.Popen(["bash", str(ROOT / "bin" / "serve")], cwd=ROOT, start_new_session=True,
                              env={**env, "BIND": f"127.0.0.1:{port}", "WEB_CONCURRENCY": "2",
                                   "ACCESS_LOG": str(tmp / "access.log")},
                              stdout=subprocess.DEVNULL, stderr=log)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 240
        while True:
            assert server.poll() is None, (tmp / "serve.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "bin/serve did not answer within 240 s"
            try:
                if requests.get(base + "/experimenter/login/", headers={"Host": HOST, "X-Forwarded-Proto": "https"},
                                timeout=2).status_code == 200:
                    break
            except requests.RequestException:
                pass
            time.sleep(0.5)
        yield base, env, tmp
    finally:
        os.killpg(server.pid, 15)
        server.wait(30)
        log.close()


def _run_bots(env: dict, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "manage.py", "run_bots", "--study", "smoke", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def test_run_bots_drives_the_production_server_behind_its_proxy(production_server):
    """With --behind-proxy (and the Host the proxy passes on) two bots go through every page of
    bin/serve on loopback, CSRF and Secure cookies included, to their completion codes."""
    base, env, _logs = production_server
    run = _run_bots(env, "--participants", "2", "--base-url", base, "--behind-proxy", "--host", HOST)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "2 of 2 bot participants completed" in run.stdout


def test_run_bots_without_the_proxy_option_says_what_to_do(production_server):
    """Without --behind-proxy the server's HTTPS redirect stops the bots: the command fails with
    a message naming the redirect and the option, not a traceback."""
    base, env, _logs = production_server
    run = _run_bots(env, "--participants", "1", "--base-url", base, "--host", HOST)
    assert run.returncode == 1
    assert "answered 301" in run.stderr and "--behind-proxy" in run.stderr and "Traceback" not in run.stderr


def test_bin_serve_says_it_takes_one_proxy_hop_and_logs_no_platform_id(production_server):
    """BEHIND_PROXY=true without CODE_GUESS_PROXY_HOPS: gunicorn's log says at start that one
    proxy hop is trusted; the access log of an open-link arrival (request line, Referer) holds
    none of the platform's id values, with REDACTED in their place."""
    base, _env, logs = production_server
    pid, session = "5f1e2d3c4b5a6978877665aa", "secret-session-42"
    join = f"/s/smoke/join/?PROLIFIC_PID={pid}&STUDY_ID=st1&SESSION_ID={session}"
    requests.get(base + join, headers={"Host": HOST, "X-Forwarded-Proto": "https",
                                       "Referer": f"https://{HOST}{join}"}, timeout=10, allow_redirects=False)
    deadline = time.monotonic() + 10
    while "PROLIFIC_PID=REDACTED" not in (logs / "access.log").read_text() and time.monotonic() < deadline:
        time.sleep(0.2)
    access = (logs / "access.log").read_text()
    assert "PROLIFIC_PID=REDACTED&STUDY_ID=REDACTED&SESSION_ID=REDACTED" in access
    assert pid not in access and session not in access and "st1" not in access
    assert "trusting 1 proxy hop" in (logs / "serve.log").read_text()
