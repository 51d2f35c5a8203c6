"""More than one app server (issue 21): the shared cache and its counters.

With ``REDIS_URL`` the production settings use Django's own RedisCache for the code-guess limit,
django-axes' lockout counters and the participant cache; file and database caches stay the
single-machine defaults. Counters are atomic on Redis and on the file cache, their window is the
documented one, and parallel guesses never get more 404s than the limit. The Redis tests use the
machine's Redis on loopback under a key prefix of their own."""
from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import pytest
from django.core.cache import caches
from django.http import Http404, HttpResponse
from django.test import RequestFactory, override_settings

from study.participant import cache as participant_cache
from study.security import counters, ratelimit

ROOT = Path(__file__).resolve().parents[2]
REDIS_URL = os.environ.get("TEST_REDIS_URL", "redis://127.0.0.1:6379/0")


def redis_up() -> bool:
    try:
        import redis

        return bool(redis.Redis.from_url(REDIS_URL, socket_timeout=1).ping())
    except Exception:
        return False


@pytest.fixture
def redis_cache():
    """The default cache on the machine's Redis, under a prefix of this test's own (deleted after)."""
    if not redis_up():
        pytest.skip(f"no Redis at {REDIS_URL} (start it: redis-server --daemonize yes)")
    prefix = f"test-{uuid.uuid4().hex}"
    with override_settings(CACHES={"default": {"BACKEND": "django.core.cache.backends.redis.RedisCache",
                                               "LOCATION": REDIS_URL, "KEY_PREFIX": prefix}}):
        yield caches["default"]
        import redis

        client = redis.Redis.from_url(REDIS_URL)
        for key in client.scan_iter(f"{prefix}:*"):
            client.delete(key)


@pytest.fixture
def file_cache(tmp_path, settings):
    settings.VAR_DIR = tmp_path / "var"
    with override_settings(CACHES={"default": {"BACKEND": "django.core.cache.backends.filebased.FileBasedCache",
                                               "LOCATION": str(tmp_path / "cache")}}):
        caches["default"].clear()
        yield caches["default"]


def production_caches(**env: str) -> dict:
    """CACHES and AXES_HANDLER of config.settings_production under ``env`` (a fresh process)."""
    code = ("import json, config.settings_production as s; "
            "print(json.dumps({'backend': s.CACHES['default']['BACKEND'], 'location': s.CACHES['default']['LOCATION'], "
            "'axes': getattr(s, 'AXES_HANDLER', 'database')}))")
    base = {k: v for k, v in os.environ.items() if k not in ("REDIS_URL", "CACHE_BACKEND")}
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60,
                         env={**base, "SECRET_KEY": "k" * 60, **env})
    if out.returncode:
        return {"error": out.stderr.strip().splitlines()[-1]}
    return json.loads(out.stdout)


def test_redis_url_puts_the_limits_lockouts_and_participant_cache_on_redis():
    """REDIS_URL set: the default cache is Django's RedisCache at that address and django-axes
    counts failed logins in it; unset, the file cache stays the default (database on request);
    REDIS_URL beside another CACHE_BACKEND is refused, naming both."""
    assert production_caches(REDIS_URL="redis://10.1.2.3:6379/2") == {
        "backend": "django.core.cache.backends.redis.RedisCache", "location": "redis://10.1.2.3:6379/2",
        "axes": "axes.handlers.cache.AxesCacheHandler"}
    assert production_caches()["backend"] == "django.core.cache.backends.filebased.FileBasedCache"
    assert production_caches()["axes"] == "database"
    assert production_caches(CACHE_BACKEND="database")["backend"] == "django.core.cache.backends.db.DatabaseCache"
    refused = production_caches(REDIS_URL="redis://127.0.0.1:6379/0", CACHE_BACKEND="file")["error"]
    assert "REDIS_URL" in refused and "CACHE_BACKEND" in refused
    assert "REDIS_URL" in production_caches(CACHE_BACKEND="redis")["error"]


