"""Fixtures of the robot tests: a NAOqi robot on the fake Pepper (``tests/conftest.py``), and
synthetic animations."""
from __future__ import annotations

import numpy as np
import pytest

from robot.animation import Animation
from robot.pepper import JOINT_NAMES, LED_COLUMNS, STAND_INIT


def wave_animation(n_frames: int = 285, fps: float = 25.0, amplitude: float = 0.6, id: str = "wave") -> Animation:
    """StandInit with both arms and the head swinging, and eye LEDs cycling through colours."""
    t = np.arange(n_frames) / fps
    joints = np.tile([STAND_INIT[n] for n in JOINT_NAMES], (n_frames, 1))
    s = np.sin(2 * np.pi * t / (n_frames / fps))
    for name, scale in (("LShoulderPitch", -1.0), ("RShoulderPitch", -0.5), ("HeadYaw", 0.4), ("LHand", 0.3)):
        joints[:, JOINT_NAMES.index(name)] += scale * amplitude * s
    leds = np.zeros((n_frames, len(LED_COLUMNS)))
    for i, col in enumerate(LED_COLUMNS):
        phase = {"R": 0.0, "G": 2.1, "B": 4.2}[col[-1]] + int(col[1]) * 0.3
        leds[:, i] = 0.5 + 0.5 * np.sin(2 * np.pi * t / 3.0 + phase)
    return Animation(id, joints, leds, fps)


@pytest.fixture
def animation() -> Animation:
    return wave_animation()


@pytest.fixture
def naoqi_robot(fake_pepper):
    """A NaoqiRobot connected to :func:`fake_pepper`, with short timeouts."""
    from robot.naoqi import NaoqiRobot

    robot = NaoqiRobot(fake_pepper.endpoint, connect_timeout=2.0, call_timeout=2.0, end_margin=1.0)
    yield robot
    robot.close()
