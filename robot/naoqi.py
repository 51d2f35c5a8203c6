"""A Pepper driven through NAOqi (a real robot at tcp://ROBOT_IP:9559, or the fake Pepper).

``play()`` first asks the robot whether it is still awake with autonomous life off (a robot that
rebooted, or rested itself, is prepared again), then sends the whole animation as one
``ALMotion.angleInterpolation`` and 16 ``ALLeds.fadeListRGB`` lists, started together (each LED
list timed from the motion's start) so the robot's own timeline keeps the time, waits for them
with a deadline, then returns to StandInit while the eyes fade to the neutral colour: 22 calls
per animation, with the ``getAngles`` that places the ramp. A dropped connection or a robot
that stops answering ends the play with a failed report within ``timeline + end_margin +
cancel_timeout`` seconds (calls: ``call_timeout``); the next call connects again. ``rest()``
ends a session: the robot rests and autonomous life is set back to what ``prepare()`` found.
"""
from __future__ import annotations

import threading
import time

from robot.animation import Animation
from robot.base import PlaybackReport, Robot, RobotError, RobotStatus, utcnow
from robot.pepper import (AUTONOMOUS_ABILITIES, JOINT_NAMES, LED_COLUMNS, NEUTRAL_EYES, NEUTRAL_FADE_S,
                          led_device)
from robot.qi_link import Link, LinkError
from robot.safety import SafetySettings, UnsafeAnimationError, make_safe
from robot.timeline import build_calls, shifted

POSTURE_SPEED = 0.5  # fraction of maximum speed for goToPosture("StandInit")
POLL = 0.05          # seconds between checks for stop() while waiting on the robot
LIFE_OFF = "disabled"  # ALAutonomousLife state while animations play
NEUTRAL_EYES_CALL = ("ALLeds", "fadeRGB", ("FaceLeds", *NEUTRAL_EYES, NEUTRAL_FADE_S))


class _Stopped(RobotError):
    """stop() was called while the robot was being prepared."""


