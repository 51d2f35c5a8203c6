"""generator.designed: the 36 recorded animations as Animation objects."""
from __future__ import annotations

import numpy as np

from generator.dataset import load_rebl
from generator.designed import designed_animations


def test_designed_animations(rebl_dir):
    """36 animations, dataset ids, frames as recorded, labels in meta, 25 fps."""
    anims = designed_animations(rebl_dir)
    ds = load_rebl(rebl_dir)
    assert [a.id for a in anims] == ds.animation_ids and len(anims) == 36
    assert sum(a.n_frames for a in anims) == 5074
    happy = anims[0]
    assert happy.id == "Happy_4" and happy.fps == 25
    assert happy.meta["valence"] == 0.728 and happy.meta["arousal"] == 0.6905
    np.testing.assert_array_equal(happy.joints, ds.joints[ds.frames_of("Happy_4")])
    np.testing.assert_array_equal(happy.leds, ds.leds[ds.frames_of("Happy_4")])
