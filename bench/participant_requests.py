"""Server CPU and database queries of each kind of participant request, in one process.

    python bench/participant_requests.py --participants 5 --database postgres
    python bench/participant_requests.py --participants 5 --database postgres --profile 25

What ``bench/load_study.py`` measures over HTTP under concurrency, without the concurrency: the
production settings (``config.settings_production``: its middleware, the file cache, behind a TLS
proxy), a scratch database with the real stimuli, and ``--participants`` bots of ``study.bots``
taken one after the other through every page by calling Django's WSGI handler in this process
(no sockets, no gunicorn, no other thread). Each bot also sends one heartbeat per page, as the
page does under load. Every request's CPU time (``time.process_time``: this process only, so
the other engineers' work on the machine changes it far less than it changes wall times) and its
queries (``connection.execute_wrapper``) are counted by kind: page, start, submit, animation,
play start, play end, heartbeat. ``--profile N`` also prints, per kind, the N functions with the
most cumulative time (``cProfile``, only while a request runs).

It prints a table of the median and mean CPU ms, the queries per request (mean and the most),
and the requests of each kind; ``--json FILE`` writes the figures too. ``--access-log`` also
times gunicorn's access line for a participant page's request (``config.access_log``): gunicorn's
own logger, the redacting one, and redacting every atom up front (as before the redaction became
lazy), in this process, alternating.
"""
from __future__ import annotations

import argparse
import cProfile
import http.cookies
import io
import json
import os
import pstats
import random
import secrets
import shutil
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from urllib.parse import urlencode, urlsplit

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from study import bots  # noqa: E402  (plain HTTP; needs no Django set-up)

DESKTOP_AGENT = "Mozilla/5.0 (X11; Linux x86_64) AppleWebKit/537.36 (KHTML, like Gecko) Chrome/131.0.0.0 Safari/537.36"
HOST = "127.0.0.1"


class Response:
    """What the bots read of a response (the names of ``requests.Response``)."""

    def __init__(self, status: int, headers: dict[str, str], content: bytes) -> None:
        self.status_code, self.headers, self.content = status, headers, content

    @property
    def text(self) -> str:
        return self.content.decode("utf-8", "replace")

    @property
    def is_redirect(self) -> bool:
        return "Location" in self.headers and self.status_code in (301, 302, 303, 307, 308)

    def json(self):
        return json.loads(self.content)


class Meter:
    """CPU seconds and queries of every request, by kind; a profile per kind when asked."""

    def __init__(self, profile: bool) -> None:
        self.cpu: dict[str, list[float]] = defaultdict(list)
        self.queries: dict[str, list[int]] = defaultdict(list)
        # CPU time, not wall time: waiting for the database process is not this process' work.
        self.profiles: dict[str, cProfile.Profile] = (
            defaultdict(lambda: cProfile.Profile(time.process_time)) if profile else {})
        self.profile = profile
        self.sql: dict[str, list[list[str]]] = defaultdict(list)  # kind -> each request's statements