class NaoqiRobot(Robot):
    """A robot at ``address`` (``tcp://HOST:PORT``) reached through libqi.

    ``found_life`` is autonomous life as ``prepare()`` found it before turning it off (state, and
    each ability on or off; the first one found, or the last one that was not ``disabled``), what
    ``rest()`` restores; None before the first ``prepare()``."""

    def __init__(self, address: str, connect_timeout: float = 5.0, call_timeout: float = 5.0,
                 end_margin: float = 3.0, posture_timeout: float = 15.0, cancel_timeout: float = 1.0,
                 safety: SafetySettings = SafetySettings()):
        self.address = address
        self.connect_timeout = connect_timeout
        self.call_timeout = call_timeout
        self.end_margin = end_margin
        self.posture_timeout = posture_timeout
        self.cancel_timeout = cancel_timeout  # all cancel calls of a failed or stopped play together
        self.safety = safety
        self.found_life: tuple[str, dict[str, bool]] | None = None
        self._link: Link | None = None
        self._lock = threading.Lock()  # one play at a time
        self._stop = threading.Event()
        self._playing = False
        self._answering = True  # False once the robot left a play's cancel calls unanswered

    # --- connection ---------------------------------------------------------------------------
    def _connected(self) -> Link:
        """The open link, connecting (again) when there is none or it was lost. A failed connect
        takes ``connect_timeout`` whatever the cause (see :meth:`_connect`)."""
        if self._link is None or not self._link.connected:
            if self._link is not None:
                self._link.close()
            self._link = None
            self._link = self._connect()
            self._answering = True
        return self._link

    def _connect(self) -> Link:
        """A new link, or LinkError no sooner than ``connect_timeout`` after the attempt began.
        A closed port refuses in a fraction of a second, a silent or filtered one only at the
        timeout: padding every failure to the timeout keeps a server that dials addresses for
        others (the study's test play) from telling them apart, so it is no port scanner."""
        started = time.monotonic()
        try:
            return Link(self.address, self.connect_timeout, self.call_timeout).connect()
        except LinkError:
            time.sleep(max(0.0, started + self.connect_timeout - time.monotonic()))
            raise

    def _forget_link(self) -> None:
        if self._link is not None:
            self._link.close()
        self._link = None

    def close(self) -> None:
        self._forget_link()

    # --- the interface ------------------------------------------------------------------------
    def prepare(self) -> None:
        """Autonomous life and its abilities off (what they were is kept for :meth:`rest`),
        wake up, StandInit, eyes neutral."""
        self._stop.clear()
        try:
            self._prepare(self._connected())
        except LinkError:
            self._forget_link()
            raise
        except _Stopped:
            raise RobotError(f"{self.address}: stopped while preparing") from None

    def _prepare(self, link: Link) -> int:
        """The calls of :meth:`prepare` on ``link``; the number sent."""
        life = link.gather([link.start("ALAutonomousLife", "getState"),
                            *(link.start("ALAutonomousLife", "getAutonomousAbilityEnabled", a)
                              for a in AUTONOMOUS_ABILITIES)])
        sent = len(life)
        if self.found_life is None or life[0] != LIFE_OFF:  # not what an earlier prepare() left
            self.found_life = (str(life[0]), {a: bool(v) for a, v in zip(AUTONOMOUS_ABILITIES, life[1:])})
        steps = [("ALAutonomousLife", "setState", (LIFE_OFF,), None),
                 *(("ALAutonomousLife", "setAutonomousAbilityEnabled", (a, False), None) for a in AUTONOMOUS_ABILITIES),
                 ("ALMotion", "wakeUp", (), self.posture_timeout)]
        for service, method, args, timeout in steps:
            self._await(link, [link.start(service, method, *args)], timeout or self.call_timeout)
            sent += 1
        at_stand, _ = self._await(link, [link.start("ALRobotPosture", "goToPosture", "StandInit", POSTURE_SPEED),
                                         link.start(*NEUTRAL_EYES_CALL[:2], *NEUTRAL_EYES_CALL[2])],
                                  self.posture_timeout)
        sent += 2
        if at_stand is False:
            raise RobotError(f"{self.address}: the robot could not reach StandInit")
        return sent

    def _await(self, link: Link, pending: list, timeout: float) -> list:
        """:meth:`Link.gather`, which :meth:`stop` ends at once (``_Stopped``)."""
        deadline = time.monotonic() + timeout
        for p in pending:
            while not p.done(POLL) and time.monotonic() < deadline:
                if self._stop.is_set():
                    raise _Stopped()
            if self._stop.is_set():
                raise _Stopped()
            if not p.done():
                for q in pending:
                    q.cancel()
                raise LinkError(f"{p.what} on {self.address}: no answer within {timeout:g} s")
        return link.gather(pending, POLL)  # all finished: their values, or the first error

    def _check_ready(self, link: Link) -> tuple[int, str | None]:
        """Ask whether the robot is awake with autonomous life off; prepare it again when not (a
        robot that rebooted comes back asleep, autonomous life on). The calls sent, and a warning
        when it had to be prepared again."""
        awake, state = link.gather([link.start("ALMotion", "robotIsWakeUp"),
                                    link.start("ALAutonomousLife", "getState")])
        if awake and state == LIFE_OFF:
            return 2, None
        sent = 2 + self._prepare(link)
        return sent, (f"the robot was {'awake' if awake else 'asleep'} with autonomous life {state!r} "
                      "(restarted or rested?): prepared again before playing")

    def play(self, animation: Animation) -> PlaybackReport:
        with self._lock:
            self._stop.clear()
            self._playing = True
            try:
                return self._play(animation)
            finally:
                self._playing = False

    def _play(self, animation: Animation) -> PlaybackReport:
        started = utcnow()
        calls, warnings, nominal, ramp = 0, [], 0.0, 0.0

        def report(completed: bool, reason: str = "") -> PlaybackReport:
            return PlaybackReport(animation.id, self.address, started, utcnow(), completed, reason,
                                  calls, warnings, nominal, ramp)

        link = None
        try:
            link = self._connected()
            sent, ready_warning = self._check_ready(link)
            calls += sent
            current = link.call("ALMotion", "getAngles", list(JOINT_NAMES), True)
            calls += 1
            timeline = make_safe(animation, dict(zip(JOINT_NAMES, current)), self.safety)
            warnings = [ready_warning] * bool(ready_warning) + timeline.warnings
            nominal, ramp = timeline.duration, timeline.ramp
            motion, *leds = build_calls(timeline)
            pending = [link.start(motion.service, motion.method, *motion.args)]
            sent = time.monotonic()  # the robot starts the motion's clock about now
            for c in leds:
                # Each LED list is timed from the motion's start, however long the sending took.
                c = shifted(c, time.monotonic() - sent)
                pending.append(link.start(c.service, c.method, *c.args))
            calls += 1 + len(leds)
            failure = self._wait(link, pending, time.monotonic() + timeline.duration + self.end_margin)
            if failure is not None:
                if link.connected:  # the robot is there but stuck: stop it where it is
                    calls += self._cancel(link)
                else:
                    self._forget_link()
                return report(False, failure)
            # Back to StandInit while the eyes fade to neutral: no animation's last colour stays
            # on through the rating that follows.
            link.gather([link.start("ALRobotPosture", "goToPosture", "StandInit", POSTURE_SPEED),
                         link.start(*NEUTRAL_EYES_CALL[:2], *NEUTRAL_EYES_CALL[2])], self.posture_timeout)
            calls += 2
            return report(True)
        except UnsafeAnimationError as exc:
            return report(False, f"refused: {exc}")
        except _Stopped:
            calls += self._cancel(link)
            return report(False, "stopped")
        except LinkError as exc:
            self._forget_link()
            return report(False, str(exc))
        except RobotError as exc:
            return report(False, str(exc))

    def _wait(self, link: Link, pending: list, deadline: float) -> str | None:
        """Wait for every call to finish; the reason of the failure, or None."""
        for p in pending:
            while not p.done(POLL):
                if self._stop.is_set():
                    return "stopped"
                if link.dropped.is_set():
                    return f"connection to {self.address} lost during the animation"
                if time.monotonic() > deadline:
                    return f"the robot did not finish {p.what} by the end of the timeline (+{self.end_margin:g} s)"
            if p.error() is not None:
                link.dropped.wait(0.2)  # libqi may report the error just before the disconnection
                if link.dropped.is_set() or not link.connected:
                    return f"connection to {self.address} lost during the animation ({p.error()})"
                return f"{p.what} failed on the robot: {p.error()}"
        return None

    def _cancel(self, link: Link) -> int:
        """Stop motion and fade the eyes to neutral on the robot (best effort); the number of
        calls sent. Both are sent at once and only the motion's cancel is waited for, at most
        ``cancel_timeout`` (the fade runs on the robot). A robot that leaves it unanswered is
        taken as frozen: its link is dropped and :meth:`rest` does not wait on it."""
        pending = []
        for service, method, args in (("ALMotion", "killTasksUsingResources", (list(JOINT_NAMES),)),
                                      NEUTRAL_EYES_CALL):
            try:
                pending.append(link.start(service, method, *args))
            except RobotError:
                pass
        if not pending or not pending[0].done(self.cancel_timeout) or pending[0].what != "ALMotion.killTasksUsingResources":
            self._answering = False
            self._forget_link()
        return 2

    def stop(self) -> None:
        """Stop now: a running play() (or prepare()) ends with ``reason="stopped"``; the robot's
        motion task is cancelled and its eyes fade to neutral (in the playing thread, or here
        when nothing plays)."""
        self._stop.set()
        if not self._playing and self._link is not None and self._link.connected:
            self._cancel(self._link)

    def rest(self) -> None:
        """End of a session: ``ALMotion.rest()`` (the robot goes to its rest posture, motors
        off), then autonomous life and its abilities as :meth:`prepare` found them (on a real
        Pepper, ``solitary`` or ``interactive`` wakes it again under its own control). A robot
        that left the last play's cancel calls unanswered is not waited on: RobotError at once."""
        if not self._answering:
            raise RobotError(f"{self.address} did not answer when the last play was cancelled: not put to rest")
        try:
            link = self._connected()
            link.call("ALMotion", "rest", timeout=self.posture_timeout)
            if self.found_life is not None:
                state, abilities = self.found_life
                link.gather([link.start("ALAutonomousLife", "setAutonomousAbilityEnabled", a, on)
                             for a, on in abilities.items()])
                link.call("ALAutonomousLife", "setState", state, timeout=self.posture_timeout)
        except LinkError:
            self._forget_link()
            raise

    def status(self) -> RobotStatus:
        """Reachability, and the current posture and eye LEDs read from the robot."""
        try:
            link = self._connected()
            angles = link.call("ALMotion", "getAngles", list(JOINT_NAMES), True)
            pending = [link.start("ALLeds", "getIntensity", led_device(c[0], int(c[1]), c[2])) for c in LED_COLUMNS]
            leds = [float(p.value()) if p.done(self.call_timeout) and p.error() is None else 0.0 for p in pending]
            return RobotStatus(self.address, True, self._playing, "connected",
                               dict(zip(JOINT_NAMES, map(float, angles))), leds)
        except RobotError as exc:
            self._forget_link()
            return RobotStatus(self.address, False, self._playing, str(exc))
