"""Play one animation on a robot, as an operator at the command line does (``manage.py play``).

The operator can stop the robot with Ctrl-C (SIGINT) or SIGTERM: the robot's motion is cancelled,
its eyes fade to neutral, it rests and gets its autonomous life back, and :class:`PlayInterrupted`
says so. The robot rests and gets its autonomous life back after every play, completed or not.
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
    """A play stopped by SIGINT or SIGTERM; ``exit_code`` is 128 + the signal's number."""

    def __init__(self, signum: int, animation_id: str, report: PlaybackReport | None, rested: str):
        self.signum = signum
        self.exit_code = 128 + signum
        self.report = report
        when = f" {report.duration:.1f} s into {animation_id}" if report is not None else f" before {animation_id} started"
        super().__init__(f"interrupted by {signal.Signals(signum).name}{when}: the robot was stopped "
                         f"(motion cancelled, eyes neutral); {rested}")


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


def play_animation(ref: str | Animation, address: str) -> PlaybackReport:
    """Play ``ref`` (an :class:`Animation`, a stimulus id or a .json/.csv file) on the robot at
    ``address``: prepare, play, then rest it and restore its autonomous life (a failure to rest
    becomes a warning of the report). SIGINT or SIGTERM stops the robot and raises
    :class:`PlayInterrupted`; a second one gives up at once (KeyboardInterrupt)."""
    animation = ref if isinstance(ref, Animation) else find_animation(ref)
    robot = connect(address)
    received: list[int] = []

    def stop(signum: int) -> None:
        if received:  # the operator insists: leave now, without waiting on the robot
            raise KeyboardInterrupt
        received.append(signum)
        robot.stop()

    report, rested = None, "it was not reached"
    try:
        with on_stop_signals(stop):
            try:
                robot.prepare()
            except RobotError:
                if not received:
                    raise  # not reached or not ready: nothing to put to rest
            else:
                if not received:
                    report = robot.play(animation)
            # The session ends: the robot rests with its autonomous life back, however it ended.
            try:
                robot.rest()
                rested = "it rests, autonomous life restored"
            except RobotError as exc:
                rested = f"it could not be put to rest: {exc}"
                if report is not None:
                    report.warnings.append(rested)
    finally:
        close = getattr(robot, "close", None)
        if close:
            close()
    if received:
        raise PlayInterrupted(received[0], animation.id, report, rested)
    return report
