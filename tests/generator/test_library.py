"""The 216-animation stimulus library: counts, metadata, onsets at the origin, files, determinism."""
from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
from django.core.management import CommandError, call_command

from generator.checkpoint_file import file_sha256
from generator.decode import Generator
from robot.animation import Animation
from generator.library import (A_LEVELS, INDEX_NAME, STIMULI_COLUMNS, V_LEVELS, build_library,
                               index_csv, write_library)
from generator.library_key import CONSTANT_STEPS, library_key, sampling
from generator.torus import SamplingError
from robot.pepper import JOINT_LIMITS, JOINT_NAMES
from tests.generator.untrained_cvae import random_checkpoint

FRAMES = {"low": 285, "medium": 380, "high": 475}


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    return random_checkpoint(tmp_path_factory.mktemp("ckpt") / "cvae.pt")


@pytest.fixture(scope="module")
def library(checkpoint):
    return build_library(checkpoint)


def test_library_has_216_animations_with_the_papers_frame_counts(library):
    """8 longitudes x 3 radii x 3 axes x 3 labels, unique ids, 285/380/475 frames by a_cond, 25 fps."""
    assert len(library) == 216
    ids = [item.animation.id for item in library]
    assert len(set(ids)) == 216
    assert all(re.fullmatch(r"gen_(negative|neutral|positive)_(low|medium|high)_LD[123]_[0-7]", i) for i in ids)
    assert "gen_neutral_high_LD3_5" in ids
    for item in library:
        assert item.animation.n_frames == item.row["n_frames"] == FRAMES[item.row["a_cond"]]
        assert item.animation.fps == 25 and item.row["fps"] == 25
    cells = pd.DataFrame([item.row for item in library]).groupby(["v_cond", "a_cond", "axis"]).size()
    assert len(cells) == 27 and (cells == 8).all()


def test_rows_carry_the_stimuli_csv_columns(library, checkpoint):
    """Each row has exactly the stimuli.csv columns; c and radius follow v_cond and a_cond; hashes are right."""
    sha = file_sha256(checkpoint)
    for item in library:
        row = item.row
        assert tuple(row) == STIMULI_COLUMNS
        assert row["kind"] == "generated" and row["source"] == ""
        assert row["c"] == V_LEVELS[row["v_cond"]] and row["radius"] == A_LEVELS[row["a_cond"]]
        assert row["animation"] == f"gen_{row['v_cond']}_{row['a_cond']}_{row['axis']}_{row['longitude']}"
        assert row["checkpoint"] == sha
        assert row["sha256"] == item.animation.sha256()
        assert row["steps"] == "radius" and item.animation.meta["steps"] == "radius"


def test_first_and_last_frames_are_the_decoded_origin(library, checkpoint):
    """Every animation starts and ends at the posture and LEDs the origin decodes to with its label."""
    gen = Generator.from_checkpoint(checkpoint)
    origins = {v: gen.origin(c) for v, c in V_LEVELS.items()}
    for item in library:
        joints, leds = origins[item.row["v_cond"]]
        a = item.animation
        for frame in (0, -1):
            np.testing.assert_allclose(a.joints[frame], joints, atol=1e-6)
            np.testing.assert_allclose(a.leds[frame], leds, atol=1e-6)


def test_frames_are_within_the_joint_limits_and_leds_in_unit_range(library):
    """Decoded joints are clamped to the NAOqi limits and LEDs to [0, 1]."""
    lo = np.array([JOINT_LIMITS[j][0] for j in JOINT_NAMES])
    hi = np.array([JOINT_LIMITS[j][1] for j in JOINT_NAMES])
    for item in library:
        assert np.all(item.animation.joints >= lo) and np.all(item.animation.joints <= hi)
        assert np.all((item.animation.leds >= 0) & (item.animation.leds <= 1))


@pytest.mark.slow
def test_generate_library_command_writes_the_dataset_layout_and_an_index(checkpoint, library, tmp_path):
    """The command writes 216 CSVs that read back to the same frames and index.csv with the stimuli.csv
    columns; a second, independent build gives the same bytes (index and files)."""
    out = tmp_path / "lib"
    call_command("generate_library", checkpoint=str(checkpoint), out=str(out))
    index = pd.read_csv(out / INDEX_NAME, keep_default_na=False)
    assert tuple(index.columns) == STIMULI_COLUMNS and len(index) == 216
    assert sorted(p.name for p in out.glob("gen_*.csv")) == sorted(f"{i}.csv" for i in index.animation)
    assert (out / INDEX_NAME).read_text() == index_csv(library)  # same checkpoint: same index, hashes included
    for item in library[::27]:
        path = out / f"{item.animation.id}.csv"
        assert path.read_text() == item.animation.to_csv()
        back = Animation.from_csv(path)
        assert np.array_equal(back.joints, item.animation.joints) and np.array_equal(back.leds, item.animation.leds)
        assert back.sha256() == item.row["sha256"]


