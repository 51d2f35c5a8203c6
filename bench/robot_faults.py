"""How long an operator waits on a faulty robot: NaoqiRobot with its default timeouts on the fake
Pepper over libqi, in real time, with the 285-frame animation (11.9 s timeline with its ramp).

1. A frozen robot (it stops answering 1 s into the motion, connection open): seconds from
   play() to the failed report, against the documented bound timeline + end_margin (3 s) +
   cancel_timeout (1 s); baseline in the same process: the earlier cancel, two calls one after
   the other, each waiting call_timeout (5 s).
2. stop() 1 s into the motion (what Ctrl-C does in ``manage.py play``): seconds to the report.
3. A robot restarted between two plays (asleep, autonomous life on): the extra seconds of the
   play that prepares it again, against a play on a ready robot.

Run: python bench/robot_faults.py   (about 50 s, mostly waiting)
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
from robot.fake_pepper import FakePepper  # noqa: E402
from robot.naoqi import NaoqiRobot  # noqa: E402
from robot.pepper import JOINT_NAMES  # noqa: E402
from robot.qi_link import Link  # noqa: E402
from robot.base import RobotError  # noqa: E402


class SerialCancel(NaoqiRobot):
    """The baseline: the earlier cancel, each call waiting up to ``call_timeout`` in turn."""

    def _cancel(self, link: Link) -> int:
        for service, method, args in (("ALMotion", "killTasksUsingResources", (list(JOINT_NAMES),)),
                                      ("ALLeds", "reset", ("FaceLeds",))):
            try:
                link.call(service, method, *args)
            except RobotError:
                pass
        return 2


def frozen(cls: type[NaoqiRobot]) -> tuple[float, float]:
    """(seconds to the failed report, nominal timeline seconds) on a robot that freezes."""
    pepper = FakePepper(speed=1.0)
    pepper.serve("tcp://127.0.0.1:0")
    robot = cls(pepper.endpoint)
    try:
        robot.prepare()
        pepper.freeze_after = 1.0
        t0 = time.monotonic()
        report = robot.play(bench_animation())
        assert not report.completed
        return time.monotonic() - t0, report.nominal
    finally:
        robot.close()
        pepper.close()


def stopped() -> float:
    pepper = FakePepper(speed=1.0)
    pepper.serve("tcp://127.0.0.1:0")
    robot = NaoqiRobot(pepper.endpoint)
    try:
        robot.prepare()
        threading.Timer(1.0, robot.stop).start()
        report = robot.play(bench_animation())
        assert report.reason == "stopped"
        return report.duration - 1.0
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
    now, nominal = frozen(NaoqiRobot)
    before, _ = frozen(SerialCancel)
    bound = nominal + robot.end_margin + robot.cancel_timeout
    print(f"frozen robot, {nominal:.1f} s timeline: failed report after {now:.2f} s "
          f"(bound timeline + {robot.end_margin:g} + {robot.cancel_timeout:g} = {bound:.1f} s); "
          f"serial cancel baseline {before:.2f} s; {before / now:.2f}x")
    print(f"stop() 1 s into the motion: report {stopped():.3f} s later")
    ready, again = restarted()
    print(f"play at 4x speed on a ready robot {ready:.2f} s; after a restart (prepared again) {again:.2f} s "
          f"(+{again - ready:.2f} s)")


if __name__ == "__main__":
    main()
