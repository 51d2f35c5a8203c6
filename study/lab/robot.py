"""The lab robot as the experimenter sees it: its state on the dashboard, and the test play.

The robot objects are those of ``study.lab.plays`` (one per address and server process, the
robot layer reconnecting on the next call after a dropped connection, and ``forget_robot``
after a failure making the next call connect afresh): no restart is ever needed.

One animation at a time per robot, across every gunicorn worker: participants' plays and the
experimenter's test play claim the same ``RobotLock`` row with one conditional UPDATE. The row is
held while ``expires_at`` lies in the future (``play`` names the participant's play, or is empty
for a test play); a worker that dies mid-play holds it no longer than the animation's duration
plus a margin. So a test play can never start over a participant's animation, nor the reverse.

A robot address may be used by several experimenters' studies (a shared lab robot). Everything
shown here is scoped to the experimenter who owns the study (issue 13): the busy text names the
animation and participant only for the owner's own studies and says "in use by another study"
otherwise; the last failure is taken from the owner's own studies' plays and test plays; a test
play is refused while another experimenter's participant is in a session on that robot. Failure
texts never carry the network error (``study.lab.plays.failure_reason``).
"""
from __future__ import annotations

import logging
from datetime import datetime, timedelta

from django.core.cache import cache
from django.db import IntegrityError
from django.db.models import Q
from django.utils import timezone

from study.lab.plays import LOCK_MARGIN_S, UNREACHABLE, failure_reason, forget_robot, robot_for
from study.models import Participant, Play, RobotLock, Stimulus, Study

logger = logging.getLogger("study.robot")

STATUS_TTL_S = 2.0  # the dashboard polls every few seconds; ask the robot at most this often
# A participant of another experimenter's study on the same robot who was heard from this
# recently is in a session: a test play then would move the robot between their trials.
ACTIVE_SESSION_S = 300
IN_USE_ELSEWHERE = "in use by another study"


def _test_holder_key(address: str) -> str:
    return f"study:robot-test-holder:{address}"


def _test_failure_key(owner_id: int, address: str) -> str:
    return f"study:robot-test-failure:{owner_id}:{address}"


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


def busy_with(address: str, owner_id: int) -> str | None:
    """What holds the robot now, as the experimenter ``owner_id`` may see it: their own
    participant's play or test play, "in use by another study", or None when free."""
    lock = RobotLock.objects.filter(robot=address, expires_at__gt=timezone.now()).select_related(
        "play__participant__study", "play__stimulus").first()
    if lock is None:
        return None
    if lock.play is None:
        holder = cache.get(_test_holder_key(address))  # who claimed it for a test play
        if holder and holder.get("owner") == owner_id and holder.get("token") == lock.expires_at.isoformat():
            return "the experimenter's test play"
        return IN_USE_ELSEWHERE  # another's test play, or a holder the cache no longer knows
    if lock.play.participant.study.owner_id != owner_id:
        return IN_USE_ELSEWHERE
    return f"{lock.play.stimulus.animation} for {lock.play.participant.code}"


def in_session_elsewhere(address: str, owner_id: int) -> bool:
    """A participant of another experimenter's study on ``address`` is in a session now."""
    recent = timezone.now() - timedelta(seconds=ACTIVE_SESSION_S)
    return (Participant.objects.filter(study__robot_address=address, status=Participant.Status.STARTED,
                                       last_seen_at__gte=recent)
            .exclude(study__owner_id=owner_id).exists())


