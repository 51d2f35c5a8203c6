"""The virtual Pepper and the robot play the same timeline: the page's animation JSON carries the
safety layer's frame times (study.stimuli.served), repairs and local time warps included."""
from __future__ import annotations

import json

import numpy as np

from generator.designed import designed_animations
from robot.safety import make_safe
from study.stimuli.served import encode


def test_served_times_are_the_robots_timeline_for_every_designed_animation(rebl_dir):
    """For each of the 36 designed animations as stored (repaired), the served body's ``times``
    are the robot's key times less its ramp, to the microsecond; its frames are the stored ones;
    and where the robot slows a stretch the served times are slowed there too."""
    slowed = 0
    for a in designed_animations(rebl_dir):
        body = json.loads(encode(a.to_json()))
        safe = make_safe(a)
        np.testing.assert_allclose(body["times"], safe.times - safe.ramp, atol=1e-6, rtol=0)
        np.testing.assert_array_equal(np.array(body["frames"]), a.joints)
        nominal = np.arange(a.n_frames) / a.fps
        if any("slowed frames" in w for w in safe.warnings):
            slowed += 1
            assert body["times"][-1] > nominal[-1]
        else:
            np.testing.assert_allclose(body["times"], nominal, atol=1e-6)
        assert body["meta"] == {} and "animation-id" in body["id"]
    assert slowed >= 4  # the ones the issue found: Joy_1, Loving_01, Fear_1, Fearful_1, ...


def test_a_served_body_hides_the_repairs_with_the_provenance(rebl_dir):
    """The repairs are provenance: listed in the stored JSON's meta, never in what the page gets."""
    joy = next(a for a in designed_animations(rebl_dir) if a.id == "Joy_1")
    assert joy.meta["repairs"]
    assert "repairs" not in encode(joy.to_json())
