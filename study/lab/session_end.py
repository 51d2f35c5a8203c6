"""The lab robot's rest at the end of a participant's session, after the response.

``end_lab_session`` talks to the robot (connect, ``ALMotion.rest``, autonomous life back): seconds
on a live robot, up to the connect timeout on one that has stopped answering. The final submit
only asks for it (``rest_after_session``) and answers at once, so the debrief never waits for the
robot. Each rest runs in its own daemon thread: a robot that hangs holds up no other robot's rest
and no server shutdown (the robot lock's expiry frees what a killed worker held).
``wait_for_rests`` lets tests, and whoever needs the robot quiet, wait for the rests asked for.
"""
from __future__ import annotations

import logging
import threading
import time

from django.db import connections

from study.lab.plays import end_lab_session

logger = logging.getLogger("study.robot")

_pending: set[threading.Thread] = set()
_pending_lock = threading.Lock()


def _rest(address: str) -> None:
    try:
        end_lab_session(address)
    except Exception:  # end_lab_session logs the robot's failures; this is the database's
        logger.exception("robot %s: the end of a session could not be handled", address)
    finally:
        connections.close_all()  # this thread's connections (they are per thread): none left open
        with _pending_lock:
            _pending.discard(threading.current_thread())


def rest_after_session(address: str) -> threading.Thread:
    """Put the robot at ``address`` to rest in the background (``end_lab_session``); returns the
    thread, already started."""
    thread = threading.Thread(target=_rest, args=(address,), name=f"lab-robot-rest {address}", daemon=True)
    with _pending_lock:
        _pending.add(thread)
    thread.start()
    return thread


def wait_for_rests(timeout: float = 30.0) -> bool:
    """Wait up to ``timeout`` seconds for every rest asked for so far; True when none is left."""
    deadline = time.monotonic() + timeout
    with _pending_lock:
        threads = list(_pending)
    for thread in threads:
        thread.join(max(0.0, deadline - time.monotonic()))
    with _pending_lock:
        return not any(t.is_alive() for t in _pending)