def _status(address: str) -> dict:
    """Ask the robot for its status, at most every ``STATUS_TTL_S`` per address (all workers)."""
    key = f"study:robot-status:{address}"
    cached = cache.get(key)
    if cached is not None:
        return cached
    now = timezone.now()
    try:
        status = robot_for(address).status()
        ok, detail = status.connected, status.detail or ("connected" if status.connected else "not connected")
        if status.playing:
            detail += ", playing"
        if not status.connected:
            logger.info("robot %s not connected: %s", address, status.detail)
            detail = UNREACHABLE
    except Exception as exc:  # unreachable at connect/prepare: shown on the dashboard, retried next poll
        logger.info("robot %s not reachable: %s: %s", address, type(exc).__name__, exc)
        forget_robot(address)
        ok, detail = False, failure_reason(exc)
    state = {"ok": ok, "detail": detail, "checked_at": now.isoformat()}
    if ok:
        cache.set(f"study:robot-heartbeat:{address}", now.isoformat(), None)
    # An unreachable robot costs a connect timeout per ask: ask it less often.
    cache.set(key, state, STATUS_TTL_S if ok else 5 * STATUS_TTL_S)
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
    failure = (Play.objects.filter(robot=address, completed=False, ended_at__isnull=False,
                                   participant__study__owner_id=study.owner_id)
               .exclude(reason="").select_related("participant").order_by("-ended_at").first())
    last_failure = None
    if failure is not None:
        last_failure = {"at": failure.ended_at.isoformat(), "participant": failure.participant.code, "reason": failure.reason}
    test_failure = cache.get(_test_failure_key(study.owner_id, address))
    if test_failure and (last_failure is None or test_failure["at"] > last_failure["at"]):
        last_failure = test_failure
    checked = datetime.fromisoformat(state["checked_at"])
    return {
        "address": address, "ok": state["ok"], "detail": state["detail"],
        "checked_age_s": round((now - checked).total_seconds(), 1),
        "heartbeat": cache.get(f"study:robot-heartbeat:{address}"),
        "busy": busy_with(address, study.owner_id), "last_failure": last_failure,
    }


def test_play_choices(library: int | None = None) -> list[Stimulus]:
    """Animations offered for the test play: the designed ones of a study with ``library`` (a
    version's pk; None: the shared ones), shortest first."""
    return sorted(Stimulus.of_library(library).filter(kind=Stimulus.Kind.DESIGNED).defer("animation_json"),
                  key=lambda s: s.duration)


def test_play(study: Study, animation: str) -> dict:
    """Play ``animation`` (a stimulus id; empty: the shortest designed one) on the study's robot,
    through the robot lock. Returns ``ok``, ``reason``, ``busy``, ``duration_s``, ``calls``
    (``refused``: the request itself cannot be played, not the robot's failure)."""
    if not study.uses_server_robot:
        return {"ok": False, "busy": False, "refused": True,
                "reason": "this study uses the virtual Pepper in the participant's browser"}
    # The study's own stimuli: generated ids repeat in every library version.
    stimulus = Stimulus.of_library(study.library_id).filter(animation=animation).first() if animation else None
    if stimulus is None:
        choices = test_play_choices(study.library_id)
        if animation or not choices:
            return {"ok": False, "busy": False, "refused": True,
                    "reason": f"no stimulus {animation!r}: import the stimuli first"}
        stimulus = choices[0]
    address = study.robot_address
    if in_session_elsewhere(address, study.owner_id):
        return {"ok": False, "busy": True, "reason": f"the robot is busy: {IN_USE_ELSEWHERE}"}
    token = claim_robot(address, stimulus.duration + LOCK_MARGIN_S)
    if token is None:
        return {"ok": False, "busy": True, "reason": f"the robot is busy: {busy_with(address, study.owner_id)}"}
    cache.set(_test_holder_key(address), {"owner": study.owner_id, "token": token.isoformat()},
              int(stimulus.duration + LOCK_MARGIN_S) + 1)
    try:
        report = robot_for(address).play(stimulus.to_animation())
    except Exception as exc:  # a robot-layer failure is a result to show, not a server error
        logger.warning("test play of %s on %s failed: %s: %s", stimulus.animation, address, type(exc).__name__, exc)
        forget_robot(address)
        report = None
        reason = failure_reason(exc)
    finally:
        release_robot(address, token)
    if report is not None:
        reason = "" if report.completed else failure_reason(report=report)
    cache.delete(f"study:robot-status:{address}")  # the next dashboard poll asks the robot afresh
    ok = report is not None and report.completed
    if not ok:
        if report is not None:
            logger.warning("test play of %s on %s failed: %s", stimulus.animation, address, report.reason)
        cache.set(_test_failure_key(study.owner_id, address), {
            "at": timezone.now().isoformat(), "participant": "(test play)", "reason": reason}, None)
    result = {"ok": ok, "busy": False, "reason": reason, "animation": stimulus.animation}
    if report is not None:
        result.update(duration_s=round(report.duration, 2), calls=report.calls, warnings=list(report.warnings))
    return result
