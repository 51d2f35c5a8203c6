"""The timeline: an animation as one angleInterpolation and 16 fadeListRGB calls."""
from __future__ import annotations

import numpy as np

from robot.pepper import JOINT_NAMES, led_group
from robot.safety import make_safe
from robot.timeline import build_calls, int_rgb, led_calls, motion_call, rgb_int

from .conftest import wave_animation


def test_one_motion_call_and_sixteen_led_calls():
    """A 285-frame animation becomes 17 calls: the motion, then one list per eye LED."""
    calls = build_calls(make_safe(wave_animation()))
    assert len(calls) == 17 <= 20
    assert (calls[0].service, calls[0].method) == ("ALMotion", "angleInterpolation")
    assert [(c.service, c.method) for c in calls[1:]] == [("ALLeds", "fadeListRGB")] * 16
    groups = {c.args[0] for c in calls[1:]}
    assert groups == {led_group(e, k) for e in "RL" for k in range(8)}


def test_motion_call_carries_every_frame_of_every_joint():
    """angleInterpolation gets the 17 names, each joint's angle per frame and the shared times."""
    anim = wave_animation()
    timeline = make_safe(anim)
    names, angles, times, absolute = motion_call(timeline).args
    assert names == list(JOINT_NAMES) and absolute is True
    np.testing.assert_allclose(np.array(angles).T, timeline.joints, atol=1e-12)
    assert all(t == list(timeline.times) for t in times)
    assert np.all(np.diff(times[0]) > 0) and times[0][0] > 0


def test_led_lists_are_the_animation_colours():
    """Each fadeListRGB list holds the LED's colour of every frame as 0x00RRGGBB."""
    anim = wave_animation()
    for call in led_calls(make_safe(anim)):
        group, colours, times = call.args
        eye, k = ("R" if group.startswith("Right") else "L"), int(group[-1]) - 1
        col = [f"{eye}{k}{c}" for c in "RGB"]
        from robot.pepper import LED_COLUMNS
        expected = anim.leds[:, [LED_COLUMNS.index(c) for c in col]]
        decoded = np.array([int_rgb(c) for c in colours])
        np.testing.assert_allclose(decoded, np.round(expected * 255) / 255, atol=1e-12)
        assert len(times) == anim.n_frames


def test_rgb_int_round_trip():
    """Colours pack as 0x00RRGGBB and unpack to the same 1/255 steps."""
    assert rgb_int(np.array([1.0, 0.0, 0.0])) == 0xFF0000
    assert rgb_int(np.array([0.0, 1.0, 0.5])) == 0x00FF80
    assert int_rgb(0x0080FF) == (0.0, 128 / 255, 1.0)


def test_shifted_led_list_keeps_positive_times():
    """Shifting an LED list moves every key earlier by the same amount, never to zero or below."""
    from robot.timeline import shifted

    call = led_calls(make_safe(wave_animation(10)))[0]
    moved = shifted(call, 0.1)
    np.testing.assert_allclose(np.array(call.args[2]) - np.array(moved.args[2]), 0.1)
    assert shifted(call, 5.0).args[2][0] > 0
