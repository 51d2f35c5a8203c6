"""The robot interface: what every robot (NAOqi, virtual) offers the rest of the project."""
from __future__ import annotations

import abc
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # robot.animation imports robot.pepper: no import cycle at run time
    from robot.animation import Animation


class RobotError(RuntimeError):
    """A robot that cannot be reached or refuses a command; the message says which and why."""


def utcnow() -> datetime:
    return datetime.now(timezone.utc)


@dataclass
class PlaybackReport:
    """What happened when an animation was played.

    ``completed`` is False when the play was stopped, the robot failed or the connection dropped;
    ``reason`` then says why. ``calls`` counts the remote calls sent for this play; ``warnings``
    lists what the safety layer changed (clamping, slowed segments). ``nominal`` is the planned
    length of the robot's timeline in seconds (ramp to the first frame included)."""

    animation_id: str
    robot: str
    started_at: datetime
    ended_at: datetime
    completed: bool
    reason: str = ""
    calls: int = 0
    warnings: list[str] = field(default_factory=list)
    nominal: float = 0.0
    ramp: float = 0.0

    @property
    def duration(self) -> float:
        """Wall-clock seconds from start to end."""
        return (self.ended_at - self.started_at).total_seconds()

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["started_at"] = self.started_at.isoformat()
        data["ended_at"] = self.ended_at.isoformat()
        data["duration"] = self.duration
        return data

    def summary(self) -> str:
        """A few human-readable lines (what ``manage.py play`` prints)."""
        state = "completed" if self.completed else f"FAILED: {self.reason}"
        lines = [
            f"{self.animation_id} on {self.robot}: {state}",
            f"  started {self.started_at.isoformat(timespec='milliseconds')}, "
            f"ended {self.ended_at.isoformat(timespec='milliseconds')} "
            f"({self.duration:.3f} s; timeline {self.nominal:.3f} s incl. {self.ramp:.3f} s ramp)",
            f"  calls sent: {self.calls}",
        ]
        lines += [f"  warning: {w}" for w in self.warnings]
        return "\n".join(lines)


@dataclass
class RobotStatus:
    """A robot's state: reachable or not, playing or not, and (when known) its posture and eye
    LEDs (``posture``: joint name -> radians; ``leds``: 48 values in ``LED_COLUMNS`` order)."""

    robot: str
    connected: bool
    playing: bool = False
    detail: str = ""
    posture: dict[str, float] | None = None
    leds: list[float] | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class Robot(abc.ABC):
    """A robot that plays animations. Implementations: :class:`robot.naoqi.NaoqiRobot`
    (a real or simulated Pepper over NAOqi) and :class:`robot.virtual.VirtualRobot`."""

    address: str

    @abc.abstractmethod
    def prepare(self) -> None:
        """Make the robot ready for a session (autonomous behaviour off, awake, StandInit)."""

    @abc.abstractmethod
    def play(self, animation: Animation) -> PlaybackReport:
        """Play one animation to its end (or failure) and report; never hangs. The eyes end in
        the neutral colour."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Stop any motion and LED animation now, eyes to the neutral colour
        (``robot.pepper.NEUTRAL_EYES``); callable from another thread or a signal handler."""

    def abandon(self) -> None:
        """Stop waiting on the robot (an operator's second Ctrl-C): waits end at once and
        :meth:`rest` only restores what it can without waiting. Nothing to do for a robot that
        never makes anyone wait."""

    @abc.abstractmethod
    def rest(self) -> str | None:
        """End a session: the robot rests (motors off) and its autonomous life is set back to
        what :meth:`prepare` found. The next play prepares it again. Returns what was seen of
        the robot, when it reports it; raises RobotError saying what failed."""

    @abc.abstractmethod
    def status(self) -> RobotStatus:
        """The robot's current state."""