class WsgiSession:
    """A bot's browser that calls the WSGI application directly: ``request(method, url, data=,
    json=, headers=)`` as ``requests.Session`` has it, with a cookie jar, no redirects followed.
    The request goes through every middleware as gunicorn's would, behind the TLS proxy
    (``X-Forwarded-Proto: https``), so Secure cookies are sent back as a browser sends them."""

    def __init__(self, application, meter: Meter) -> None:
        self.application, self.meter = application, meter
        self.headers: dict[str, str] = {}
        self.cookies: dict[str, str] = {}
        self.kind = ""

    def request(self, method: str, url: str, timeout: float | None = None, allow_redirects: bool = False,
                data: dict | None = None, json: dict | None = None, headers: dict | None = None) -> Response:
        from django.db import connection

        parts = urlsplit(url)
        body, sent = b"", {**self.headers, **(headers or {})}
        if json is not None:
            body, sent["Content-Type"] = _dumps(json), "application/json"
        elif data is not None:
            body, sent["Content-Type"] = urlencode(data).encode(), "application/x-www-form-urlencoded"
        if self.cookies:
            sent["Cookie"] = "; ".join(f"{k}={v}" for k, v in self.cookies.items())
        environ = {
            "REQUEST_METHOD": method, "PATH_INFO": parts.path, "QUERY_STRING": parts.query, "SCRIPT_NAME": "",
            "SERVER_NAME": HOST, "SERVER_PORT": "8000", "SERVER_PROTOCOL": "HTTP/1.1", "REMOTE_ADDR": HOST,
            "wsgi.url_scheme": "http", "wsgi.input": io.BytesIO(body), "wsgi.errors": sys.stderr,
            "wsgi.multithread": True, "wsgi.multiprocess": True, "wsgi.run_once": False, "wsgi.version": (1, 0),
            "CONTENT_LENGTH": str(len(body)), "HTTP_HOST": f"{HOST}:8000",
        }
        for name, value in sent.items():
            key = name.upper().replace("-", "_")
            environ[key if key in ("CONTENT_TYPE",) else f"HTTP_{key}"] = value
        captured: dict = {}

        def start_response(status: str, response_headers: list, exc_info=None):
            captured["status"], captured["headers"] = int(status.split(" ", 1)[0]), response_headers

        statements: list[str] = []

        def counting(execute, sql, params, many, context):
            statements.append(sql)
            return execute(sql, params, many, context)

        kind = self.kind
        profile = self.meter.profiles[kind] if self.meter.profile else None
        with connection.execute_wrapper(counting):
            start = time.process_time()
            if profile is not None:
                profile.enable()
            result = self.application(environ, start_response)
            content = b"".join(result)
            if hasattr(result, "close"):
                result.close()  # request_finished: what Django does after each response (closes old connections)
            if profile is not None:
                profile.disable()
            cpu = time.process_time() - start
        self.meter.cpu[kind].append(cpu)
        self.meter.queries[kind].append(len(statements))
        self.meter.sql[kind].append(statements)
        response_headers = {}
        for name, value in captured["headers"]:
            if name.lower() == "set-cookie":
                for cookie, morsel in http.cookies.SimpleCookie(value).items():
                    if morsel["max-age"] == "0":
                        self.cookies.pop(cookie, None)
                    else:
                        self.cookies[cookie] = morsel.value
            response_headers[name] = value
        return Response(captured["status"], response_headers, content)


def _dumps(body) -> bytes:
    return json.dumps(body).encode()


def kind_of(label: str) -> str:
    """The kind a bot's request label counts under: ``submit godspeed`` is a submit; the two
    play reports stay apart (a start writes a play, an end updates one)."""
    return label if label.startswith("play") else label.split(" ")[0]


class MeteredBot(bots._Bot):
    """``study.bots``' participant on a ``WsgiSession``: no waiting, one heartbeat after each page."""

    def __init__(self, code: str, application, meter: Meter, rng: random.Random) -> None:
        base = f"http://{HOST}:8000"
        super().__init__(base, code, bots.Answers(rng), speed=None, timeout=30.0)
        self.session = WsgiSession(application, meter)
        https = f"https://{HOST}:8000"
        self.referer = f"{https}/p/{code}/"
        self.session.headers.update({"X-Forwarded-Proto": "https", "Origin": https, "User-Agent": DESKTOP_AGENT})
        self.csrf = ""

    def request(self, label: str, method: str, url: str, **kwargs):
        self.session.kind = kind_of(label)
        return super().request(label, method, url, **kwargs)

    def page(self):
        page = super().page()
        self.csrf = page.value("csrfmiddlewaretoken") or self.csrf
        if page.main.get("data-heartbeat-url") and page.main.get("data-step", "") != "":
            self.post_json("heartbeat", self.url + "heartbeat/", {}, self.csrf)
        return page


