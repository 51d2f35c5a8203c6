"""Load on the production server: N concurrent bot participants at ten times human speed.

    python bench/load_study.py --participants 100 --database sqlite
    python bench/load_study.py --participants 100 --database postgres
    python bench/load_study.py --open-link [--database postgres --postgres-database NAME]
    python bench/load_study.py --servers 2 --database postgres [--kill-after 40] [--redis URL]

Builds a scratch database (a SQLite file, or a fresh PostgreSQL database on ``--postgres``),
imports the real stimuli (the 36 designed animations of the dataset and the 216 of the library
from the committed checkpoint), creates a study with N participant links, starts the production
server exactly as ``bin/serve`` does (gunicorn, WhiteNoise static files, the production settings;
on loopback as behind a TLS-terminating proxy: ``BEHIND_PROXY=true`` and the proxy's
``X-Forwarded-Proto: https`` header), and runs N bots at once through the participant pages
over HTTP: ``study.bots``' participant (which checks every page) doing what the page also does
under load: it loads the page's static files once, fetches each animation, reports each play's
start and end, sends the page's heartbeat, and sometimes submits an answer twice (a double
click). The heartbeat follows the page's own rule (a 20 s interval from each page load, skipped
at a tick after a play report). Human timing divided by ``--speed``: ``study.bots.HUMAN_SECONDS``
per page, and every animation played for its own duration.

It prints the latency of every request (p50, p99, max, p99 in each quarter of the run, and per
kind of request), the errors, the CPU time of the server's processes and of the bench itself
(both on this machine: the bots speak HTTP through a small keep-alive client, ``LoopbackSession``,
to take little of it), and then, from the database, every answer a bot submitted that is missing
or differs (lost) and every answer stored more than once (duplicated).

``--open-link`` (issue 16): no links are made beforehand. The study has an open link with a cap
of N, and all N bots arrive at the same moment (a barrier) through ``/s/<study>/join/`` with
Prolific ids, pass the device check (the browser's posted result, a desktop browser's user
agent), and then take the whole study as above; ``--repeat-share`` of them arrive twice at once
(a second tab, a reload) and must get the same participant. Afterwards it checks that no two
arrivals share a participant, that every arrival got one (none lost), that the doubled arrivals
got their twin's, and that the study holds exactly N participants and N ids.

``--servers 2`` (issue 21): two ``bin/serve`` instances on loopback ports, one PostgreSQL and one
Redis (``REDIS_URL``, the bench's keys under a prefix of its own, deleted afterwards), the bots
spread over them (bot i on server i mod 2, all naming one public host as behind a load balancer).
First it checks what the servers share: 20 made-up codes from one address on server 1 block that
address on server 2; 400 guesses from another address in 40 threads over both servers get at most
20 404s; 10 wrong passwords on server 1 lock the account out on server 2. Then the run, and
``--kill-after`` seconds in, the last server is killed (SIGKILL of its process group): its bots'
next requests go to the other server (the load balancer's failover, the participant's retry),
and every participant must finish there with nothing lost or duplicated (the same audit).
"""
from __future__ import annotations

import argparse
import http.client
import http.cookies
import json
import os
import random
import re
import secrets
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from datetime import timedelta
from pathlib import Path
from urllib.parse import urlencode, urlsplit

import numpy as np
import requests

try:  # parses the animations' JSON ~5x faster than json: less of the bench's CPU taken from the server
    import orjson
except ImportError:  # pragma: no cover
    orjson = None
from tqdm import tqdm

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from study import bots  # noqa: E402  (plain HTTP; needs no Django set-up)

HEARTBEAT_S = 20.0  # the participant page's heartbeat interval (study/static/study/participant.js)
NEVER = float("inf")
DOUBLE_SUBMIT = 0.05  # share of answers a bot submits twice (a double click, a retried request)
# What study/static/study/device_check.js posts in a capable browser, and such a browser's user agent.
DEVICE_CHECK_PASSED = {"checked": "1", "webgl2": "true", "module_worker": "true", "width": "1280", "height": "800"}
DESKTOP_AGENT = "Mozilla/5.0 (X11; Linux x86_64) AppleWebKit/537.36 (KHTML, like Gecko) Chrome/131.0.0.0 Safari/537.36"


@dataclass
class Stats:
    """Latencies (seconds) by kind of request, and errors; shared by every bot thread."""

    latencies: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    errors: list[str] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)
    finished: list[tuple[float, float]] = field(default_factory=list)  # (time.monotonic() at the end, seconds)

    def add(self, kind: str, seconds: float) -> None:
        with self.lock:
            self.latencies[kind].append(seconds)
            self.finished.append((time.monotonic(), seconds))

    def error(self, message: str) -> None:
        with self.lock:
            self.errors.append(message)


