"""Load on the production server: N concurrent bot participants at ten times human speed.

    python bench/load_study.py --participants 100 --database sqlite
    python bench/load_study.py --participants 100 --database postgres
    python bench/load_study.py --open-link [--database postgres --postgres-database NAME]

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

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.headers: dict[str, str] = {}
        self.cookies: dict[str, str] = {}
        self.connection: http.client.HTTPConnection | None = None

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
        if self.cookies:
            sent["Cookie"] = "; ".join(f"{k}={v}" for k, v in self.cookies.items())
        start = time.perf_counter()
        try:
            c = self._connection(parts.hostname, parts.port)
            c.request(method, parts.path + (f"?{parts.query}" if parts.query else ""), body=body, headers=sent)
            r = c.getresponse()
            content = r.read()
        except (OSError, http.client.HTTPException) as exc:
            if self.connection is not None:
                self.connection.close()
            raise requests.ConnectionError(f"{type(exc).__name__}: {exc}") from exc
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

    def __init__(self, base: str, code: str, speed: float, stats: Stats, rng: random.Random):
        super().__init__(base, code, RecordingAnswers(rng), speed, timeout=30.0)
        self.stats, self.rng, self.code = stats, rng, code
        self.https_origin = "https://" + base.split("://", 1)[1]
        self.session = LoopbackSession(timeout=30.0)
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


def start_server(env: dict, port: int, workers: int | None, threads: int | None, log: Path) -> subprocess.Popen:
    """``bin/serve`` on ``port``; its error log goes to ``log`` (a pipe nobody reads would fill
    and stall the workers)."""
    env = {**env, "BIND": f"127.0.0.1:{port}", "ACCESS_LOG": "/dev/null"}
    if workers:
        env["WEB_CONCURRENCY"] = str(workers)
    if threads:
        env["THREADS"] = str(threads)
    with log.open("w") as sink:
        server = subprocess.Popen(["bash", str(ROOT / "bin" / "serve")], cwd=ROOT, env=env, start_new_session=True,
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
    args = parser.parse_args(argv)
    # A terminated bench still stops its server and drops its scratch database (finally below).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    scratch = Path(tempfile.mkdtemp(prefix="load_study_"))
    db_env, pg_name = database_env(args.database, args.postgres, scratch, args.postgres_database)
    env = {k: v for k, v in os.environ.items() if k not in ("DATABASE_URL", "SQLITE_PATH")}
    env.update(db_env, DJANGO_SETTINGS_MODULE="config.settings_production", SECRET_KEY=secrets.token_urlsafe(50),
               ALLOWED_HOSTS="127.0.0.1", BEHIND_PROXY="true", STUDY_LOG_LEVEL="WARNING",
               VAR_DIR=str(scratch / "var"))
    os.environ.clear()
    os.environ.update(env)
    server = None
    try:
        print("setting up the study (migrate, stimuli, participants) ...", flush=True)
        study_name, codes = setup_study(args.participants, args.checkpoint, args.open_link)
        if args.open_link:
            codes = [""] * args.participants  # each bot learns its code on arrival
        port = _free_port()
        server_log = scratch / "server.log"
        server = start_server(env, port, args.workers, args.threads, server_log)
        base = f"http://127.0.0.1:{port}"
        stats = Stats()
        master = random.Random(args.seed)
        participants = [LoadBot(base, code, args.speed, stats, random.Random(master.random())) for code in codes]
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
            other = LoadBot(base, "", args.speed, stats, random.Random(i))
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

        cpu_server, cpu_bench, start = server_cpu_seconds(server), time.process_time(), time.monotonic()
        with ThreadPoolExecutor(max_workers=len(participants) + len(doubled)) as pool:
            extra = [pool.submit(twin, i) for i in doubled]
            list(pool.map(run, enumerate(participants)))
            for f in extra:
                f.result()
        wall = time.monotonic() - start
        cpu = {"server_cpu_s": round(server_cpu_seconds(server) - cpu_server, 1),
               "bench_cpu_s": round(time.process_time() - cpu_bench, 1)}
        progress.close()
        stop_server(server)
        server = None
        from django.db import connections

        connections.close_all()
        figures = report(stats, audit(participants), wall, args, start)
        figures.update(cpu)
        if args.open_link:
            figures.update(audit_open_link(participants, twins, study_name))
        print(f"CPU: server {cpu['server_cpu_s']} s ({1000 * cpu['server_cpu_s'] / figures['requests']:.1f} ms a request), "
              f"bench {cpu['bench_cpu_s']} s, in {figures['wall_s']} s of wall time")
        logged = [line for line in server_log.read_text().splitlines() if "Traceback" in line or "ERROR" in line]
        figures["server_errors_logged"] = len(logged)
        print(f"server error log: {len(logged)} errors/tracebacks" + "".join(f"\n  {line}" for line in logged[:5]))
        if args.json:
            Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
        ok = (figures["errors"] == 0 and figures["lost"] == 0 and figures["duplicated"] == 0 and not logged
              and not figures.get("open_link_problems"))
        print("target (p99 < 200 ms, no error, none lost or duplicated" + (", no shared participant" if args.open_link else "") + "):",
              "met" if ok and figures["p99_ms"] < 200 else "NOT met")
        return 0 if ok else 1
    finally:
        if server is not None:
            stop_server(server)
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
