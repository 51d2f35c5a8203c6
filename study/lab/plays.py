"""Server-driven plays on a lab robot (NAOqi), one animation at a time per robot.

The lock is a database row per robot address (``RobotLock``), claimed with one conditional UPDATE
and released after the play, so it holds across gunicorn workers and processes; no transaction is
held open while the robot moves (on SQLite that would block every other writer). A lock whose
holder died is free again after the animation's duration plus ``LOCK_MARGIN_S``.
"""
from __future__ import annotations

import logging
import threading
from datetime import datetime, timedelta, timezone as dt_timezone

from django.core.cache import cache
from django.db import transaction
from django.db.models import Q
from django.utils import timezone

from study.lab.addresses import connect_timeout, resolve_in_time, resolve_robot_address
from study.models import Play, RobotLock, Stimulus, Study, Trial, find_study

logger = logging.getLogger("study.robot")
LOCK_MARGIN_S = 30.0  # the robot's ramp to the first frame and back to StandInit, and the network
# What the web pages say of any failure to reach a robot. One text for every cause (outside
# ROBOT_ALLOWED_NETWORKS, refused, reset, timed out, filtered, no NAOqi there): differing texts
# would make the dashboard a port scanner (issues 13 and 21). The cause goes to the server log.
UNREACHABLE = ("the robot did not answer, or its address is outside ROBOT_ALLOWED_NETWORKS "
               "(the server log has the cause)")

_robots: dict = {}  # address -> (the checked address dialled, the robot)
_robots_lock = threading.Lock()


class RobotBusy(Exception):
    """Another animation is playing on this robot."""


def _life_key(address: str) -> str:
    return f"study:robot-life:{address}"
class _Unreachable(Exception):
    """robot_for failed; the message is the text the pages may show."""


def robot_for(address: str):
    """A connected, prepared robot for ``address``, one per process (reconnected after a failure).
    The address is checked against ROBOT_ALLOWED_NETWORKS before every use (RobotAddressRefused)."""
    import robot  # the robot layer; imported here so pages without a lab robot never load it

    timeout = connect_timeout()
    target = resolve_in_time(address, timeout)  # a refusal takes as long as a failed connect
    with _robots_lock:
        if address not in _robots or _robots[address][0] != target:
            r = robot.connect(target, connect_timeout=timeout)
            r.prepare()
            found = getattr(r, "found_life", None)
            if found and found[0] != "disabled":  # shared with the worker that ends the session
                cache.set(_life_key(address), [found[0], found[1]], None)
            _robots[address] = (target, r)
        return _robots[address][1]


def failure_reason(exc: BaseException | None = None, report=None) -> str:
    """The reason a page may show for a failed play or status query: the report's own reason once
    the robot had answered, else one text for every way of not reaching it."""
    if exc is not None:  # RobotAddressRefused too: one text for every way of not reaching it
        return UNREACHABLE
    if report is not None and getattr(report, "calls", 0) == 0:
        return UNREACHABLE  # it failed before any call reached a robot: reconnecting failed
    return str(getattr(report, "reason", "") or "")


def forget_robot(address: str) -> None:
    with _robots_lock:
        _robots.pop(address, None)


def configured_study(study: str | None = None, owner: str | None = None) -> Study | None:
    """The named study (of ``owner``, a username, when several experimenters have one of that
    name), else the most recently created one; None when there is none."""
    if study:
        return find_study(study, owner)  # LookupError names what is missing or ambiguous
    return Study.objects.order_by("-created_at").first()


def configured_robot(study: str | None = None) -> str:
    """The study's robot address (``Study.robot_address``): the named study, else the most
    recently created one; ``"virtual"`` when there is no study (``manage.py play``'s default)."""
    row = configured_study(study)
    return row.robot_address if row else "virtual"


