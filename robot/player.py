"""Play one animation on a robot from the command line (``manage.py play``)."""
from __future__ import annotations

from robot import connect
from robot.base import PlaybackReport
from robot.catalogue import find_animation


def _study(study: str | None):
    """The named study, else the most recently created one; None when there is none."""
    from study.models import Study  # lazily: the robot layer does not need the study app

    studies = Study.objects.order_by("-created_at")
    if study:
        row = studies.filter(name=study).first()
        if row is None:
            raise LookupError(f"no study named {study!r}")
        return row
    return studies.first()


def configured_robot(study: str | None = None) -> str:
    """The study's robot address (``Study.robot_address``): the named study, else the most
    recently created one; ``"virtual"`` when there is no study."""
    row = _study(study)
    return row.robot_address if row else "virtual"


def play_animation(ref: str, address: str | None = None, study: str | None = None) -> PlaybackReport:
    """Find ``ref`` (stimulus id or file; with ``study``, a generated id of that study's library
    version), prepare the robot at ``address`` (default: the study's robot) and play it; the
    playback report."""
    animation = find_animation(ref, _study(study).library_id if study else None)
    robot = connect(address or configured_robot(study))
    try:
        robot.prepare()
        return robot.play(animation)
    finally:
        close = getattr(robot, "close", None)
        if close:
            close()