def access_log_cost(rounds: int = 5, lines: int = 5000) -> dict[str, float]:
    """Microseconds of CPU per access line (best of ``rounds``) of gunicorn's ``Logger``, the
    project's ``RedactingLogger``, and the same with every atom redacted before formatting (the
    earlier ``RedactingLogger.atoms``), for a participant page's request and response, written to
    /dev/null as the load bench's server writes them."""
    import datetime
    from types import SimpleNamespace

    from gunicorn.config import Config
    from gunicorn.glogging import Logger

    from config.access_log import RedactingLogger, redact, redact_query_string

    class EagerLogger(Logger):
        def atoms(self, resp, req, environ, request_time):
            atoms = super().atoms(resp, req, environ, request_time)
            path = environ.get("PATH_INFO") or "/"
            for key, value in atoms.items():
                if isinstance(value, str) and "=" in value:
                    atoms[key] = redact_query_string(value, path) if key in ("q", "{query_string}e") else redact(value)
            return atoms

    cfg = Config()
    cfg.set("accesslog", "/dev/null")
    cookie = "csrftoken=" + "x" * 32 + "; rebl_resume_1=" + "c" * 20 + ":1xfhgL:" + "s" * 43
    path = "/p/" + "c" * 20 + "/"
    headers = [("HOST", f"{HOST}:8000"), ("COOKIE", cookie), ("USER-AGENT", DESKTOP_AGENT),
               ("REFERER", f"https://{HOST}:8000{path}"), ("X-FORWARDED-PROTO", "https"),
               ("ORIGIN", f"https://{HOST}:8000")]
    environ = {"REQUEST_METHOD": "GET", "RAW_URI": path, "SERVER_PROTOCOL": "HTTP/1.1", "PATH_INFO": path,
               "QUERY_STRING": "", "REMOTE_ADDR": HOST, "SERVER_NAME": HOST, "SERVER_PORT": "8000",
               "SCRIPT_NAME": "", "wsgi.url_scheme": "http",
               **{"HTTP_" + k.replace("-", "_"): v for k, v in headers}}
    resp = SimpleNamespace(status="200 OK", sent=9000, headers=[
        ("Content-Type", "text/html; charset=utf-8"),
        ("Cache-Control", "max-age=0, no-cache, no-store, must-revalidate, private"),
        ("Content-Security-Policy", "default-src 'self'; script-src 'self' 'nonce-" + "n" * 22 + "'"),
        ("Set-Cookie", "csrftoken=" + "x" * 32 + "; expires=Mon, 20 Dec 2027 17:00:00 GMT; Max-Age=31449600; "
                       "Path=/; SameSite=Lax; Secure")])
    req = SimpleNamespace(headers=headers)
    took = datetime.timedelta(milliseconds=5)
    loggers = {"gunicorn": Logger(cfg), "redacting": RedactingLogger(cfg), "redacting every atom": EagerLogger(cfg)}
    best = {name: float("inf") for name in loggers}
    for _ in range(rounds):
        for name, logger in loggers.items():
            start = time.process_time()
            for _ in range(lines):
                logger.access(resp, req, environ, took)
            best[name] = min(best[name], (time.process_time() - start) / lines * 1e6)
    print(f"\naccess line, us of CPU (best of {rounds} rounds of {lines}): "
          + ", ".join(f"{name} {us:.1f}" for name, us in best.items()))
    return {name: round(us, 1) for name, us in best.items()}


def setup(participants: int, database: str, postgres: str, scratch: Path) -> tuple[list[str], str | None]:
    """The production settings on a scratch database with the real stimuli and ``participants``
    links; returns their codes and the PostgreSQL database's name (to drop), if any."""
    import load_study  # bench/load_study.py: the same scratch database and study as the load bench

    db_env, pg_name = load_study.database_env(database, postgres, scratch)
    os.environ.pop("DATABASE_URL", None)
    os.environ.pop("SQLITE_PATH", None)
    os.environ.update(db_env, DJANGO_SETTINGS_MODULE="config.settings_production", SECRET_KEY=secrets.token_urlsafe(50),
                      ALLOWED_HOSTS=HOST, BEHIND_PROXY="true", STUDY_LOG_LEVEL="WARNING", VAR_DIR=str(scratch / "var"))
    _study, codes = load_study.setup_study(participants, None)
    from django.core.management import call_command

    call_command("compile_translations", verbosity=0)
    call_command("collectstatic", interactive=False, verbosity=0)  # the hashed names the pages link
    return codes, pg_name


