"""A Pepper driven through NAOqi (a real robot at tcp://ROBOT_IP:9559, or the fake Pepper).

``play()`` first asks the robot, in one ``ALMemory.getListData``, whether it is still awake with
autonomous life off (a robot that rebooted, or rested itself, is prepared again), reads its angles
to place the ramp, then sends the whole animation as one ``ALMotion.angleInterpolation`` and 16
``ALLeds.fadeListRGB`` lists, started together (each LED list timed from the motion's start, and
ending in the neutral colour) so the robot's own timeline keeps the time, waits for them with a
deadline, then returns to StandInit: 20 calls per animation.

A stop (``stop()``, a failed play) cancels the motion, fades the eyes to neutral, then watches the
robot until it has seen it still (no motion task in ``getTaskList``, two angle readings
``SETTLE_S`` apart within ``SETTLE_RAD``), reconnecting when the connection drops, for at most
``stop_timeout`` seconds. What it saw is the report's reason: "stopped", or "the robot did not
confirm the stop within N s: use the robot's chest button (...)". ``abandon()`` (a second Ctrl-C)
ends every wait at once. A dropped connection or a robot that stops answering ends the play with a
failed report within ``timeline + end_margin + stop_timeout`` seconds; the next call connects
again. ``rest()`` ends a session: the robot rests and autonomous life is set back to what
``prepare()`` found, each checked on the robot, retried after a dropped connection for up to
``rest_retry`` seconds.
"""
from __future__ import annotations

import threading
import time

from robot.animation import Animation
from robot.base import PlaybackReport, Robot, RobotError, RobotStatus, utcnow
from robot.pepper import (AUTONOMOUS_ABILITIES, JOINT_NAMES, LED_COLUMNS, NEUTRAL_EYES, NEUTRAL_FADE_S,
                          led_device)
from robot.qi_link import Link, LinkError, Pending
from robot.safety import SafetySettings, UnsafeAnimationError, make_safe
from robot.timeline import Call, build_calls, rgb_int, shifted

POSTURE_SPEED = 0.5  # fraction of maximum speed for goToPosture("StandInit")
POLL = 0.05          # seconds between checks for stop() while waiting on the robot
LIFE_OFF = "disabled"  # ALAutonomousLife state while animations play
NEUTRAL_EYES_CALL = ("ALLeds", "fadeRGB", ("FaceLeds", *NEUTRAL_EYES, NEUTRAL_FADE_S))
# ALMemory keys of ALMotion's wake state and ALAutonomousLife's state: one query before each play.
READY_KEYS = ["robotIsWakeUp", "AutonomousLife/State"]
SETTLE_S = 0.1     # seconds between the two angle readings that show the robot still
SETTLE_RAD = 0.01  # the most a joint may move between them (0.1 rad/s: a robot at rest, sensor noise)
RESTED_STIFFNESS = 0.05  # the highest joint stiffness of a robot that rests (motors off: 0)
RETRY_PAUSE = 0.2  # seconds between attempts after a dropped connection


class _Stopped(RobotError):
    """stop() was called while the robot was being prepared."""


class _Abandoned(RobotError):
    """abandon() was called: stop waiting on the robot."""


def _ending_neutral(call: Call) -> Call:
    """A ``fadeListRGB`` call with one more key: the neutral colour NEUTRAL_FADE_S after its last
    key, so the eyes fade to neutral on the robot's own timeline (no extra call after the play)."""
    group, colours, times = call.args
    return Call(call.service, call.method,
                (group, [*colours, rgb_int(NEUTRAL_EYES)], [*times, times[-1] + NEUTRAL_FADE_S]))


