"""Test play is no port scanner (issue 21): an address outside ROBOT_ALLOWED_NETWORKS, a closed
port, a filtered one and a silent one answer the dashboard, the test play and the twin view
alike, in text and in time. Every address is on loopback; the refused one (127.0.0.2) lies
outside the allow-list of 127.0.0.1/32 and is never dialled."""
from __future__ import annotations

import socket
import threading
import time

import pytest

from study.lab import plays, views as lab_views
from study.lab.plays import UNREACHABLE
from tests.study.experimenter_helpers import login_client
from tests.study.factories import create_stimuli, create_study

pytestmark = pytest.mark.django_db
TIMEOUT = 1.0  # ROBOT_CONNECT_TIMEOUT here: short, so the four probes take seconds, not 20
SLACK = 0.6  # scheduling on a shared two-core machine; the unpadded spread was 0.15 s to 5.1 s


class Silent:
    """A listening port on 127.0.0.1 that accepts connections and never says a word."""

    def __init__(self) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]
        self.held: list[socket.socket] = []
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while self.running:
            try:
                conn, _ = self.sock.accept()
            except (socket.timeout, OSError):
                continue
            self.held.append(conn)

    def close(self) -> None:
        self.running = False
        self.thread.join(2)
        for conn in self.held:
            conn.close()
        self.sock.close()


class Filtered:
    """A port on 127.0.0.1 that drops connection attempts as a firewall does: a listening socket
    whose accept queue (backlog 0) is held full, so the kernel answers no further SYN."""

    def __init__(self) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(0)
        self.port = self.sock.getsockname()[1]
        self.filler = socket.create_connection(("127.0.0.1", self.port), timeout=1)

    def close(self) -> None:
        self.filler.close()
        self.sock.close()


def closed_port() -> int:
    """A loopback port where nothing listens (bound, then let go)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def probes(settings):
    settings.ROBOT_ALLOWED_NETWORKS = ["127.0.0.1/32"]
    settings.ROBOT_CONNECT_TIMEOUT = TIMEOUT
    silent, filtered = Silent(), Filtered()
    addresses = {"refused": "tcp://127.0.0.2:9559", "closed": f"tcp://127.0.0.1:{closed_port()}",
                 "filtered": f"tcp://127.0.0.1:{filtered.port}", "silent": f"tcp://127.0.0.1:{silent.port}"}
    yield addresses
    silent.close()
    filtered.close()
    for address in list(plays._robots):
        plays.forget_robot(address)
    lab_views._twins.clear()


def timed(call) -> tuple[float, object]:
    started = time.monotonic()
    result = call()
    return time.monotonic() - started, result


def test_refused_closed_filtered_and_silent_addresses_answer_a_test_play_alike(probes):
    """The test play's answer is the same text for all four, and each takes the connect timeout
    (no sooner, and within the slack of the others), so neither tells what listens where."""
    from django.core.cache import cache

    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    for kind, address in probes.items():
        create_study(kind, owner_name="alice", robot_address=address)
    alice = login_client("alice")
    answers, times = {}, {}
    for _round in ("warm-up: the first requests load code and stimuli", "measured"):
        for kind in probes:
            times[kind], response = timed(lambda: alice.post(f"/experimenter/{kind}/robot/test-play/",
                                                             {"animation": ""}))
            answers[kind] = response.json()
            cache.clear()  # no cached status between probes
    assert {a["reason"] for a in answers.values()} == {UNREACHABLE}, answers
    assert all(not a["ok"] and not a["busy"] for a in answers.values())
    assert min(times.values()) >= TIMEOUT, times
    assert max(times.values()) - min(times.values()) < SLACK, times


def test_the_dashboard_and_twin_view_answer_alike_too(probes):
    """The dashboard's robot panel and the twin view's state say the same of all four addresses,
    in the connect timeout (the twin view's own, 1 s) each."""
    from django.core.cache import cache

    for kind, address in probes.items():
        create_study(kind, owner_name="alice", robot_address=address)
    alice = login_client("alice")
    seen, times = {}, {}
    for _round in ("warm-up: the first requests load code", "measured"):
        for kind, address in probes.items():
            t_dash, dash = timed(lambda: alice.get(f"/experimenter/{kind}/dashboard.json").json()["robot"])
            t_twin, twin = timed(lambda: alice.get("/robot/twin/state.json", {"robot": address}).json())
            seen[kind] = (dash["ok"], dash["detail"], twin["connected"], twin["detail"])
            times[kind] = (t_dash, t_twin)
            cache.clear()
            lab_views._twins.clear()  # the twin view keeps its robot objects: dial afresh
    assert set(seen.values()) == {(False, UNREACHABLE, False, UNREACHABLE)}, seen
    for column in (0, 1):
        durations = [t[column] for t in times.values()]
        assert min(durations) >= TIMEOUT and max(durations) - min(durations) < SLACK, times


def test_an_address_outside_the_allow_list_is_never_dialled(probes):
    """A listener on 127.0.0.2 (outside 127.0.0.1/32) gets no connection from a test play or a
    dashboard poll, though their answers take as long as a connect that fails."""
    from django.core.cache import cache

    listener = socket.socket()
    listener.bind(("127.0.0.2", 0))
    listener.listen(1)
    listener.settimeout(0.05)
    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    create_study("outside", owner_name="alice", robot_address=f"tcp://127.0.0.2:{listener.getsockname()[1]}")
    alice = login_client("alice")
    try:
        elapsed, played = timed(lambda: alice.post("/experimenter/outside/robot/test-play/", {"animation": ""}).json())
        assert played["reason"] == UNREACHABLE and elapsed >= TIMEOUT
        cache.clear()
        assert alice.get("/experimenter/outside/dashboard.json").json()["robot"]["detail"] == UNREACHABLE
        with pytest.raises(socket.timeout):
            listener.accept()
    finally:
        listener.close()
