"""generator.split: the paper's shuffled-frame split and the split by whole animation."""
from __future__ import annotations

import numpy as np
import pytest

from generator.augment import mirror, source_id
from generator.dataset import load_rebl
from generator.split import make_split


@pytest.fixture(scope="module")
def ids(rebl_dir):
    return mirror(load_rebl(rebl_dir)).ids


def test_frames_split_is_the_papers(ids):
    """80 % of the 10,148 frames train (8,118), the rest validate; the split is seeded."""
    s = make_split(ids, "frames", seed=0)
    assert (s.train.size, s.val.size) == (8118, 2030)
    assert np.intersect1d(s.train, s.val).size == 0
    again = make_split(ids, "frames", seed=0)
    np.testing.assert_array_equal(s.train, again.train)
    assert not np.array_equal(s.train, make_split(ids, "frames", seed=1).train)


def test_animation_split_keeps_mirrors_together(ids):
    """Each recording and its _tr mirror fall on the same side; about 80 % of frames train."""
    s = make_split(ids, "animation", seed=0)
    train = {source_id(i) for i in ids[s.train]}
    val = {source_id(i) for i in ids[s.val]}
    assert train and val and not (train & val)
    assert len(train | val) == 36
    assert s.train.size + s.val.size == ids.size
    assert 0.78 < s.train.size / ids.size < 0.9


def test_unknown_split(ids):
    """An unknown split name is refused, listing the choices."""
    with pytest.raises(ValueError, match="frames, animation"):
        make_split(ids, "random", seed=0)
