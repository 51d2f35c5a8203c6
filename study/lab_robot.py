"""The lab robot as the experimenter sees it: its state on the dashboard, and the test play.

The robot layer (``robot.connect``) drives a real or simulated Pepper over NAOqi and reconnects
on the next call after a dropped connection; this module keeps one robot object per address in
each server process, so every call after a failure is a reconnection attempt, with no restart.

One animation at a time per robot, across every gunicorn worker: a play first claims the robot's
``RobotLock`` row with one conditional UPDATE (``claim_robot``) and frees it afterwards
(``release_robot``); the claim expires after the animation's duration plus a margin, so a worker
that died mid-play cannot hold the robot for ever. The experimenter's test play goes through the
same lock as participants' plays, so it can never start over a participant's animation.
"""
from __future__ import annotations

import logging
import threading
from datetime import datetime, timedelta

from django.core.cache import cache
from django.db import IntegrityError
from django.db.models import Q
from django.utils import timezone

import robot as robot_layer
from study.models import Play, RobotLock, Stimulus, Study

logger = logging.getLogger("study.robot")

LOCK_MARGIN_S = 30.0  # beyond the animation's duration: StandInit before and after, the network
STATUS_TTL_S = 2.0  # the dashboard polls every few seconds; ask the robot at most this often
_robots: dict[str, object] = {}
_robots_guard = threading.Lock()


def get_robot(address: str):
    """This process's robot object for ``address`` (made on first use, then reused)."""
    with _robots_guard:
        if address not in _robots:
            _robots[address] = robot_layer.connect(address)
        return _robots[address]


def claim_robot(address: str, seconds: float, play: Play | None = None) -> datetime | None:
    """Claim the robot for ``seconds``; returns the claim's expiry (the token ``release_robot``
    needs), or None when another play holds it."""
    try:
        RobotLock.objects.get_or_create(robot=address)
    except IntegrityError:  # another worker created the row at the same moment
        pass
    now = timezone.now()
    expires = now + timedelta(seconds=seconds)
    free = Q(expires_at__isnull=True) | Q(expires_at__lte=now)
    claimed = RobotLock.objects.filter(free, robot=address).update(play=play, expires_at=expires)
    return expires if claimed == 1 else None


def release_robot(address: str, token: datetime) -> None:
    """Free the robot if the claim ``token`` still holds it."""
    RobotLock.objects.filter(robot=address, expires_at=token).update(play=None, expires_at=None)


def busy_with(address: str) -> str | None:
    """What holds the robot now: a participant's play, the test play, or None when free."""
    lock = RobotLock.objects.filter(robot=address, expires_at__gt=timezone.now()).select_related(
        "play__participant", "play__stimulus").first()
    if lock is None:
        return None
    if lock.play is None:
        return "the experimenter's test play"
    return f"{lock.play.stimulus.animation} for {lock.play.participant.code}"


def _status(address: str) -> dict:
    """Ask the robot for its status, at most every ``STATUS_TTL_S`` per address (all workers)."""
    key = f"study:robot-status:{address}"
    cached = cache.get(key)
    if cached is not None:
        return cached
    now = timezone.now()
    try:
        status = get_robot(address).status()
        ok = bool(getattr(status, "connected", True))
        detail = str(getattr(status, "detail", "") or status)
    except Exception as exc:  # the robot layer reports every failure as an exception; show it
        ok, detail = False, f"{type(exc).__name__}: {exc}"
    state = {"ok": ok, "detail": detail, "checked_at": now.isoformat()}
    if ok:
        cache.set(f"study:robot-heartbeat:{address}", now.isoformat(), None)
    cache.set(key, state, STATUS_TTL_S)
    return state


def robot_state(study: Study) -> dict:
    """The robot panel of the dashboard: connected or not, what it is playing, when it last
    answered (its heartbeat), and the last failed play, participant's or test."""
    if not study.uses_server_robot:
        return {"address": "virtual", "ok": True, "detail": "virtual Pepper in each participant's browser",
                "checked_age_s": None, "heartbeat": None, "busy": None, "last_failure": None}
    address = study.robot_address
    state = _status(address)
    now = timezone.now()
    failure = (Play.objects.filter(robot=address, completed=False, ended_at__isnull=False)
               .exclude(reason="").select_related("participant").order_by("-ended_at").first())
    last_failure = None
    if failure is not None:
        last_failure = {"at": failure.ended_at.isoformat(), "participant": failure.participant.code, "reason": failure.reason}
    test_failure = cache.get(f"study:robot-test-failure:{address}")
    if test_failure and (last_failure is None or test_failure["at"] > last_failure["at"]):
        last_failure = test_failure
    checked = datetime.fromisoformat(state["checked_at"])
    return {
        "address": address, "ok": state["ok"], "detail": state["detail"],
        "checked_age_s": round((now - checked).total_seconds(), 1),
        "heartbeat": cache.get(f"study:robot-heartbeat:{address}"),
        "busy": busy_with(address), "last_failure": last_failure,
    }


def test_play_choices() -> list[Stimulus]:
    """Animations offered for the test play: the designed ones, shortest first."""
    return sorted(Stimulus.objects.filter(kind=Stimulus.Kind.DESIGNED).defer("animation_json"),
                  key=lambda s: s.duration)


def test_play(study: Study, animation: str) -> dict:
    """Play ``animation`` (a stimulus id; empty: the shortest designed one) on the study's robot,
    through the robot lock. Returns ``ok``, ``reason``, ``busy``, ``duration_s``, ``calls``."""
    if not study.uses_server_robot:
        return {"ok": False, "busy": False, "reason": "this study uses the virtual Pepper in the participant's browser"}
    stimulus = Stimulus.objects.filter(animation=animation).first() if animation else None
    if stimulus is None:
        choices = test_play_choices()
        if animation or not choices:
            return {"ok": False, "busy": False, "reason": f"no stimulus {animation!r}: import the stimuli first"}
        stimulus = choices[0]
    address = study.robot_address
    token = claim_robot(address, stimulus.duration + LOCK_MARGIN_S)
    if token is None:
        return {"ok": False, "busy": True, "reason": f"the robot is busy: {busy_with(address)}"}
    try:
        report = get_robot(address).play(stimulus.to_animation())
    except Exception as exc:  # a robot-layer failure is a result to show, not a server error
        report = None
        reason = f"{type(exc).__name__}: {exc}"
    finally:
        release_robot(address, token)
    if report is not None:
        reason = report.reason or ""
    cache.delete(f"study:robot-status:{address}")  # the next dashboard poll asks the robot afresh
    ok = report is not None and report.completed
    if not ok:
        logger.warning("test play of %s on %s failed: %s", stimulus.animation, address, reason)
        cache.set(f"study:robot-test-failure:{address}", {
            "at": timezone.now().isoformat(), "participant": "(test play)", "reason": reason}, None)
    result = {"ok": ok, "busy": False, "reason": reason, "animation": stimulus.animation}
    if report is not None:
        result.update(duration_s=round((report.ended_at - report.started_at), 2) if isinstance(report.started_at, float)
                      else round((report.ended_at - report.started_at).total_seconds(), 2),
                      calls=report.calls, warnings=list(report.warnings))
    return result
