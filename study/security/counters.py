"""Counters with a fixed window, shared by every server process: the code-guess limit's misses.

``hit(key, window)`` adds one to ``key``'s count and returns it; the window starts at the first
hit and lasts ``window`` seconds, whatever hits follow. Parallel hits never lose a count, so a
limit checked on the returned value holds exactly (issue 21: 40 threads got 118 answers past a
limit of 20, and the file cache's ``incr`` restarted the window at its default 300 s).

- Redis (``REDIS_URL``, Django's ``RedisCache``, shared by several machines): ``cache.add(key, 0,
  window)`` sets the expiry once, when the key is made (``SET NX EX``), then ``cache.incr`` is
  Redis' ``INCR``, atomic and keeping the expiry.
- Any other cache (the file cache of one machine, the database cache, the tests' local memory):
  Django's ``incr`` there is a get and a set (not atomic, and the set restarts the timeout), so
  the count is stored with its window's end, ``(count, ends_at)``, and read, added to and written
  under an exclusive ``flock`` on ``VAR_DIR/locks/counters.lock``, which every process of the
  machine shares. Hand-written: no library here gives an atomic expiring counter on these caches.
"""
from __future__ import annotations

import fcntl
import math
import threading
import time
from contextlib import contextmanager
from typing import Iterator

from django.conf import settings
from django.core.cache import caches
from django.core.cache.backends.redis import RedisCache

_threads = threading.Lock()  # flock is per open file; this keeps one process's threads in line too


def _cache():
    return caches["default"]


@contextmanager
def _machine_lock() -> Iterator[None]:
    path = settings.VAR_DIR / "locks" / "counters.lock"
    path.parent.mkdir(parents=True, exist_ok=True)
    with _threads, open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def hit(key: str, window: int) -> int:
    """Count one for ``key`` in its window (``window`` seconds from its first hit); the count."""
    cache = _cache()
    if isinstance(cache, RedisCache):
        cache.add(key, 0, timeout=window)
        try:
            return cache.incr(key)
        except ValueError:  # the window ended between add and incr: this hit starts the next
            cache.add(key, 0, timeout=window)
            return cache.incr(key)
    with _machine_lock():
        now = time.time()
        stored = cache.get(key)
        count, ends_at = stored if isinstance(stored, tuple) and stored[1] > now else (0, now + window)
        cache.set(key, (count + 1, ends_at), timeout=max(1, math.ceil(ends_at - now)))
        return count + 1


def count(key: str) -> int:
    """``key``'s count in its current window (0 when it has none)."""
    stored = _cache().get(key)
    if isinstance(stored, tuple):
        return stored[0] if stored[1] > time.time() else 0
    return int(stored or 0)