class Response:
    """What the bots read of a response (the names of ``requests.Response``)."""

    def __init__(self, status: int, headers: http.client.HTTPMessage, content: bytes, elapsed: float) -> None:
        self.status_code, self.headers, self.content = status, headers, content
        self.elapsed = timedelta(seconds=elapsed)

    @property
    def text(self) -> str:
        return self.content.decode("utf-8", "replace")

    @property
    def is_redirect(self) -> bool:
        return "location" in self.headers and self.status_code in (301, 302, 303, 307, 308)

    def json(self):
        return json.loads(self.content)


class LoopbackSession:
    """A keep-alive HTTP/1.1 client with a cookie jar, for one bot: what the bots use of
    ``requests.Session`` (``request(method, url, data=, json=, headers=)``, no redirects followed).
    ``requests`` spends ~2 ms of Python per request, and this machine's two cores are the server's
    too; this spends a fraction of that, so the figures measure the server more than the bench.
    Failures raise ``requests.ConnectionError``, as requests would."""

    def __init__(self, timeout: float, servers: list[int] | None = None) -> None:
        self.timeout = timeout
        self.headers: dict[str, str] = {}
        self.cookies: dict[str, str] = {}
        self.connection: http.client.HTTPConnection | None = None
        # --servers: the loopback ports of the app servers, this bot's own first. A request its
        # server does not answer (killed: refused or reset) goes to the next one, as a load
        # balancer's failover and the participant's retry do; the bot stays there.
        self.servers = servers or []
        self.failovers = 0
        self.by_port: dict[int, int] = defaultdict(int)

    def _connection(self, host: str, port: int) -> http.client.HTTPConnection:
        c = self.connection
        if c is not None and c.sock is not None and select.select([c.sock], [], [], 0)[0]:
            c.close()  # readable while idle: the server closed it (its keep-alive timeout)
        if c is None or (c.host, c.port) != (host, port):
            c = self.connection = http.client.HTTPConnection(host, port, timeout=self.timeout)
        return c

    def request(self, method: str, url: str, timeout: float | None = None, allow_redirects: bool = False,
                data: dict | None = None, json: dict | None = None, headers: dict | None = None) -> Response:
        parts = urlsplit(url)
        body, sent = None, {**self.headers, **(headers or {})}
        if json is not None:
            body, sent["Content-Type"] = _json_bytes(json), "application/json"
        elif data is not None:
            body, sent["Content-Type"] = urlencode(data).encode(), "application/x-www-form-urlencoded"
        if self.servers:  # one public name for every server, as behind the load balancer
            sent.setdefault("Host", parts.netloc)
        if self.cookies:
            sent["Cookie"] = "; ".join(f"{k}={v}" for k, v in self.cookies.items())
        start = time.perf_counter()
        port = self.servers[0] if self.servers else parts.port
        while True:
            try:
                c = self._connection(parts.hostname, port)
                c.request(method, parts.path + (f"?{parts.query}" if parts.query else ""), body=body, headers=sent)
                r = c.getresponse()
                content = r.read()
                self.by_port[port] += 1
                break
            except (OSError, http.client.HTTPException) as exc:
                if self.connection is not None:
                    self.connection.close()
                if len(self.servers) < 2:
                    raise requests.ConnectionError(f"{type(exc).__name__}: {exc}") from exc
                self.servers = self.servers[1:] + self.servers[:1]  # a dead server stays last
                port = self.servers[0]
                self.failovers += 1
                if self.failovers > 3 * len(self.servers):
                    raise requests.ConnectionError(f"no server answers: {type(exc).__name__}: {exc}") from exc
        for header in r.headers.get_all("Set-Cookie") or []:
            for name, morsel in http.cookies.SimpleCookie(header).items():
                if morsel["max-age"] == "0":
                    self.cookies.pop(name, None)
                else:  # Secure cookies come back over loopback HTTP, as a browser sends them over HTTPS
                    self.cookies[name] = morsel.value
        return Response(r.status, r.headers, content, time.perf_counter() - start)


def _json_bytes(body) -> bytes:
    return orjson.dumps(body) if orjson else json.dumps(body).encode()


class RecordingAnswers(bots.Answers):
    """study.bots' plausible answers, remembered so the database can be checked afterwards."""

    def __init__(self, rng: random.Random) -> None:
        super().__init__(rng)
        self.sent: dict[tuple, dict] = {}

    def demographics(self) -> dict:
        self.sent[("demographics",)] = answer = super().demographics()
        return answer

    def godspeed(self, trial: int) -> dict:
        self.sent[("godspeed", trial)] = answer = super().godspeed(trial)
        return answer

    def sliders(self, trial: int) -> dict[str, float]:
        answer = super().sliders(trial)
        self.sent[("rate", trial)] = {k: bots._grid(v) for k, v in answer.items()}  # as the bot posts them
        return answer

    def likert(self, trial: int) -> dict:
        self.sent[("likert", trial)] = answer = super().likert(trial)
        return answer


