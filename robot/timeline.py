"""A safe timeline as NAOqi calls: one ``ALMotion.angleInterpolation`` for every joint and one
``ALLeds.fadeListRGB`` per eye LED (16), started together; 17 calls per animation.

The dataset's own player sent one ``setAngles`` and 16 ``fadeRGB`` calls per frame with a fixed
sleep in between (thousands of calls, timing that drifts); here the robot's own timeline keeps
the time.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from robot.pepper import EYES, JOINT_NAMES, LED_COLUMNS, LEDS_PER_EYE, led_group
from robot.safety import SafeTimeline


@dataclass(frozen=True)
class Call:
    """One remote call: ``service.method(*args)``."""

    service: str
    method: str
    args: tuple[Any, ...]


def rgb_int(rgb: np.ndarray) -> int:
    """(3,) values in [0, 1] -> the 0x00RRGGBB integer ALLeds takes."""
    r, g, b = (int(round(float(v) * 255)) for v in rgb)
    return (r << 16) | (g << 8) | b


def int_rgb(value: int) -> tuple[float, float, float]:
    """The inverse of :func:`rgb_int` (each channel in [0, 1], quantised to 1/255)."""
    return ((value >> 16) & 0xFF) / 255, ((value >> 8) & 0xFF) / 255, (value & 0xFF) / 255


def led_column_index(eye: str, k: int) -> int:
    """Index of the red column of LED ``k`` of ``eye`` in ``LED_COLUMNS`` (green, blue follow)."""
    return LED_COLUMNS.index(f"{eye}{k}R")


def motion_call(timeline: SafeTimeline) -> Call:
    """``angleInterpolation(names, angleLists, timeLists, isAbsolute=True)`` for all 17 joints."""
    times = [float(t) for t in timeline.times]
    angle_lists = [[float(v) for v in timeline.joints[:, j]] for j in range(len(JOINT_NAMES))]
    return Call("ALMotion", "angleInterpolation",
                (list(JOINT_NAMES), angle_lists, [list(times) for _ in JOINT_NAMES], True))


def led_calls(timeline: SafeTimeline) -> list[Call]:
    """``fadeListRGB(group, rgbList, timeList)`` for each of the 16 eye LEDs."""
    times = [float(t) for t in timeline.times]
    calls = []
    for k in range(LEDS_PER_EYE):
        for eye in EYES:
            c = led_column_index(eye, k)
            colours = [rgb_int(row) for row in timeline.leds[:, c:c + 3]]
            calls.append(Call("ALLeds", "fadeListRGB", (led_group(eye, k), colours, list(times))))
    return calls


def shifted(call: Call, seconds: float) -> Call:
    """An ``fadeListRGB`` call with its times ``seconds`` earlier: sent that long after the
    motion started, it then keeps the motion's clock. The shift stops short of the first key
    (times must stay positive)."""
    group, colours, times = call.args
    seconds = min(max(seconds, 0.0), times[0] - 1e-3)
    return Call(call.service, call.method, (group, colours, [t - seconds for t in times]))


def build_calls(timeline: SafeTimeline) -> list[Call]:
    """All the calls that play ``timeline``: the motion first, then the 16 LED lists."""
    return [motion_call(timeline), *led_calls(timeline)]
