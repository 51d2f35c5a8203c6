"""How long an operator waits on a faulty robot, and what the robot layer then says: NaoqiRobot
with its default timeouts on the fake Pepper over libqi, in real time, with the 285-frame
animation (11.9 s timeline with its ramp).

1. A frozen robot (it stops answering 1 s into the motion, connection open): seconds from
   play() to the failed report, against the documented bound timeline + end_margin (3 s) +
   stop_timeout (2 s); then rest(), which does not wait on its motion.
2. stop() 1 s into the motion (what Ctrl-C does in ``manage.py play``): seconds to the report,
   on a robot that cancels at once, one slow to cancel (its motion goes on 0.5 s), one whose
   ALMotion answers one call at a time (the stop cannot be confirmed: bound stop_timeout), and
   one that drops the connection as the cancel arrives; and what each report says.
3. rest() on a robot that drops the connection on its first two ALMotion.rest calls.
4. A robot restarted between two plays (asleep, autonomous life on): the extra seconds of the
   play that prepares it again, against a play on a ready robot.

Run: python bench/robot_faults.py   (about 60 s, mostly waiting)
"""
from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from playback import bench_animation  # noqa: E402
from robot.base import RobotError  # noqa: E402
from robot.fake_pepper import FakePepper  # noqa: E402
from robot.naoqi import NaoqiRobot  # noqa: E402


def _pepper(**faults) -> FakePepper:
    pepper = FakePepper(speed=1.0, **faults)
    pepper.serve("tcp://127.0.0.1:0")
    return pepper


def frozen() -> tuple[float, float, float, str]:
    """(seconds to the failed report, nominal timeline seconds, seconds of rest(), what rest said)."""
    pepper = _pepper()
    robot = NaoqiRobot(pepper.endpoint)
    try:
        robot.prepare()
        pepper.freeze_after = 1.0
        t0 = time.monotonic()
        report = robot.play(bench_animation())
        assert not report.completed
        failed = time.monotonic() - t0
        t1 = time.monotonic()
        try:
            said = robot.rest()
        except RobotError as exc:
            said = str(exc)
        return failed, report.nominal, time.monotonic() - t1, said
    finally:
        robot.close()
        pepper.close()


def stopped(**faults) -> tuple[float, str]:
    """(seconds from stop() 1 s into the motion to the report, the report's reason)."""
    pepper = _pepper()
    robot = NaoqiRobot(pepper.endpoint)
    try:
        robot.prepare()
        for name, value in faults.items():  # after prepare(): the faults are the stop's
            setattr(pepper, name, value)
        when: list[float] = []
        threading.Timer(1.0, lambda: (when.append(time.monotonic()), robot.stop())).start()
        report = robot.play(bench_animation())
        return time.monotonic() - when[0], report.reason
    finally:
        robot.close()
        pepper.close()


def rest_with_drops() -> tuple[float, str]:
    pepper = _pepper()
    robot = NaoqiRobot(pepper.endpoint)
    try:
        robot.prepare()
        pepper.drop_on = {"ALMotion.rest": 2}
        t0 = time.monotonic()
        said = robot.rest()
        return time.monotonic() - t0, said
    finally:
        robot.close()
        pepper.close()


def restarted() -> tuple[float, float]:
    """(seconds of a play on a ready robot, of the play after a restart)."""
    pepper = FakePepper(speed=4.0)  # faster timeline; goToPosture scales with it
    pepper.serve("tcp://127.0.0.1:0")
    robot = NaoqiRobot(pepper.endpoint)
    try:
        robot.prepare()
        ready = robot.play(bench_animation()).duration
        pepper.restart()
        pepper.listening.wait(2.0)
        again = robot.play(bench_animation())
        assert again.completed and any("prepared again" in w for w in again.warnings)
        return ready, again.duration
    finally:
        robot.close()
        pepper.close()


def main() -> None:
    robot = NaoqiRobot("tcp://127.0.0.1:9559")
    failed, nominal, rest_s, said = frozen()
    bound = nominal + robot.end_margin + robot.stop_timeout
    print(f"frozen robot, {nominal:.1f} s timeline: failed report after {failed:.2f} s "
          f"(bound timeline + {robot.end_margin:g} + {robot.stop_timeout:g} = {bound:.1f} s); "
          f"rest() {rest_s:.2f} s: {said}")
    for label, faults in (("cancels at once", {}), ("slow to cancel (0.5 s)", {"cancel_delay": 0.5}),
                          ("ALMotion one call at a time", {"serial": ("ALMotion",)}),
                          ("drops the connection on the cancel", {"drop_on": {"ALMotion.killTasksUsingResources": 1}})):
        seconds, reason = stopped(**faults)
        print(f"stop() 1 s into the motion, robot {label}: report {seconds:.3f} s later: {reason}")
    seconds, said = rest_with_drops()
    print(f"rest() with the first two ALMotion.rest calls dropped: {seconds:.2f} s: {said}")
    ready, again = restarted()
    print(f"play at 4x speed on a ready robot {ready:.2f} s; after a restart (prepared again) {again:.2f} s "
          f"(+{again - ready:.2f} s)")


if __name__ == "__main__":
    main()