class LoadBot(bots._Bot):
    """study.bots' participant, plus what a browser also does under load: it loads the page's
    static files once, sends the page's heartbeat, sometimes submits an answer twice, and, being
    behind the TLS-terminating proxy, speaks HTTPS as far as the server can tell."""

    def __init__(self, base: str, code: str, speed: float, stats: Stats, rng: random.Random,
                 servers: list[int] | None = None):
        super().__init__(base, code, RecordingAnswers(rng), speed, timeout=30.0)
        self.stats, self.rng, self.code = stats, rng, code
        self.https_origin = "https://" + base.split("://", 1)[1]
        self.session = LoopbackSession(timeout=30.0, servers=servers)
        self.session.headers.update({"X-Forwarded-Proto": "https", "Origin": self.https_origin,
                                     "User-Agent": DESKTOP_AGENT})
        self.next_beat = NEVER
        self.reported = False  # participant.js: a play report since the last heartbeat tick
        self.static_done = False
        self.csrf = self.last_page = ""

    def request(self, label: str, method: str, url: str, **kwargs):
        headers = dict(kwargs.pop("headers", None) or {})
        if "Referer" in headers:  # the browser's page was https
            headers["Referer"] = headers["Referer"].replace(self.base, self.https_origin, 1)
        start = time.perf_counter()
        try:
            response = super().request(label, method, url, headers=headers, **kwargs)
        except requests.RequestException as exc:
            self.stats.error(f"{self.code} {label} {method} {url}: {type(exc).__name__}: {exc}")
            raise
        kind = label.split(" ")[0]
        self.stats.add(kind, time.perf_counter() - start)
        if label == "page":
            self.last_page = response.text
        if response.status_code >= 400:
            self.stats.error(f"{self.code} {label} {method} {url}: HTTP {response.status_code}: {response.text[:200]!r}")
        if label.startswith("submit") and self.rng.random() < DOUBLE_SUBMIT:
            # A double click: the same answer again must store nothing more and land on the same page.
            again = super().request(label, method, url, headers=headers, **kwargs)
            self.stats.add(kind, again.elapsed.total_seconds())
            self.expect(again.status_code == 302 and again.headers.get("Location") == response.headers.get("Location"),
                        f"double submit answered {again.status_code} {again.headers.get('Location')}")
        return response

    def read_animation(self, response: requests.Response) -> dict:
        return orjson.loads(response.content) if orjson else response.json()

    def page(self):
        page = super().page()
        self.csrf = page.value("csrfmiddlewaretoken") or self.csrf  # the debrief has no form
        self.start_heartbeat(page.main)
        if not self.static_done:  # a browser fetches these once, then keeps them (hashed names)
            self.static_done = True
            for src in re.findall(r'(?:src|href)="(/static/[^"]+)"', self.last_page):
                self.request("static", "GET", self.base + src)
        return page

    def arrive(self, study: str, external_id: str) -> str:
        """Come in through the open link as a browser does: the device check page, then its
        posted result; returns the participant code the server sent the bot to."""
        join = f"{self.base}/s/{study}/join/?PROLIFIC_PID={external_id}&STUDY_ID=load&SESSION_ID=s{external_id[:8]}"
        page = self.request("join", "GET", join)
        self.expect(page.status_code in (200, 302), f"join answered {page.status_code}")
        if page.status_code == 200:  # the device check (a 302: this id has its participant already)
            csrf = bots._Page(page.text).value("csrfmiddlewaretoken") or ""
            page = self.request("enrol", "POST", join, data={"csrfmiddlewaretoken": csrf, **DEVICE_CHECK_PASSED},
                                headers={"Referer": join})
            self.expect(page.status_code == 302, f"enrol answered {page.status_code}: {page.text[:200]!r}")
        location = page.headers.get("Location", "")
        match = re.match(r"^/p/([a-z0-9]+)/$", location)
        self.expect(match is not None, f"the open link sent the bot to {location!r}, not a participant page")
        self.code = self.result.code = match.group(1)
        self.url = f"{self.base}/p/{self.code}/"
        return self.code

    def start_heartbeat(self, main: dict) -> None:
        """As participant.js on a page load: a fresh 20 s interval, on a page with a step."""
        beats = main.get("data-heartbeat-url") and main.get("data-step", "") != ""
        self.next_beat = time.monotonic() + HEARTBEAT_S / self.speed if beats else NEVER
        self.reported = False

    def post_json(self, label: str, url: str, body: dict, csrf: str) -> dict:
        answer = super().post_json(label, url, body, csrf)  # raises unless the server stored it
        if label != "heartbeat":
            self.reported = True
        return answer

    def wait(self, seconds: float) -> None:
        """Spend ``seconds`` of human time (scaled) on the page, sending its heartbeats when due."""
        end = time.monotonic() + seconds / self.speed
        while True:
            now = time.monotonic()
            if now >= self.next_beat:  # a tick of the page's setInterval (a fixed schedule)
                if self.reported:  # a play report told the dashboard already: no heartbeat
                    self.reported = False
                else:
                    self.post_json("heartbeat", self.url + "heartbeat/", {}, self.csrf)
                self.next_beat += HEARTBEAT_S / self.speed
            if now >= end:
                return
            time.sleep(max(0.0, min(end, self.next_beat) - now))