def test_writing_in_two_processes_gives_the_same_files(library, tmp_path):
    """The CSVs formatted in two worker processes are byte-identical to those written in one."""
    one, two = tmp_path / "one", tmp_path / "two"
    write_library(library[:12], one, progress=False, workers=1)
    write_library(library[:12], two, progress=False, workers=2)
    names = sorted(p.name for p in one.iterdir())
    assert names == sorted(p.name for p in two.iterdir()) and len(names) == 13
    assert all((one / n).read_bytes() == (two / n).read_bytes() for n in names)


def test_write_library_leaves_no_partial_files(library, tmp_path):
    """write_library writes each file whole (no .part files left) and the index last."""
    index = write_library(library[:5], tmp_path, progress=False)
    assert index.name == INDEX_NAME
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([f"{i.animation.id}.csv" for i in library[:5]]
                                                                 + [INDEX_NAME])


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    """A checkpoint that does not exist gives an error naming the file, from the function and the command."""
    missing = tmp_path / "nope.pt"
    with pytest.raises(ValueError, match="nope.pt: no such checkpoint file"):
        build_library(missing)
    with pytest.raises(CommandError, match="nope.pt: no such checkpoint file"):
        call_command("generate_library", checkpoint=str(missing), out=str(tmp_path / "out"))
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def constant_library(checkpoint):
    return build_library(checkpoint, steps="constant")


def test_constant_steps_use_the_same_steps_at_every_radius(library, constant_library):
    """steps="constant": the same 216 ids, every animation 19 x 20 = 380 frames, labelled
    steps=constant in its row; the medium radius (20 steps in both variants) decodes identically,
    and larger radii move faster (mean joint speed grows from radius 3 to 5)."""
    assert [i.animation.id for i in constant_library] == [i.animation.id for i in library]
    assert {i.animation.n_frames for i in constant_library} == {19 * CONSTANT_STEPS} == {380}
    assert {i.row["steps"] for i in constant_library} == {"constant"}
    assert all(tuple(i.row) == STIMULI_COLUMNS for i in constant_library)
    by_id = {i.animation.id: i for i in library}
    speed = {a: [] for a in A_LEVELS}
    for item in constant_library:
        if item.row["a_cond"] == "medium":
            assert item.row["sha256"] == by_id[item.animation.id].row["sha256"]
        speed[item.row["a_cond"]].append(np.abs(np.diff(item.animation.joints, axis=0)).mean())
    assert np.mean(speed["low"]) < np.mean(speed["medium"]) < np.mean(speed["high"])


def test_unknown_steps_refused(checkpoint):
    """An unknown steps variant is a SamplingError naming the choices, before anything is decoded."""
    with pytest.raises(SamplingError, match="steps must be one of radius, constant"):
        build_library(checkpoint, steps="fast")
    with pytest.raises(CommandError, match="steps must be one of radius, constant"):
        call_command("generate_library", checkpoint=str(checkpoint), steps="fast", out="/nonexistent/never")


def test_library_key_names_checkpoint_and_sampling(checkpoint, tmp_path):
    """library_key: the checkpoint's SHA-256 and the sampling settings as canonical JSON; it
    changes with either, the defaults fill in (no settings and the paper's are one key), and an
    unknown steps variant is a SamplingError."""
    sha = file_sha256(checkpoint)
    radius, constant = library_key(sha, sampling("radius")), library_key(sha, sampling("constant"))
    assert radius == f'{sha}/{{"decode":"float64","designed":"repaired","steps":"radius"}}'
    assert constant == f'{sha}/{{"decode":"float64","designed":"repaired","steps":"constant"}}'
    assert library_key(sha) == library_key(sha, {}) == radius
    other = file_sha256(random_checkpoint(tmp_path / "other.pt", seed=1))
    assert other != sha and library_key(other, sampling("radius")) != radius
    with pytest.raises(SamplingError, match="steps must be one of"):
        sampling("slow")
