"""The virtual Pepper on the server side.

The virtual Pepper is drawn by the browser (``robot/static/robot/virtual_pepper.js``). On the
server, :class:`VirtualRobot` keeps the same timeline as a real robot would: ``play()`` applies the
safety layer, publishes what it plays (a small JSON file, so that every process sees it), waits
for the timeline to end and reports; ``status()`` gives the posture and eye LEDs at this moment,
which the twin view shows. Nothing is sent anywhere: ``calls`` is 0.
"""
from __future__ import annotations

import json
import os
import tempfile
import threading
import time
from pathlib import Path

from robot.animation import Animation
from robot.base import PlaybackReport, Robot, RobotStatus, utcnow
from robot.pepper import JOINT_NAMES, LED_COLUMNS, NEUTRAL_EYES, STAND_INIT
from robot.safety import SafetySettings, UnsafeAnimationError, make_safe


def default_state_path() -> Path:
    """``VAR_DIR/robot/virtual_robot.json`` under Django settings, else the temp directory."""
    try:
        from django.conf import settings

        base = Path(settings.VAR_DIR)
    except Exception:  # outside Django (plain Python use): no settings to read
        base = Path(tempfile.gettempdir())
    return base / "robot" / "virtual_robot.json"


def neutral_leds() -> list[float]:
    """The 48 LED values of the neutral eyes (``NEUTRAL_EYES`` on every LED)."""
    return [float(v) for v in NEUTRAL_EYES] * (len(LED_COLUMNS) // 3)


class VirtualRobot(Robot):
    """The robot address ``"virtual"``."""

    address = "virtual"

    def __init__(self, state_path: Path | None = None, safety: SafetySettings = SafetySettings()):
        self.state_path = Path(state_path) if state_path else default_state_path()
        self.safety = safety
        self._stop = threading.Event()

    def _write(self, state: dict) -> None:
        self.state_path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.state_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(state), encoding="utf-8")
        os.replace(tmp, self.state_path)  # readers never see a half-written file

    def _read(self) -> dict:
        try:
            return json.loads(self.state_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}

    def prepare(self) -> None:
        self._write({"posture": STAND_INIT, "leds": neutral_leds()})

    def rest(self) -> None:
        """Nothing to power down: the virtual Pepper stands at StandInit with neutral eyes."""
        self.stop()
        self.prepare()

    def play(self, animation: Animation) -> PlaybackReport:
        started = utcnow()
        self._stop.clear()
        posture = self.status().posture or STAND_INIT
        try:
            timeline = make_safe(animation, posture, self.safety)
        except UnsafeAnimationError as exc:
            return PlaybackReport(animation.id, self.address, started, utcnow(), False, f"refused: {exc}")
        self._write({"animation": animation.to_dict(), "started": time.time(), "from": posture,
                     "safety": self.safety.__dict__})
        t0 = time.monotonic()
        stopped = self._stop.wait(timeline.duration)
        joints, _ = timeline.posture_at(time.monotonic() - t0 if stopped else timeline.duration)
        # As on the NAOqi robot, the eyes end in the neutral colour.
        self._write({"posture": dict(zip(JOINT_NAMES, map(float, joints))), "leds": neutral_leds()})
        return PlaybackReport(animation.id, self.address, started, utcnow(), not stopped,
                              "stopped" if stopped else "", 0, timeline.warnings, timeline.duration,
                              timeline.ramp)

    def stop(self) -> None:
        self._stop.set()

    def status(self) -> RobotStatus:
        state = self._read()
        if "animation" not in state:
            return RobotStatus(self.address, True, False, "idle", state.get("posture") or dict(STAND_INIT),
                               state.get("leds") or neutral_leds())
        animation = Animation.from_dict(state["animation"], str(self.state_path))
        timeline = make_safe(animation, state["from"], SafetySettings(**state["safety"]))
        elapsed = time.time() - state["started"]
        joints, leds = timeline.posture_at(elapsed)
        playing = elapsed < timeline.duration
        return RobotStatus(self.address, True, playing, f"playing {animation.id}" if playing else "idle",
                           dict(zip(JOINT_NAMES, map(float, joints))),
                           [float(v) for v in leds] if playing else neutral_leds())