# --- the database and the server --------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def reset_schema(url: str) -> None:
    """Empty the PostgreSQL database ``url`` (its public schema dropped and made again)."""
    import psycopg

    with psycopg.connect(url.replace("postgres://", "postgresql://"), autocommit=True) as conn:
        conn.execute("DROP SCHEMA IF EXISTS public CASCADE")
        conn.execute("CREATE SCHEMA public")


def database_env(kind: str, postgres: str, scratch: Path, own: str | None = None) -> tuple[dict, str | None]:
    """Environment of a fresh scratch database; for PostgreSQL also the database's name (to drop
    afterwards). ``own``: an existing PostgreSQL database of yours to empty and use instead."""
    if kind == "sqlite":
        return {"SQLITE_PATH": str(scratch / "load.sqlite3")}, None
    if own:
        url = postgres.rsplit("/", 1)[0] + "/" + own
        reset_schema(url)
        return {"DATABASE_URL": url}, None
    import psycopg

    name = f"load_study_{os.getpid()}"
    with psycopg.connect(postgres.replace("postgres://", "postgresql://"), autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}"')
        conn.execute(f'CREATE DATABASE "{name}"')
    return {"DATABASE_URL": postgres.rsplit("/", 1)[0] + "/" + name}, name


def drop_postgres(postgres: str, name: str) -> None:
    import psycopg

    with psycopg.connect(postgres.replace("postgres://", "postgresql://"), autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def setup_study(n: int, checkpoint: str | None, open_link: bool = False) -> tuple[str, list[str]]:
    """Migrate, import the real stimuli, create the study and its participants (in this process,
    through Django, on the scratch database). ``open_link``: no participants, an open link with
    a cap of ``n`` instead; returns no codes."""
    import django

    django.setup()
    from django.conf import settings
    from django.contrib.auth import get_user_model
    from django.core.management import call_command

    from study.models import Study
    from study.participant.plan import create_participants
    from study.stimuli.importer import import_designed, import_generated

    call_command("migrate", verbosity=0)
    call_command("createcachetable", verbosity=0)
    import_designed(settings.REBL_DATA, progress=False)
    import_generated(checkpoint, progress=False)
    owner = get_user_model().objects.create_user("load-experimenter")
    if open_link:
        study = Study.objects.create(name="load", owner=owner, seed=2026, open_link=True, participant_cap=n)
        return study.name, []
    study = Study.objects.create(name="load", owner=owner, seed=2026)
    return study.name, [p.code for p in create_participants(study, n)]


def start_server(env: dict, port: int, workers: int | None, threads: int | None, log: Path,
                 root: Path = ROOT) -> subprocess.Popen:
    """``bin/serve`` of the project tree ``root`` (default: this one) on ``port``; its error log
    goes to ``log`` (a pipe nobody reads would fill and stall the workers)."""
    env = {**env, "BIND": f"127.0.0.1:{port}", "ACCESS_LOG": "/dev/null"}
    if workers:
        env["WEB_CONCURRENCY"] = str(workers)
    if threads:
        env["THREADS"] = str(threads)
    with log.open("w") as sink:
        server = subprocess.Popen(["bash", str(root / "bin" / "serve")], cwd=root, env=env, start_new_session=True,
                                  stdout=subprocess.DEVNULL, stderr=sink)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if server.poll() is not None:
            raise RuntimeError(f"bin/serve exited with {server.returncode}: {log.read_text()[-2000:]}")
        try:
            r = requests.get(f"http://127.0.0.1:{port}/experimenter/login/", headers={"X-Forwarded-Proto": "https"}, timeout=2)
            if r.status_code == 200:
                return server
        except requests.RequestException:
            pass
        time.sleep(0.3)
    stop_server(server)
    raise RuntimeError("the server did not answer within 120 s")


def server_cpu_seconds(server: subprocess.Popen) -> float:
    """CPU time (user + system) of every process of the server's session so far (Linux /proc)."""
    total, tick = 0.0, os.sysconf("SC_CLK_TCK")
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:  # the process ended meanwhile
            continue
        if int(fields[3]) == server.pid:  # the session id (start_new_session: the server's pid)
            total += (int(fields[11]) + int(fields[12])) / tick
    return total


def stop_server(server: subprocess.Popen) -> None:
    if server.poll() is None:
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait()


# --- afterwards: every answer, from the database ----------------------------------------------
def audit(participants: list[LoadBot]) -> dict:
    """Compare what every bot submitted with what the database holds."""
    from django.db.models import Count

    from study.models import GodspeedAnswer, Participant, Trial

    lost, checked = [], 0
    for bot in participants:
        if not bot.code:  # an open-link arrival that got no participant
            lost.append("an arrival got no participant")
            continue
        p = Participant.objects.get(code=bot.code)
        trials = {t.pk: t for t in Trial.objects.filter(participant=p)}
        answers = defaultdict(dict)
        for a in GodspeedAnswer.objects.filter(trial__participant=p):
            answers[a.trial_id][f"{a.scale}__{a.item}"] = a.score
        for key, sent in bot.answers.sent.items():
            checked += 1
            kind, t = key[0], trials.get(key[-1])
            if kind == "demographics":
                ok = {"age": p.age, "sex": p.sex, "robot_experience": p.robot_experience} == sent
            elif kind == "godspeed":
                ok = answers.get(key[1]) == sent
            elif kind == "rate":
                ok = t is not None and all(getattr(t, n) is not None and abs(getattr(t, n) - v) < 1e-9 for n, v in sent.items())
            else:
                ok = t is not None and all(getattr(t, n) == v for n, v in sent.items())
            if not ok:
                lost.append(f"{bot.code} {key}: sent {sent}")
        if p.status != Participant.Status.COMPLETED:
            lost.append(f"{bot.code}: not completed ({p.status}, step {p.step})")
    codes = [b.code for b in participants if b.code]
    # The tables' unique constraints forbid duplicates; count them anyway, from the rows themselves.
    dup_godspeed = (GodspeedAnswer.objects.filter(trial__participant__code__in=codes)
                    .values("trial_id", "scale", "item").annotate(n=Count("id")).filter(n__gt=1).count())
    dup_trials = (Trial.objects.filter(participant__code__in=codes).values("participant_id", "part", "set", "position")
                  .annotate(n=Count("id")).filter(n__gt=1).count())
    return {"answers_checked": checked, "lost": lost, "duplicated": dup_godspeed + dup_trials}


def audit_open_link(participants: list[LoadBot], twins: list[tuple[LoadBot, str]], study: str) -> dict:
    """The open link's promises: every arrival got a participant (none lost), no two share one,
    a doubled arrival got its twin's, and the study holds one participant and one id per arrival."""
    from study.models import ExternalId, Participant

    codes = [b.code for b in participants]
    problems = [f"arrival {i} got no participant" for i, c in enumerate(codes) if not c]
    shared = len(codes) - len(set(codes))
    if shared:
        problems.append(f"{shared} arrivals share a participant")
    for bot, code in twins:
        if code != bot.code:
            problems.append(f"a doubled arrival got {code!r}, its twin {bot.code!r}")
    n_participants = Participant.objects.filter(study__name=study).count()
    n_ids = ExternalId.objects.filter(study__name=study).count()
    if (n_participants, n_ids) != (len(participants), len(participants)):
        problems.append(f"{n_participants} participants and {n_ids} ids for {len(participants)} arrivals")
    print(f"open link: {len(participants)} arrivals, {len(set(c for c in codes if c))} participants, "
          f"{len(twins)} doubled arrivals; {n_participants} participants and {n_ids} ids stored; "
          f"problems: {len(problems)}")
    for line in problems[:10]:
        print("  " + line)
    return {"arrivals": len(participants), "doubled_arrivals": len(twins), "open_link_problems": len(problems)}


# --- --servers: what the servers share ------------------------------------------------------
def _probe(port: int, address: str, public: str) -> LoopbackSession:
    """A client of the server on ``port`` whose address, as the proxy tells it (one trusted hop),
    is ``address``; it names the servers' one public host ``public``."""
    session = LoopbackSession(timeout=30.0)
    session.headers.update({"X-Forwarded-For": address, "X-Forwarded-Proto": "https", "Host": public,
                            "Origin": f"https://{public}", "User-Agent": DESKTOP_AGENT})
    return session


def _guess(port: int, address: str, public: str) -> int:
    """One made-up participant code from ``address`` to the server on ``port``; the status."""
    return _probe(port, address, public).request("GET", f"http://127.0.0.1:{port}/p/{secrets.token_hex(10)}/").status_code


def _failed_login(port: int, address: str, public: str, username: str) -> int:
    """One wrong password for ``username`` from ``address`` on the server on ``port``; the status."""
    session = _probe(port, address, public)
    url = f"http://127.0.0.1:{port}/experimenter/login/"
    form = session.request("GET", url)
    csrf = bots._Page(form.text).value("csrfmiddlewaretoken") or ""
    return session.request("POST", url, data={"csrfmiddlewaretoken": csrf, "username": username,
                                               "password": "not-the-password"},
                           headers={"Referer": f"https://{public}/experimenter/login/"}).status_code


def check_shared_limits(ports: list[int], username: str, guess_limit: int = 20, login_limit: int = 10) -> dict:
    """What one server counts holds on the other (one Redis): ``guess_limit`` unknown codes on the
    first server block the address on the second too; 400 guesses from one address in 40 threads
    spread over both servers get at most ``guess_limit`` 404s; ``login_limit`` wrong passwords on
    the first lock the account out on the second. The addresses are made-up loopback ones in
    X-Forwarded-For (the bots' own address is never blocked)."""
    public = f"127.0.0.1:{ports[0]}"
    first = [_guess(ports[0], "127.0.0.77", public) for _ in range(guess_limit)]
    on_other, on_same = _guess(ports[1], "127.0.0.77", public), _guess(ports[0], "127.0.0.77", public)
    with ThreadPoolExecutor(max_workers=40) as pool:
        spread = list(pool.map(lambda i: _guess(ports[i % len(ports)], "127.0.0.78", public), range(400)))
    logins = [_failed_login(ports[0], "127.0.0.79", public, username) for _ in range(login_limit)]
    locked_other = _failed_login(ports[1], "127.0.0.79", public, username)
    out = {"guesses_404_before_block": first.count(404), "guess_on_other_server": on_other,
           "guess_on_same_server": on_same, "parallel_guesses": len(spread),
           "parallel_guesses_404": spread.count(404), "parallel_guesses_429": spread.count(429),
           "failed_logins_on_first": logins, "login_on_other_server": locked_other}
    out["shared_limits_hold"] = (first.count(404) == guess_limit and on_other == 429 and on_same == 429
                                 and spread.count(404) <= guess_limit and spread.count(404) + spread.count(429) == 400
                                 and locked_other == 429)
    print(f"shared limits: {out['guesses_404_before_block']} unknown codes answered 404 on server 1, then "
          f"{on_other} on server 2 and {on_same} on server 1; 400 parallel guesses over both: "
          f"{out['parallel_guesses_404']} x 404, {out['parallel_guesses_429']} x 429 (limit {guess_limit}); "
          f"{login_limit} wrong passwords on server 1, then the login on server 2 answered {locked_other}: "
          + ("hold" if out["shared_limits_hold"] else "DO NOT hold"))
    return out


def clear_redis(url: str, prefix: str) -> None:
    """Delete the bench's keys (``prefix``) from the shared Redis."""
    import redis

    client = redis.Redis.from_url(url)
    for key in client.scan_iter(f"{prefix}:*"):
        client.delete(key)


def report(stats: Stats, audit_result: dict, wall: float, args, start: float) -> dict:
    everything = np.concatenate([np.asarray(v) for v in stats.latencies.values()]) * 1000
    when, seconds = np.asarray(stats.finished).T
    # Where the slow requests fall: p99 of each quarter of the run (the arrivals are in the first).
    quarters = [seconds[(when - start >= wall * q / 4) & (when - start < wall * (q + 1) / 4)] * 1000 for q in range(4)]
    out = {
        "database": args.database, "participants": args.participants, "speed": args.speed,
        "open_link": bool(getattr(args, "open_link", False)),
        "requests": int(everything.size), "wall_s": round(wall, 1), "requests_per_s": round(everything.size / wall, 1),
        "p50_ms": round(float(np.percentile(everything, 50)), 1), "p99_ms": round(float(np.percentile(everything, 99)), 1),
        "max_ms": round(float(everything.max()), 1), "errors": len(stats.errors),
        "p99_ms_by_quarter": [round(float(np.percentile(q, 99)), 1) if q.size else None for q in quarters],
        "by_kind": {k: {"n": len(v), "p50_ms": round(float(np.percentile(v, 50)) * 1000, 1),
                        "p99_ms": round(float(np.percentile(v, 99)) * 1000, 1)} for k, v in sorted(stats.latencies.items())},
        "answers_checked": audit_result["answers_checked"], "lost": len(audit_result["lost"]),
        "duplicated": audit_result["duplicated"],
        # The machine is shared: what else ran shows in the load average (2 cores here).
        "load_average_1min": round(os.getloadavg()[0], 1), "cores": os.cpu_count(),
    }
    print(f"\n{args.participants} participants at {args.speed:g}x human speed on {args.database}: "
          f"{out['requests']} requests in {out['wall_s']} s ({out['requests_per_s']}/s)")
    print(f"latency p50 {out['p50_ms']} ms, p99 {out['p99_ms']} ms, max {out['max_ms']} ms; errors {out['errors']}"
          f" (load average {out['load_average_1min']} on {out['cores']} cores)")
    print("p99 in each quarter of the run:", ", ".join(f"{q} ms" for q in out["p99_ms_by_quarter"]))
    for kind, s in out["by_kind"].items():
        print(f"  {kind:10s} n={s['n']:6d}  p50 {s['p50_ms']:7.1f} ms  p99 {s['p99_ms']:7.1f} ms")
    print(f"answers checked against the database: {out['answers_checked']}; lost {out['lost']}; duplicated {out['duplicated']}")
    for line in (stats.errors[:10] + audit_result["lost"][:10]):
        print("  " + line)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--participants", type=int, default=100, help="concurrent bot participants")
    parser.add_argument("--speed", type=float, default=10.0, help="times human speed")
    parser.add_argument("--database", choices=["sqlite", "postgres"], default="sqlite", help="scratch database kind")
    parser.add_argument("--postgres", default=os.environ.get("TEST_DATABASE_URL", "postgres://postgres@127.0.0.1:5432/postgres"),
                        help="PostgreSQL server to make the scratch database on")
    parser.add_argument("--checkpoint", default=None, help="generator checkpoint for the library (default: the committed one)")
    parser.add_argument("--workers", type=int, default=None, help="gunicorn workers (default: bin/serve's)")
    parser.add_argument("--threads", type=int, default=None, help="threads per worker (default: bin/serve's)")
    parser.add_argument("--ramp", type=float, default=5.0, help="seconds over which the bots arrive")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bots' answers")
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    parser.add_argument("--open-link", action="store_true",
                        help="no links beforehand: every bot arrives through the study's open link, over --ramp "
                             "seconds as the links-beforehand run does (--ramp 0: all in the same instant)")
    parser.add_argument("--repeat-share", type=float, default=0.1,
                        help="with --open-link: share of arrivals doubled at the same moment (same id; default 0.1)")
    parser.add_argument("--postgres-database", default=None,
                        help="use (and empty) this existing PostgreSQL database on --postgres instead of a scratch one")
    parser.add_argument("--servers", type=int, default=1,
                        help="app servers (bin/serve each, on loopback ports) on one PostgreSQL and one Redis; the "
                             "bots are spread over them and one is killed mid-run (needs --database postgres)")
    parser.add_argument("--kill-after", type=float, default=40.0,
                        help="with --servers 2 or more: seconds into the run at which the last server is killed "
                             "(SIGKILL of its whole process group); 0: none is killed")
    parser.add_argument("--redis", default=os.environ.get("REDIS_URL", "redis://127.0.0.1:6379/0"),
                        help="with --servers: the Redis the servers share (the bench's keys are deleted afterwards)")
    args = parser.parse_args(argv)
    if args.servers > 1 and args.database != "postgres":
        parser.error("--servers 2 or more needs --database postgres: SQLite is a file of one machine")
    # A terminated bench still stops its server and drops its scratch database (finally below).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    scratch = Path(tempfile.mkdtemp(prefix="load_study_"))
    db_env, pg_name = database_env(args.database, args.postgres, scratch, args.postgres_database)
    env = {k: v for k, v in os.environ.items() if k not in ("DATABASE_URL", "SQLITE_PATH")}
    env.update(db_env, DJANGO_SETTINGS_MODULE="config.settings_production", SECRET_KEY=secrets.token_urlsafe(50),
               ALLOWED_HOSTS="127.0.0.1", BEHIND_PROXY="true", STUDY_LOG_LEVEL="WARNING",
               VAR_DIR=str(scratch / "var"))
    prefix = f"load-study-{os.getpid()}"
    if args.servers > 1:
        # One Redis for every server (the limits, lockouts, participant cache), the bench's keys
        # apart; the proxy's one hop names the client (the bots send no X-Forwarded-For).
        env.update(REDIS_URL=args.redis, CACHE_KEY_PREFIX=prefix, CODE_GUESS_PROXY_HOPS="1")
    os.environ.clear()
    os.environ.update(env)
    server = None
    servers: list[subprocess.Popen] = []
    try:
        print("setting up the study (migrate, stimuli, participants) ...", flush=True)
        study_name, codes = setup_study(args.participants, args.checkpoint, args.open_link)
        if args.open_link:
            codes = [""] * args.participants  # each bot learns its code on arrival
        ports, logs = [], []
        for n in range(args.servers):  # one after the other: each bin/serve migrates the database first
            ports.append(_free_port())
            logs.append(scratch / f"server{n + 1}.log")
            servers.append(start_server(env, ports[-1], args.workers, args.threads, logs[-1]))
        server, port, server_log = servers[0], ports[0], logs[0]
        base = f"http://127.0.0.1:{port}"
        shared = check_shared_limits(ports, "load-experimenter") if args.servers > 1 else {}
        stats = Stats()
        master = random.Random(args.seed)
        rotations = [ports[i:] + ports[:i] for i in range(len(ports))]  # bot i: server i % n first, then the others
        participants = [LoadBot(f"http://127.0.0.1:{rotations[i % len(ports)][0]}", code, args.speed, stats,
                                random.Random(master.random()), servers=rotations[i % len(ports)] if len(ports) > 1 else None)
                        for i, code in enumerate(codes)]
        progress = tqdm(total=len(participants), desc="participants done", unit="p")

        ids = [f"{master.getrandbits(96):024x}" for _ in participants]
        twins: list[tuple[LoadBot, str]] = []
        doubled = list(range(int(round(args.repeat_share * len(participants))))) if args.open_link else []
        arrivals = threading.Barrier(len(participants) + len(doubled)) if args.open_link else None

        def arrival_moment(i: int) -> None:
            """Wait for bot i's moment to arrive: all together (a barrier) with ``--ramp 0``, else
            spread over the ramp as the links-beforehand run arrives; a doubled arrival keeps its
            bot's moment, so the two race for one participant."""
            arrivals.wait()
            time.sleep(args.ramp * i / max(1, len(participants)))

        def twin(i: int) -> None:
            """A second arrival with bot i's id, at the same moment; it only arrives."""
            other = LoadBot(participants[i].base, "", args.speed, stats, random.Random(i),
                            servers=participants[i].session.servers or None)
            arrival_moment(i)
            try:
                code = other.arrive(study_name, ids[i])
            except (bots.BotError, requests.RequestException) as exc:
                stats.error(f"doubled arrival {i}: {exc}")
                code = "(none)"
            twins.append((participants[i], code))

        def run(i_bot):
            i, bot = i_bot
            try:
                if args.open_link:
                    arrival_moment(i)
                    bot.arrive(study_name, ids[i])
                else:
                    time.sleep(args.ramp * i / max(1, len(participants)))
                bot.run()
            except (bots.BotError, requests.RequestException) as exc:
                stats.error(f"{bot.code}: stopped: {exc}")
            except Exception as exc:  # a bot bug must not hide the others' figures
                stats.error(f"{bot.code}: {type(exc).__name__}: {exc}")
            progress.update(1)

        killed: dict = {}

        def kill_last() -> None:
            """A crash of the last server mid-run: SIGKILL of its whole process group."""
            time.sleep(args.kill_after)
            victim = servers[-1]
            killed.update(at_s=round(time.monotonic() - start, 1), in_progress=len(participants) - progress.n,
                          cpu_s=server_cpu_seconds(victim) - cpu_start[-1])
            os.killpg(victim.pid, signal.SIGKILL)
            victim.wait()
            print(f"\nkilled server {len(servers)} at {killed['at_s']} s, {killed['in_progress']} participants in progress",
                  flush=True)

        cpu_start = [server_cpu_seconds(s) for s in servers]
        cpu_bench, start = time.process_time(), time.monotonic()
        killer = None
        if args.servers > 1 and args.kill_after > 0:
            killer = threading.Thread(target=kill_last, daemon=True)
            killer.start()
        with ThreadPoolExecutor(max_workers=len(participants) + len(doubled)) as pool:
            extra = [pool.submit(twin, i) for i in doubled]
            list(pool.map(run, enumerate(participants)))
            for f in extra:
                f.result()
        wall = time.monotonic() - start
        if killer is not None:
            killer.join(0)
        alive = [server_cpu_seconds(s) - c for s, c in zip(servers, cpu_start) if s.poll() is None]
        cpu = {"server_cpu_s": round(sum(alive) + killed.get("cpu_s", 0.0), 1),
               "bench_cpu_s": round(time.process_time() - cpu_bench, 1)}
        progress.close()
        for s_ in servers:
            stop_server(s_)
        servers, server = [], None
        from django.db import connections

        connections.close_all()
        figures = report(stats, audit(participants), wall, args, start)
        figures.update(cpu)
        if args.servers > 1:
            by_port: dict[int, int] = defaultdict(int)
            for bot in participants:
                for p_, n_ in bot.session.by_port.items():
                    by_port[p_] += n_
            moved = sum(1 for bot in participants if bot.session.failovers)
            figures.update(shared, servers=args.servers, killed_at_s=killed.get("at_s"),
                           in_progress_at_kill=killed.get("in_progress"), moved_to_other_server=moved,
                           requests_by_server=[by_port.get(p_, 0) for p_ in ports])
            print(f"{args.servers} servers: requests by server {figures['requests_by_server']}; server {args.servers} "
                  f"killed at {killed.get('at_s')} s with {killed.get('in_progress')} participants in progress; "
                  f"{moved} participants moved to another server and finished there")
        if args.open_link:
            figures.update(audit_open_link(participants, twins, study_name))
        print(f"CPU: server {cpu['server_cpu_s']} s ({1000 * cpu['server_cpu_s'] / figures['requests']:.1f} ms a request), "
              f"bench {cpu['bench_cpu_s']} s, in {figures['wall_s']} s of wall time")
        logged = [line for log in logs for line in log.read_text().splitlines() if "Traceback" in line or "ERROR" in line]
        figures["server_errors_logged"] = len(logged)
        print(f"server error log: {len(logged)} errors/tracebacks" + "".join(f"\n  {line}" for line in logged[:5]))
        if args.json:
            Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
        ok = (figures["errors"] == 0 and figures["lost"] == 0 and figures["duplicated"] == 0 and not logged
              and not figures.get("open_link_problems") and figures.get("shared_limits_hold", True))
        print("target (p99 < 200 ms, no error, none lost or duplicated" + (", no shared participant" if args.open_link else "") + "):",
              "met" if ok and figures["p99_ms"] < 200 else "NOT met")
        return 0 if ok else 1
    finally:
        for s_ in servers:
            stop_server(s_)
        if args.servers > 1:
            clear_redis(args.redis, prefix)
        if args.postgres_database:
            from django.db import connections

            connections.close_all()
            reset_schema(db_env["DATABASE_URL"])  # leave your database empty, as it was given
        if pg_name:
            from django.db import connections

            connections.close_all()
            drop_postgres(args.postgres, pg_name)
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