def hammer(n_threads: int, per_thread: int, fn) -> list:
    barrier, out, lock = threading.Barrier(n_threads), [], threading.Lock()

    def go() -> None:
        barrier.wait()
        got = [fn() for _ in range(per_thread)]
        with lock:
            out.extend(got)

    threads = [threading.Thread(target=go) for _ in range(n_threads)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    return out


def test_redis_counts_parallel_hits_exactly_with_the_window_set_once(redis_cache):
    """40 threads hitting one counter 25 times each on Redis get the counts 1..1000, each once;
    the key expires with the window set at the first hit, not renewed by later hits."""
    got = hammer(40, 25, lambda: counters.hit("study:test-counter", 600))
    assert sorted(got) == list(range(1, 1001))
    assert counters.count("study:test-counter") == 1000
    import redis

    ttl = redis.Redis.from_url(REDIS_URL).ttl(redis_cache.make_key("study:test-counter"))
    assert 590 <= ttl <= 600


def test_the_file_cache_counts_parallel_hits_exactly(file_cache):
    """On the file cache (one machine), 40 threads and then 4 processes hitting one counter lose no
    count: the hits get 1..N, each once."""
    got = hammer(40, 10, lambda: counters.hit("study:test-counter", 600))
    assert sorted(got) == list(range(1, 401))
    context = multiprocessing.get_context("fork")
    with context.Pool(4) as pool:
        more = pool.map(_hit_many, [50] * 4)
    assert sorted(got + [c for batch in more for c in batch]) == list(range(1, 601))


def _hit_many(n: int) -> list[int]:
    return [counters.hit("study:test-counter", 600) for _ in range(n)]


@pytest.mark.parametrize("backend", ["file_cache", "redis_cache"])
def test_the_guess_window_is_the_documented_one_from_the_first_miss(backend, request, settings):
    """A guesser's window is CODE_GUESS_WINDOW from the first miss: later misses do not move its
    end (the file cache's incr used to restart it), and when it ends the count starts afresh."""
    request.getfixturevalue(backend)
    settings.CODE_GUESS_WINDOW = 2
    assert ratelimit.record_miss("127.0.0.9") == 1
    time.sleep(1.2)
    assert ratelimit.record_miss("127.0.0.9") == 2
    time.sleep(1.3)  # 2.5 s after the first miss: the window has ended, 1.3 s after the last
    assert ratelimit.guesses("127.0.0.9") == 0
    assert ratelimit.record_miss("127.0.0.9") == 1


@pytest.mark.parametrize("backend", [None, "file_cache", "redis_cache"])
def test_parallel_guesses_get_no_more_404s_than_the_limit(backend, request, settings, monkeypatch):
    """1000 unknown codes from one address in 40 threads at once (the tests' local-memory cache,
    the file cache, Redis): exactly CODE_GUESS_LIMIT (20) are answered 404, every other one 429."""
    if backend:
        request.getfixturevalue(backend)
    else:
        caches["default"].clear()
    settings.CODE_GUESS_LIMIT = 20
    monkeypatch.setattr(ratelimit, "_known", lambda code: False)  # no participant has any code tried

    @ratelimit.limit_code_guesses
    def page(request, code):
        if code == "never":
            return HttpResponse("?")
        raise Http404("no such participant")

    factory = RequestFactory()

    def guess() -> int:
        try:
            return page(factory.get("/p/x/", REMOTE_ADDR="127.0.0.8"), code=uuid.uuid4().hex[:20]).status_code
        except Http404:
            return 404

    got = hammer(40, 25, guess)
    assert got.count(404) == 20 and got.count(429) == 980


@pytest.mark.django_db
def test_a_new_server_takes_a_participants_unchanging_part_from_the_shared_cache(participant, django_assert_num_queries):
    """A worker that has not served the participant (another app server, or one a load balancer
    moved them to) reads their plan, trials and stimuli from the shared cache, not the database,
    and gets what the first worker read."""
    caches["default"].clear()
    participant_cache._fixed.cache_clear()
    first = participant_cache.fixed(participant)
    participant_cache._fixed.cache_clear()  # the other server's worker: its own LRU is empty
    with django_assert_num_queries(0):
        other = participant_cache.fixed(participant)
    assert other == first and other.trials and other.plan == participant.plan


@pytest.mark.django_db
def test_a_shared_cache_outage_does_not_stop_a_participant(participant, monkeypatch, caplog):
    """When the shared cache does not answer (Redis down), a worker reads the participant's
    unchanging part from the database instead, and says so in the log."""
    class Down:
        def get(self, *args, **kwargs):
            raise ConnectionError("Redis is down")

        set = get

    participant_cache._fixed.cache_clear()
    monkeypatch.setattr(participant_cache, "shared_cache", Down())
    got = participant_cache.fixed(participant)
    assert got.plan == participant.plan and got.trials
    assert "shared cache did not answer" in caplog.text
    participant_cache._fixed.cache_clear()
