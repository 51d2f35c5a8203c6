"""The load bench's bot does what the participant page does (bench/load_study.py)."""
from __future__ import annotations

import importlib.util
import random
import sys
from pathlib import Path

import pytest

from study import bots

BENCH = Path(__file__).resolve().parents[2] / "bench" / "load_study.py"


@pytest.fixture(scope="module")
def load_study():
    spec = importlib.util.spec_from_file_location("load_study", BENCH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


class FakeTime:
    """A clock that moves only when the bot sleeps."""

    def __init__(self) -> None:
        self.now = 0.0

    def monotonic(self) -> float:
        return self.now

    perf_counter = monotonic

    def sleep(self, seconds: float) -> None:
        self.now += seconds


def test_the_bots_heartbeat_follows_the_page(load_study, monkeypatch):
    """As participant.js: a 20 s interval from each page load (none on a page without a step),
    and no heartbeat at a tick that follows a play report; at 10 x speed, in seconds of the
    bench's clock."""
    clock, sent = FakeTime(), []
    monkeypatch.setattr(load_study, "time", clock)
    monkeypatch.setattr(bots._Bot, "post_json", lambda self, label, url, body, csrf: sent.append((label, clock.now)) or {})
    bot = load_study.LoadBot("http://127.0.0.1:1", "code", 10.0, load_study.Stats(), random.Random(0))
    step_page = {"data-heartbeat-url": "/p/code/heartbeat/", "data-step": "4"}

    bot.start_heartbeat(step_page)  # an idle page: a beat every 2 s
    bot.wait(45)
    assert sent == [("heartbeat", 2.0), ("heartbeat", 4.0)]

    sent.clear()
    bot.start_heartbeat(step_page)  # the next page loads at 4.5 s and reports a play
    bot.post_json("play start", "/p/code/play/", {}, "csrf")
    bot.wait(45)  # ticks at 6.5 s (after the report: none) and 8.5 s (idle: a beat)
    assert [label for label, _ in sent] == ["play start", "heartbeat"] and sent[1][1] == pytest.approx(8.5)

    sent.clear()
    bot.start_heartbeat({"data-heartbeat-url": "/p/code/heartbeat/", "data-step": ""})  # the welcome page
    bot.wait(60)
    assert sent == []


@pytest.mark.django_db(transaction=True)
def test_the_bots_open_link_arrival_enrols_once_and_resumes(load_study, live_server, study):
    """--open-link: a bot arrives as a browser does (device check page, its posted result) and
    learns its code; the same id again lands on the same participant, and no other is made."""
    from study.models import Participant

    study.open_link, study.participant_cap = True, 3
    study.save()
    pid = "0123456789abcdef01234567"
    def plain_http_bot(seed: int):
        b = load_study.LoadBot(live_server.url, "", 10.0, load_study.Stats(), random.Random(seed))
        b.session.headers.pop("Origin")  # the test server is plain HTTP, not behind the bench's proxy
        return b

    bot = plain_http_bot(0)
    code = bot.arrive(study.name, pid)
    assert bot.url == f"{live_server.url}/p/{code}/" and Participant.objects.get(code=code).study == study
    again = plain_http_bot(1)
    assert again.arrive(study.name, pid) == code and Participant.objects.count() == 1


def test_the_bots_session_moves_to_the_other_server_when_its_own_dies(load_study):
    """--servers: a bot's requests go to its own server; when that one stops answering (its
    socket closed, as a killed server's), the same request goes to the next server and the bot
    stays there, naming the first server's public host all along (as behind a load balancer)."""
    import http.server
    import threading

    seen: list[tuple[int, str]] = []

    class Answer(http.server.BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def do_GET(self):
            seen.append((self.server.server_port, self.headers["Host"]))
            self.send_response(200)
            self.send_header("Content-Length", "2")
            self.end_headers()
            self.wfile.write(b"ok")

        def log_message(self, *args):
            pass

    servers = [http.server.ThreadingHTTPServer(("127.0.0.1", 0), Answer) for _ in range(2)]
    for s in servers:
        threading.Thread(target=s.serve_forever, daemon=True).start()
    ports = [s.server_port for s in servers]
    session = load_study.LoopbackSession(timeout=5.0, servers=list(ports))
    url = f"http://127.0.0.1:{ports[0]}/p/x/"
    assert session.request("GET", url).status_code == 200
    servers[0].shutdown()
    servers[0].server_close()
    if session.connection is not None and session.connection.sock is not None:
        session.connection.sock.close()  # the killed server's end of the keep-alive connection is gone too
        session.connection.sock = None
    assert session.request("GET", url).status_code == 200
    assert session.request("GET", url).status_code == 200
    servers[1].shutdown()
    servers[1].server_close()
    assert [p for p, _ in seen] == [ports[0], ports[1], ports[1]]
    assert {h for _, h in seen} == {f"127.0.0.1:{ports[0]}"}
    assert session.failovers == 1 and session.servers[0] == ports[1]
