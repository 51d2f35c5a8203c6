"""Play one animation on a robot from the command line (``manage.py play``)."""
from __future__ import annotations

from robot import connect
from robot.base import PlaybackReport
from robot.catalogue import find_animation


def configured_robot(study: str | None = None) -> str:
    """The study's robot address (``Study.robot_address``): the named study, else the most
    recently created one; ``"virtual"`` when there is no study."""
    from study.models import Study  # lazily: the robot layer does not need the study app

    studies = Study.objects.order_by("-created_at")
    if study:
        row = studies.filter(name=study).first()
        if row is None:
            raise LookupError(f"no study named {study!r}")
        return row.robot_address
    row = studies.first()
    return row.robot_address if row else "virtual"


def play_animation(ref: str, address: str | None = None, study: str | None = None) -> PlaybackReport:
    """Find ``ref`` (stimulus id or file), prepare the robot at ``address`` (default: the study's
    robot) and play it; the playback report."""
    animation = find_animation(ref)
    robot = connect(address or configured_robot(study))
    try:
        robot.prepare()
        return robot.play(animation)
    finally:
        close = getattr(robot, "close", None)
        if close:
            close()
