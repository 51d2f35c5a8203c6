"""A Pepper driven through NAOqi (a real robot at tcp://ROBOT_IP:9559, or the fake Pepper).

``play()`` sends the whole animation as one ``ALMotion.angleInterpolation`` and 16
``ALLeds.fadeListRGB`` lists, started together (each LED list timed from the motion's start) so
the robot's own timeline keeps the time, waits
for them with a deadline, then returns to StandInit: 19 calls per animation, with the
``getAngles`` that places the ramp. A dropped connection or a robot that stops answering ends the
play with a failed report within ``timeline + end_margin`` seconds (calls: ``call_timeout``);
the next call connects again.
"""
from __future__ import annotations

import threading
import time

from generator.animation import Animation
from robot.base import PlaybackReport, Robot, RobotError, RobotStatus, utcnow
from robot.pepper import AUTONOMOUS_ABILITIES, JOINT_NAMES, LED_COLUMNS, led_device
from robot.qi_link import Link, LinkError
from robot.safety import SafetySettings, UnsafeAnimationError, make_safe
from robot.timeline import build_calls, shifted

POSTURE_SPEED = 0.5  # fraction of maximum speed for goToPosture("StandInit")
POLL = 0.05          # seconds between checks for stop() while waiting on the robot


class NaoqiRobot(Robot):
    """A robot at ``address`` (``tcp://HOST:PORT``) reached through libqi."""

    def __init__(self, address: str, connect_timeout: float = 5.0, call_timeout: float = 5.0,
                 end_margin: float = 3.0, posture_timeout: float = 15.0,
                 safety: SafetySettings = SafetySettings()):
        self.address = address
        self.connect_timeout = connect_timeout
        self.call_timeout = call_timeout
        self.end_margin = end_margin
        self.posture_timeout = posture_timeout
        self.safety = safety
        self._link: Link | None = None
        self._lock = threading.Lock()  # one play at a time
        self._stop = threading.Event()
        self._playing = False

    # --- connection ---------------------------------------------------------------------------
    def _connected(self) -> Link:
        """The open link, connecting (again) when there is none or it was lost."""
        if self._link is None or not self._link.connected:
            if self._link is not None:
                self._link.close()
            self._link = None
            self._link = Link(self.address, self.connect_timeout, self.call_timeout).connect()
        return self._link

    def _forget_link(self) -> None:
        if self._link is not None:
            self._link.close()
        self._link = None

    def close(self) -> None:
        self._forget_link()

    # --- the interface ------------------------------------------------------------------------
    def prepare(self) -> None:
        """Autonomous life and its abilities off, wake up, StandInit."""
        try:
            link = self._connected()
            link.call("ALAutonomousLife", "setState", "disabled")
            for ability in AUTONOMOUS_ABILITIES:
                link.call("ALAutonomousLife", "setAutonomousAbilityEnabled", ability, False)
            link.call("ALMotion", "wakeUp", timeout=self.posture_timeout)
            if link.call("ALRobotPosture", "goToPosture", "StandInit", POSTURE_SPEED, timeout=self.posture_timeout) is False:
                raise RobotError(f"{self.address}: the robot could not reach StandInit")
        except LinkError:
            self._forget_link()
            raise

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

        try:
            link = self._connected()
            current = link.call("ALMotion", "getAngles", list(JOINT_NAMES), True)
            calls += 1
            timeline = make_safe(animation, dict(zip(JOINT_NAMES, current)), self.safety)
            warnings, nominal, ramp = timeline.warnings, timeline.duration, timeline.ramp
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
            link.call("ALRobotPosture", "goToPosture", "StandInit", POSTURE_SPEED, timeout=self.posture_timeout)
            calls += 1
            return report(True)
        except UnsafeAnimationError as exc:
            return report(False, f"refused: {exc}")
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
        """Stop motion and LEDs on the robot (best effort); the number of calls sent."""
        sent = 0
        for service, method, args in (("ALMotion", "killTasksUsingResources", (list(JOINT_NAMES),)),
                                      ("ALLeds", "reset", ("FaceLeds",))):
            try:
                link.call(service, method, *args)
            except RobotError:
                pass
            sent += 1
        return sent

    def stop(self) -> None:
        """Stop now: a running play() ends with ``reason="stopped"``; the robot's motion and LED
        tasks are cancelled (in the playing thread, or here when nothing plays)."""
        self._stop.set()
        if not self._playing and self._link is not None and self._link.connected:
            self._cancel(self._link)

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