def end_lab_session(address: str) -> bool:
    """A participant's session on the robot at ``address`` has ended: put the robot to rest with
    its autonomous life restored (``Robot.rest``), under the robot lock so that it never rests
    over another participant's play. The next play prepares it again. True when it rested; a
    busy or unreachable robot is logged and left as it is."""
    RobotLock.objects.get_or_create(robot=address)
    now = timezone.now()
    expires = now + timedelta(seconds=LOCK_MARGIN_S)
    free = Q(expires_at__isnull=True) | Q(expires_at__lte=now)
    if not RobotLock.objects.filter(free, robot=address).update(play=None, expires_at=expires):
        logger.info("robot %s is playing for another participant: not put to rest", address)
        return False
    r = None
    try:
        with _robots_lock:
            entry = _robots.pop(address, None)  # the next play connects and prepares afresh
        r = entry[1] if entry is not None else None
        if r is None:
            import robot

            r = robot.connect(resolve_robot_address(address))  # RobotAddressRefused: logged below
        # What autonomous life was before any worker turned it off (robot_for keeps it).
        found = cache.get(_life_key(address))
        if found and (getattr(r, "found_life", None) is None or r.found_life[0] == "disabled"):
            r.found_life = (found[0], dict(found[1]))
        r.rest()  # the cache keeps the state: a worker whose robot object has not re-prepared may end the next session
        return True
    except Exception as exc:  # the session is over either way; the experimenter sees the log
        logger.warning("robot %s could not be put to rest at the end of a session: %s", address, exc)
        return False
    finally:
        if r is not None and hasattr(r, "close"):
            r.close()
        RobotLock.objects.filter(robot=address, expires_at=expires).update(play=None, expires_at=None)


def _as_datetime(value, default: datetime) -> datetime:
    """A report's time (datetime or seconds since the epoch) as an aware UTC datetime."""
    if isinstance(value, datetime):
        return value if value.tzinfo else value.replace(tzinfo=dt_timezone.utc)
    if isinstance(value, (int, float)):
        return datetime.fromtimestamp(value, tz=dt_timezone.utc)
    return default


def play_on_robot(trial: Trial, stimulus: Stimulus, phase: str, index: int, address: str) -> Play:
    """Play ``stimulus`` on the robot at ``address`` for ``trial``; the returned Play records
    start, end, completed and why not. Raises RobotBusy (recording nothing) if the robot is playing."""
    RobotLock.objects.get_or_create(robot=address)
    now = timezone.now()
    with transaction.atomic():
        play = Play.objects.create(participant_id=trial.participant_id, trial=trial, stimulus=stimulus,
                                   phase=phase, index=index, robot=address, started_at=now)
        expires = now + timedelta(seconds=stimulus.duration + LOCK_MARGIN_S)
        claimed = (RobotLock.objects.filter(robot=address)
                   # Free = no unexpired claim; study.lab.robot's test play claims with play=None (issue 6).
                   .filter(Q(expires_at__isnull=True) | Q(expires_at__lt=now))
                   .update(play=play, expires_at=expires))
        if not claimed:
            transaction.set_rollback(True)
            raise RobotBusy(f"robot {address} is playing another animation")
    try:
        try:
            robot = robot_for(address)
        except Exception as exc:  # not reached (or refused): one text, whatever the network said
            raise _Unreachable(failure_reason(exc)) from exc
        report = robot.play(stimulus.to_animation())
        play.started_at = _as_datetime(getattr(report, "started_at", None), play.started_at)
        play.ended_at = _as_datetime(getattr(report, "ended_at", None), timezone.now())
        play.completed = bool(report.completed)
        play.reason = "" if play.completed else failure_reason(report=report)
        if not play.completed:
            logger.warning("play of %s on %s failed: %s", stimulus.animation, address, report.reason)
    except Exception as exc:  # any failure of the robot or its connection ends this play, not the trial
        logger.exception("play of %s on %s failed", stimulus.animation, address)
        forget_robot(address)
        reason = str(exc) if isinstance(exc, _Unreachable) else f"{type(exc).__name__}: {exc}"
        play.ended_at, play.completed, play.reason = timezone.now(), False, reason
    finally:
        RobotLock.objects.filter(robot=address, play=play).update(play=None, expires_at=None)
    play.save(update_fields=["started_at", "ended_at", "completed", "reason"])
    return play