class NaoqiRobot(Robot):
    """A robot at ``address`` (``tcp://HOST:PORT``) reached through libqi.

    ``found_life`` is autonomous life as ``prepare()`` found it before turning it off (state, and
    each ability on or off; the first one found, or the last one that was not ``disabled``), what
    ``rest()`` restores; None before the first ``prepare()``."""

    def __init__(self, address: str, connect_timeout: float = 5.0, call_timeout: float = 5.0,
                 end_margin: float = 3.0, posture_timeout: float = 15.0, stop_timeout: float = 2.0,
                 rest_retry: float = 10.0, safety: SafetySettings = SafetySettings()):
        self.address = address
        self.connect_timeout = connect_timeout
        self.call_timeout = call_timeout
        self.end_margin = end_margin
        self.posture_timeout = posture_timeout
        self.stop_timeout = stop_timeout  # cancelling and watching the robot until it is seen still
        # How long each step of rest() keeps trying after a dropped connection: short enough that
        # a lab session's end (under the robot lock, LOCK_MARGIN_S 30 s) is not held much longer.
        self.rest_retry = rest_retry
        self.safety = safety
        self.found_life: tuple[str, dict[str, bool]] | None = None
        self._link: Link | None = None
        self._lock = threading.Lock()  # one play at a time
        self._stop = threading.Event()
        self._abandon = threading.Event()
        self._busy = ""  # "preparing", "playing" or "resting" while one of them runs
        self._answering = True  # False once the robot answered nothing while a stop watched it
        self._reached = False  # True once connected: a later failure to connect is a dropped connection

    # --- connection ---------------------------------------------------------------------------
    def _connected(self, within: float | None = None) -> Link:
        """The open link, connecting (again) when there is none or it was lost (waiting at most
        ``connect_timeout``, or ``within`` seconds when that is shorter). A failed connect takes
        that long whatever the cause (see :meth:`_connect`)."""
        if self._link is None or not self._link.connected:
            if self._link is not None:
                self._link.close()
            self._link = None
            timeout = self.connect_timeout if within is None else max(min(self.connect_timeout, within), 0.05)
            self._link = self._connect(timeout)
            self._answering = True
            self._reached = True
        return self._link

    def _connect(self, timeout: float) -> Link:
        """A new link, or LinkError no sooner than ``timeout`` seconds after the attempt began.
        A closed port refuses in a fraction of a second, a silent or filtered one only at the
        timeout: padding every failure to the timeout keeps a server that dials addresses for
        others (the study's test play) from telling them apart, so it is no port scanner."""
        started = time.monotonic()
        try:
            return Link(self.address, self.connect_timeout, self.call_timeout).connect(timeout)
        except LinkError:
            time.sleep(max(0.0, started + timeout - time.monotonic()))
            raise

    def _forget_link(self) -> None:
        if self._link is not None:
            self._link.close()
        self._link = None

    def close(self) -> None:
        self._forget_link()

    # --- waiting ------------------------------------------------------------------------------
    def _await(self, link: Link, pending: list[Pending], timeout: float, stop: bool = True,
               abandon: bool = True) -> list:
        """The values of ``pending`` (as :meth:`Link.gather`) within ``timeout`` seconds; ends at
        once with ``_Stopped`` when :meth:`stop` is called (with ``stop``) and with
        ``_Abandoned`` when :meth:`abandon` is (with ``abandon``)."""
        deadline = time.monotonic() + timeout
        for p in pending:
            while not p.done(POLL) and time.monotonic() < deadline:
                self._check(stop, abandon)
            self._check(stop, abandon)
            if not p.done():
                for q in pending:
                    q.cancel()
                raise LinkError(f"{p.what} on {self.address}: no answer within {timeout:g} s")
        return link.gather(pending, POLL)  # all finished: their values, or the first error

    def _check(self, stop: bool, abandon: bool) -> None:
        if abandon and self._abandon.is_set():
            raise _Abandoned(f"{self.address}: stopped waiting on the robot")
        if stop and self._stop.is_set():
            raise _Stopped()

    # --- the interface ------------------------------------------------------------------------
    def prepare(self) -> None:
        """Autonomous life and its abilities off (what they were is kept for :meth:`rest`),
        wake up, StandInit, eyes neutral. A stop meanwhile halts the robot and raises
        RobotError saying what was seen."""
        self._stop.clear()
        self._abandon.clear()
        self._busy = "preparing"
        try:
            self._prepare(self._connected())
        except LinkError:
            self._forget_link()
            raise
        except (_Stopped, _Abandoned):
            _, seen = self._halt(self._link)
            seen = "no motion task left, joints still" if seen == "stopped" else seen
            raise RobotError(f"{self.address}: stopped while preparing ({seen})") from None
        finally:
            self._busy = ""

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

    def _check_ready(self, link: Link) -> tuple[int, str | None]:
        """Ask whether the robot is awake with autonomous life off (one ALMemory query); prepare
        it again when not (a robot that rebooted comes back asleep, autonomous life on). The calls
        sent, and a warning when it had to be prepared again."""
        sent = 1
        try:
            awake, state = self._await(link, [link.start("ALMemory", "getListData", READY_KEYS)], self.call_timeout)[0]
        except (_Stopped, _Abandoned, LinkError):
            raise
        except RobotError:
            # A robot whose memory lacks a key (never raised since it booted): ask the two
            # services themselves (two calls more).
            awake, state = self._await(link, [link.start("ALMotion", "robotIsWakeUp"),
                                              link.start("ALAutonomousLife", "getState")], self.call_timeout)
            sent += 2
        if awake and state == LIFE_OFF:
            return sent, None
        sent += self._prepare(link)
        return sent, (f"the robot was {'awake' if awake else 'asleep'} with autonomous life {state!r} "
                      "(restarted or rested?): prepared again before playing")

    def play(self, animation: Animation) -> PlaybackReport:
        with self._lock:
            self._stop.clear()
            self._abandon.clear()
            self._busy = "playing"
            try:
                return self._play(animation)
            finally:
                self._busy = ""

    def _play(self, animation: Animation) -> PlaybackReport:
        started = utcnow()
        calls, warnings, nominal, ramp = 0, [], 0.0, 0.0

        def report(completed: bool, reason: str = "") -> PlaybackReport:
            return PlaybackReport(animation.id, self.address, started, utcnow(), completed, reason,
                                  calls, warnings, nominal, ramp)

        link, moving = None, False
        try:
            link = self._connected()
            sent, ready_warning = self._check_ready(link)
            calls += sent
            current = self._await(link, [link.start("ALMotion", "getAngles", list(JOINT_NAMES), True)],
                                  self.call_timeout)[0]
            calls += 1
            timeline = make_safe(animation, dict(zip(JOINT_NAMES, current)), self.safety)
            warnings = [ready_warning] * bool(ready_warning) + timeline.warnings
            nominal, ramp = timeline.duration, timeline.ramp
            motion, *leds = build_calls(timeline)
            pending = [link.start(motion.service, motion.method, *motion.args)]
            moving = True
            sent = time.monotonic()  # the robot starts the motion's clock about now
            for c in leds:
                # Each LED list is timed from the motion's start, however long the sending took,
                # and ends by fading to neutral: no animation's last colour stays on through the
                # rating that follows.
                c = _ending_neutral(shifted(c, time.monotonic() - sent))
                pending.append(link.start(c.service, c.method, *c.args))
            calls += 1 + len(leds)
            failure = self._wait(link, pending[:1], time.monotonic() + timeline.duration + self.end_margin)
            if failure is None:  # back to StandInit while the eyes fade to neutral
                pending.append(link.start("ALRobotPosture", "goToPosture", "StandInit", POSTURE_SPEED))
                calls += 1
                failure = self._wait(link, pending[1:], time.monotonic() + self.posture_timeout)
            if failure is None:
                return report(True)
        except UnsafeAnimationError as exc:
            return report(False, f"refused: {exc}")
        except (_Stopped, _Abandoned):
            failure = "stopped"
        except LinkError as exc:
            self._forget_link()
            failure = str(exc)
        except RobotError as exc:
            failure = str(exc)
        if failure != "stopped" and not moving:
            return report(False, failure)  # nothing of this play moves the robot
        # The robot may still be moving (stopped, stuck, or out of reach): halt it and say what was seen.
        sent, seen = self._halt(self._link)
        calls += sent
        return report(False, seen if failure == "stopped" else f"{failure}; {seen}")

    def _wait(self, link: Link, pending: list[Pending], deadline: float) -> str | None:
        """Wait for every call to finish; the reason of the failure, or None."""
        for p in pending:
            while not p.done(POLL):
                if self._stop.is_set() or self._abandon.is_set():
                    return "stopped"
                if link.dropped.is_set():
                    return f"connection to {self.address} lost during the animation"
                if time.monotonic() > deadline:
                    return f"the robot did not finish {p.what} in time (the timeline +{self.end_margin:g} s)"
            if p.error() is not None:
                link.dropped.wait(0.2)  # libqi may report the error just before the disconnection
                if link.dropped.is_set() or not link.connected:
                    return f"connection to {self.address} lost during the animation ({p.error()})"
                return f"{p.what} failed on the robot: {p.error()}"
            if p.what == "ALRobotPosture.goToPosture" and p.value() is False:
                return f"{self.address}: the robot could not return to StandInit"
        return None

    def _halt(self, link: Link | None) -> tuple[int, str]:
        """Cancel the robot's motion and fade its eyes to neutral, then watch it until it is seen
        still: no motion task left and two angle readings SETTLE_S apart within SETTLE_RAD. A
        dropped connection is opened again (and the cancel sent again: it may not have arrived)
        within the same ``stop_timeout``. Returns the calls sent and what was seen: "stopped",
        or why the stop was not confirmed. A robot that answered nothing meanwhile is taken as
        not answering: its link is dropped and :meth:`rest` does not wait on its motion."""
        deadline = time.monotonic() + self.stop_timeout
        calls, cancelled, answered, still = 0, False, False, None
        seen = "it did not answer"
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or self._abandon.is_set():
                break
            try:
                if link is None or not link.connected:
                    self._forget_link()
                    link = self._connected(remaining)
                    cancelled = False
                if not cancelled:
                    for service, method, args in (("ALMotion", "killTasksUsingResources", (list(JOINT_NAMES),)),
                                                  NEUTRAL_EYES_CALL):
                        link.start(service, method, *args)  # answered or not, the queries below tell
                        calls += 1
                    cancelled = True
                queries = [link.start("ALMotion", "getTaskList"), link.start("ALMotion", "getAngles", list(JOINT_NAMES), True)]
                calls += 2
                tasks, angles = self._await(link, queries, remaining, stop=False)
                answered = True
                if tasks:
                    seen, still = f"motion tasks still running: {', '.join(str(t[0]) for t in tasks)}", None
                elif still is not None and max(abs(a - b) for a, b in zip(angles, still)) <= SETTLE_RAD:
                    return calls, "stopped"
                else:
                    if still is not None:
                        moved = max(abs(a - b) for a, b in zip(angles, still))
                        seen = f"no motion task, but the joints still moved {moved:.3f} rad in {SETTLE_S:g} s"
                    still = list(angles)
                self._abandon.wait(SETTLE_S)
            except _Abandoned:
                break
            except LinkError as exc:
                lost = link is None or not link.connected
                seen = f"connection lost: {exc}" if lost else f"it did not answer: {exc}"
                self._forget_link()
                link = None
                if not lost:
                    break  # answered nothing within the whole window: waiting more would not help
                self._abandon.wait(RETRY_PAUSE)
            except RobotError as exc:  # the robot refused a query: it cannot show it is still
                seen = str(exc)
                break
        if not answered:
            self._answering = False
            self._forget_link()
        if self._abandon.is_set():
            return calls, (f"the operator stopped waiting before the robot confirmed the stop: "
                           f"use the robot's chest button ({seen})")
        return calls, (f"the robot did not confirm the stop within {self.stop_timeout:g} s: "
                       f"use the robot's chest button ({seen})")

    def stop(self) -> None:
        """Stop now: a running play() or prepare() ends (the report or error says what the robot
        was seen to do); when nothing runs, the robot is halted here. Nothing happens while it
        rests (resting is the end of a stop)."""
        self._stop.set()
        if not self._busy and self._link is not None and self._link.connected:
            self._halt(self._link)

    def abandon(self) -> None:
        """Stop waiting on the robot (the operator's second Ctrl-C): every wait ends at once;
        :meth:`rest` then only restores autonomous life, waiting at most ``stop_timeout``."""
        self._abandon.set()

    def rest(self) -> str:
        """End of a session: ``ALMotion.rest()`` (the robot goes to its rest posture, motors
        off, checked by its stiffness), then autonomous life and its abilities as :meth:`prepare`
        found them (checked by its state; on a real Pepper, ``solitary`` or ``interactive`` wakes
        it again under its own control). After a dropped connection each of the two steps is
        tried again for up to ``rest_retry`` seconds. The motion's rest is skipped for a robot that
        answered nothing when last stopped, or after :meth:`abandon`; autonomous life is still
        restored when the robot answers. Returns what was seen; RobotError says it when a step
        failed."""
        self._busy = "resting"
        try:
            return self._rest()
        finally:
            self._busy = ""

    def _rest(self) -> str:
        seen: list[str] = []
        failed = False
        steps = []
        # After abandon(), or on a robot that answered nothing when it was stopped, autonomous
        # life is given no longer than a stop would have taken.
        short = self._abandon.is_set() or not self._answering
        if self._abandon.is_set():
            seen.append("not put to rest (the operator stopped waiting)")
            failed = True
        elif not self._answering:
            seen.append(f"not put to rest: {self.address} did not answer when it was last stopped")
            failed = True
        else:
            steps.append(self._rest_motion)
        if self.found_life is not None:
            steps.append(lambda link: self._restore_life(
                link, self.stop_timeout if short or self._abandon.is_set() else self.posture_timeout))
        for step in steps:
            if failed and not self._reached:
                break  # a robot never reached: the next step would only wait out another connect
            # Each step has its own bound: autonomous life is tried again after a dropped
            # connection even when the motion's rest used up its time.
            deadline = time.monotonic() + self.rest_retry
            drops = 0
            while True:
                try:
                    seen.append(step(self._connected(max(deadline - time.monotonic(), 0.1))))
                    if drops:
                        seen[-1] += f" (after {drops} dropped connection{'s' * (drops > 1)})"
                    break
                except _Abandoned:  # the motion's rest is not waited for: on to autonomous life
                    seen.append("not put to rest (the operator stopped waiting)")
                    failed = True
                    break
                except LinkError as exc:
                    lost = self._link is None or not self._link.connected
                    self._forget_link()
                    # Tried again only after a dropped connection: a robot never reached is not.
                    if lost and self._reached and time.monotonic() + RETRY_PAUSE < deadline and not self._abandon.is_set():
                        drops += 1
                        self._abandon.wait(RETRY_PAUSE)
                        continue
                    tries = f" (tried {drops + 1} times over {self.rest_retry:g} s)" if drops else ""
                    seen.append(f"{exc}{tries}")
                    failed = True
                    break
                except RobotError as exc:
                    seen.append(str(exc))
                    failed = True
                    break
        if failed:
            raise RobotError("; ".join(seen))
        return "; ".join(seen)

    def _rest_motion(self, link: Link) -> str:
        self._await(link, [link.start("ALMotion", "rest")], self.posture_timeout, stop=False)
        stiffness = self._await(link, [link.start("ALMotion", "getStiffnesses", list(JOINT_NAMES))],
                                self.call_timeout, stop=False)[0]
        highest = max(map(float, stiffness))
        if highest > RESTED_STIFFNESS:
            raise RobotError(f"not put to rest: after ALMotion.rest a joint's stiffness is still {highest:.2f}")
        return "it rests (stiffness off)"

    def _restore_life(self, link: Link, timeout: float) -> str:
        # Not cut short by abandon(): the robot should not be left with autonomous life off.
        state, abilities = self.found_life
        self._await(link, [link.start("ALAutonomousLife", "setAutonomousAbilityEnabled", a, on)
                           for a, on in abilities.items()], min(timeout, self.call_timeout), stop=False, abandon=False)
        self._await(link, [link.start("ALAutonomousLife", "setState", state)], timeout, stop=False, abandon=False)
        now = self._await(link, [link.start("ALAutonomousLife", "getState")], min(timeout, self.call_timeout),
                          stop=False, abandon=False)[0]
        if now != state:
            raise RobotError(f"autonomous life is {now!r} after setting it back to {state!r}")
        return f"autonomous life {state!r} restored"

    def status(self) -> RobotStatus:
        """Reachability, and the current posture and eye LEDs read from the robot."""
        try:
            link = self._connected()
            angles = link.call("ALMotion", "getAngles", list(JOINT_NAMES), True)
            pending = [link.start("ALLeds", "getIntensity", led_device(c[0], int(c[1]), c[2])) for c in LED_COLUMNS]
            leds = [float(p.value()) if p.done(self.call_timeout) and p.error() is None else 0.0 for p in pending]
            return RobotStatus(self.address, True, self._busy == "playing", "connected",
                               dict(zip(JOINT_NAMES, map(float, angles))), leds)
        except RobotError as exc:
            self._forget_link()
            return RobotStatus(self.address, False, self._busy == "playing", str(exc))
