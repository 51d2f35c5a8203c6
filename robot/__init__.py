"""The robot layer: one interface (:mod:`robot.base`), a Pepper through NAOqi (:mod:`robot.naoqi`),
a simulated Pepper that speaks NAOqi (:mod:`robot.fake_pepper`) and the virtual Pepper
(:mod:`robot.virtual`, drawn in the browser by ``static/robot/virtual_pepper.js``)."""
from __future__ import annotations

import re

from robot.base import PlaybackReport, Robot, RobotError, RobotStatus

__all__ = ["connect", "PlaybackReport", "Robot", "RobotError", "RobotStatus"]

_TCP = re.compile(r"^tcp://[^:/\s]+:\d{1,5}$")


def connect(address: str, **options) -> Robot:
    """The robot at ``address``: ``"virtual"`` or ``"tcp://HOST:PORT"`` (NAOqi; a real Pepper
    listens on port 9559). NAOqi robots connect on first use and again after a lost connection;
    ``options`` go to :class:`robot.naoqi.NaoqiRobot` (timeouts, safety settings)."""
    if address == "virtual":
        from robot.virtual import VirtualRobot

        return VirtualRobot(**options)
    if _TCP.match(address or ""):
        from robot.naoqi import NaoqiRobot  # imports qi only when a NAOqi robot is asked for

        return NaoqiRobot(address, **options)
    raise RobotError(f"robot address must be 'virtual' or 'tcp://HOST:PORT' (e.g. tcp://192.168.1.10:9559), got {address!r}")