def report(meter: Meter, top: int, sort: str = "cumulative", show_sql: int = 0) -> dict:
    kinds = ["page", "start", "submit", "animation", "play start", "play end", "heartbeat"]
    kinds += [k for k in meter.cpu if k not in kinds]
    out = {}
    print(f"\n{'kind':11s} {'n':>5s} {'CPU ms p50':>11s} {'mean':>7s} {'queries mean':>13s} {'max':>4s}")
    total_cpu = total_n = 0
    for kind in kinds:
        if kind not in meter.cpu:
            continue
        cpu, queries = meter.cpu[kind], meter.queries[kind]
        out[kind] = {"n": len(cpu), "cpu_ms_p50": round(1000 * statistics.median(cpu), 3),
                     "cpu_ms_mean": round(1000 * statistics.fmean(cpu), 3),
                     "queries_mean": round(statistics.fmean(queries), 2), "queries_max": max(queries)}
        total_cpu += sum(cpu)
        total_n += len(cpu)
        s = out[kind]
        print(f"{kind:11s} {s['n']:5d} {s['cpu_ms_p50']:11.2f} {s['cpu_ms_mean']:7.2f} {s['queries_mean']:13.2f} "
              f"{s['queries_max']:4d}")
    out["all"] = {"n": total_n, "cpu_ms_mean": round(1000 * total_cpu / total_n, 3),
                  "queries": sum(sum(q) for q in meter.queries.values())}
    print(f"{'all':11s} {total_n:5d} {'':11s} {out['all']['cpu_ms_mean']:7.2f} "
          f"{out['all']['queries'] / total_n:13.2f}")
    if show_sql:
        for kind in kinds:
            for i, statements in enumerate(meter.sql.get(kind, [])[:show_sql]):
                print(f"\n--- {kind} request {i + 1}: {len(statements)} queries ---")
                print("\n".join(f"  {sql[:160]}" for sql in statements))
    for kind, profile in meter.profiles.items():
        stream = io.StringIO()
        pstats.Stats(profile, stream=stream).sort_stats(sort).print_stats(top)
        print(f"\n--- profile of {kind} requests ({len(meter.cpu[kind])}) ---")
        print("\n".join(stream.getvalue().splitlines()[6:]))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--participants", type=int, default=5, help="bots taken through the study, one after the other")
    parser.add_argument("--database", choices=["sqlite", "postgres"], default="postgres", help="scratch database kind")
    parser.add_argument("--postgres", default=os.environ.get("TEST_DATABASE_URL", "postgres://postgres@127.0.0.1:5432/postgres"),
                        help="PostgreSQL server to make the scratch database on")
    parser.add_argument("--warm", type=int, default=1,
                        help="bots run first and not counted (a worker's first requests load templates and caches)")
    parser.add_argument("--profile", type=int, default=0, metavar="N",
                        help="print the N functions with the most cumulative time per kind of request")
    parser.add_argument("--sort", choices=["cumulative", "tottime"], default="cumulative",
                        help="order of the profile's functions: cumulative or own time")
    parser.add_argument("--show-sql", type=int, default=0, metavar="N",
                        help="print the statements of the first N counted requests of each kind")
    parser.add_argument("--access-log", action="store_true",
                        help="also time gunicorn's access line: its own logger, the redacting one, every atom redacted")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bots' answers")
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    if args.participants < 1 or args.warm < 0:
        parser.error("--participants must be at least 1 and --warm at least 0")

    import load_study

    scratch = Path(tempfile.mkdtemp(prefix="participant_requests_"))
    pg_name = None
    try:
        print("setting up the study (migrate, stimuli, participants) ...", flush=True)
        codes, pg_name = setup(args.participants + args.warm, args.database, args.postgres, scratch)
        from django.core.handlers.wsgi import WSGIHandler

        application = WSGIHandler()
        rng = random.Random(args.seed)
        warm, counted = Meter(False), Meter(args.profile > 0)
        for i, code in enumerate(codes):
            meter = warm if i < args.warm else counted
            MeteredBot(code, application, meter, random.Random(rng.random())).run()
        figures = report(counted, args.profile, args.sort, args.show_sql)
        if args.access_log:
            figures["access_line_us"] = access_log_cost()
        figures.update(database=args.database, participants=args.participants,
                       load_average_1min=round(os.getloadavg()[0], 1), cores=os.cpu_count())
        print(f"\n{args.participants} participants on {args.database}; load average {figures['load_average_1min']} "
              f"on {figures['cores']} cores")
        if args.json:
            Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
        return 0
    finally:
        from django.db import connections

        connections.close_all()
        if pg_name:
            load_study.drop_postgres(args.postgres, pg_name)
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
