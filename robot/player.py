"""Play one animation on a robot, as an operator at the command line does (``manage.py play``).

The operator can stop the robot with Ctrl-C (SIGINT) or SIGTERM: the robot's motion is cancelled
and its eyes fade to neutral, the robot is watched until it is seen still (or not, within its
stop timeout), it rests and gets its autonomous life back, and :class:`PlayInterrupted` says
what was seen of each. A second signal stops waiting on the robot: autonomous life is still
restored when the robot answers at once. The robot rests and gets its autonomous life back after
every play, completed or not.
"""
from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Callable

from robot import connect
from robot.animation import Animation
from robot.base import PlaybackReport, RobotError
from robot.catalogue import find_animation

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class PlayInterrupted(RobotError):
    """A play stopped by SIGINT or SIGTERM; ``exit_code`` is 128 + the first signal's number.
    The message says what was seen of the stop (``stopped``) and of the rest (``rested``)."""

    def __init__(self, signals: list[int], animation_id: str, report: PlaybackReport | None,
                 stopped: str, rested: str):
        self.signum = signals[0]
        self.exit_code = 128 + self.signum
        self.report = report
        name = signal.Signals(self.signum).name
        again = f", then {signal.Signals(signals[1]).name} (stopped waiting on the robot)" if len(signals) > 1 else ""
        when = f" {report.duration:.1f} s into {animation_id}" if report is not None else f" before {animation_id} started"
        super().__init__(f"interrupted by {name}{again}{when}: {stopped}; {rested}")


@contextlib.contextmanager
def on_stop_signals(handler: Callable[[int], None]) -> Iterator[None]:
    """Call ``handler(signum)`` on SIGINT and SIGTERM inside the block (the main thread only;
    elsewhere signals cannot be caught and nothing changes); the previous handlers after it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, lambda signum, frame: handler(signum)) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _stop_seen(report: PlaybackReport | None, prepare_error: str) -> str:
    """What was seen of the stop, for the operator."""
    if report is None:
        return prepare_error or "the robot had not started moving"
    if report.completed:
        return "the animation had completed"
    if report.reason == "stopped":
        return "stopped (no motion task left, joints still)"
    return report.reason


def play_animation(ref: str | Animation, address: str) -> PlaybackReport:
    """Play ``ref`` (an :class:`Animation`, a stimulus id or a .json/.csv file) on the robot at
    ``address``: prepare, play, then rest it and restore its autonomous life (a failure to rest
    becomes a warning of the report). SIGINT or SIGTERM stops the robot and raises
    :class:`PlayInterrupted` once the robot is seen still and at rest, or its waits ran out; a
    second signal ends the waits at once (``Robot.abandon``)."""
    animation = ref if isinstance(ref, Animation) else find_animation(ref)
    robot = connect(address)
    received: list[int] = []

    def on_signal(signum: int) -> None:
        received.append(signum)
        if len(received) == 1:
            robot.stop()
        else:  # the operator insists: stop waiting on the robot
            robot.abandon()

    report, prepare_error, rested = None, "", "it was not reached"
    # The handlers stay until the connection is closed: a signal at any point is handled the
    # same way (no KeyboardInterrupt traceback).
    with on_stop_signals(on_signal):
        try:
            try:
                robot.prepare()
            except RobotError as exc:
                if not received:
                    raise  # not reached or not ready: nothing to put to rest
                prepare_error = str(exc)
            else:
                if not received:
                    report = robot.play(animation)
            # The session ends: the robot rests with its autonomous life back, however it ended.
            try:
                rested = robot.rest() or "it rests"
            except RobotError as exc:
                rested = str(exc)
                if report is not None:
                    report.warnings.append(f"after the play: {rested}")
        finally:
            close = getattr(robot, "close", None)
            if close:
                close()
    if received:
        raise PlayInterrupted(received, animation.id, report, _stop_seen(report, prepare_error), rested)
    return report
