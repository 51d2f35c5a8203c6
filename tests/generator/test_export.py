"""Exports of designed and generated animations (CSV, JSON, .xar) and the generate command."""
from __future__ import annotations

import json

import numpy as np
import pytest
from django.core.management import CommandError, call_command

from generator.decode import Generator
from generator.designed import designed_animations
from generator.export import ExportError, export_animation, render, resolve_animation
from generator.xar import read_xar
from robot.animation import load_animation
from tests.generator.untrained_cvae import random_checkpoint


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    return random_checkpoint(tmp_path_factory.mktemp("ckpt") / "cvae.pt")


@pytest.fixture(scope="module")
def animations(checkpoint, rebl_dir):
    """One designed animation and one generated animation."""
    happy = next(a for a in designed_animations(rebl_dir) if a.id == "Happy_4")
    generated = Generator.from_checkpoint(checkpoint).torus_animation(0.0, 3.0, "LD2", 4, "gen_negative_low_LD2_4")
    return [happy, generated]


@pytest.mark.parametrize("suffix", ["csv", "json"])
def test_csv_and_json_round_trip_to_the_same_frames(animations, tmp_path, suffix):
    """A designed and a generated animation exported to CSV or JSON load back to exactly the same frames."""
    for animation in animations:
        path = export_animation(animation, tmp_path / f"{animation.id}.{suffix}")
        back = load_animation(path)
        assert np.array_equal(back.joints, animation.joints) and np.array_equal(back.leds, animation.leds)
        assert back.fps == animation.fps and back.sha256() == animation.sha256()


def test_json_is_what_the_players_read(animations):
    """The JSON export has the format tag, fps, joint and LED names and one list per frame."""
    data = json.loads(render(animations[1], "json"))
    assert data["format"] == "pepper-animation/1" and data["fps"] == 25.0
    assert len(data["joint_names"]) == 17 and len(data["led_names"]) == 48
    assert len(data["frames"]) == len(data["led_frames"]) == 285
    assert data["meta"]["axis"] == "LD2" and data["meta"]["longitude"] == 4


def test_xar_export_of_designed_and_generated_animations_reads_back(animations, tmp_path):
    """Both kinds export to a .xar whose timeline reads back with the same frame count and fps."""
    for animation in animations:
        back = read_xar(export_animation(animation, tmp_path / f"{animation.id}.xar"))
        assert back.n_frames == animation.n_frames and back.fps == animation.fps


def test_export_errors_name_the_problem_and_write_nothing(animations, tmp_path):
    """An unknown suffix or format, or a missing directory, raises ExportError and leaves no file."""
    with pytest.raises(ExportError, match="cannot tell the format from the suffix 'txt'"):
        export_animation(animations[0], tmp_path / "a.txt")
    with pytest.raises(ExportError, match="unknown export format 'bvh'"):
        export_animation(animations[0], tmp_path / "a.csv", "bvh")
    with pytest.raises(ExportError, match="does not exist"):
        export_animation(animations[0], tmp_path / "missing" / "a.csv")
    assert list(tmp_path.iterdir()) == []


def test_resolve_animation_finds_files_library_ids_and_designed_ids(checkpoint, rebl_dir, tmp_path):
    """A file, a library id and a designed id each name an animation; anything else is a clear error."""
    assert resolve_animation("Happy_4", data_dir=rebl_dir).id == "Happy_4"
    generated = resolve_animation("gen_positive_high_LD3_7", checkpoint=checkpoint)
    assert generated.n_frames == 475 and generated.meta["c"] == 1.0
    path = export_animation(generated, tmp_path / "g.json")
    assert resolve_animation(str(path)).sha256() == generated.sha256()
    with pytest.raises(ExportError, match="'Nobody_1': not an animation file"):
        resolve_animation("Nobody_1", data_dir=rebl_dir)


def test_export_animation_command_writes_the_file(tmp_path):
    """`export_animation Happy_4 --out F.xar` writes a Choregraphe timeline; an unknown id is a CommandError."""
    out = tmp_path / "happy.xar"
    call_command("export_animation", "Happy_4", out=str(out))
    assert read_xar(out).n_frames == 83
    with pytest.raises(CommandError, match="Nobody_1"):
        call_command("export_animation", "Nobody_1", out=str(tmp_path / "x.csv"))


def test_generate_command_writes_any_valence_and_radius(checkpoint, tmp_path):
    """`generate` accepts levels between the paper's (valence 0.3, radius 3.6: 18 steps, 342 frames)."""
    out = tmp_path / "one.json"
    call_command("generate", valence=0.3, radius=3.6, axis="LD3", longitude=6, checkpoint=str(checkpoint),
                 out=str(out))
    animation = load_animation(out)
    assert animation.n_frames == 19 * 18
    assert animation.meta["c"] == 0.3 and animation.meta["radius"] == 3.6 and animation.meta["axis"] == "LD3"
    assert animation.id == "gen_c0.3_r3.6_LD3_6"


def test_generate_at_the_papers_levels_is_the_library_stimulus(checkpoint, tmp_path):
    """At a paper level (valence 0.5, radius 5) `generate` gives the library's id and frames."""
    from generator.library import build_library

    out = tmp_path / "n.csv"
    call_command("generate", valence=0.5, radius=5.0, axis="LD3", longitude=5, checkpoint=str(checkpoint),
                 out=str(out.with_suffix(".json")))
    animation = load_animation(out.with_suffix(".json"))
    assert animation.id == "gen_neutral_high_LD3_5"
    item = next(i for i in build_library(checkpoint) if i.animation.id == animation.id)
    np.testing.assert_allclose(animation.joints, item.animation.joints, atol=1e-6)


def test_generate_random_mode_is_seeded(checkpoint, tmp_path):
    """The random-trajectory mode gives the same file for the same seed and a different one for another."""
    files = []
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        files.append(tmp_path / f"{name}.csv")
        call_command("generate", valence=1.0, radius=3.0, random=True, seed=seed, points=10,
                     checkpoint=str(checkpoint), out=str(files[-1]))
    a, b, c = (f.read_bytes() for f in files)
    assert a == b and a != c
    assert load_animation(files[0]).n_frames == 9 * 15


@pytest.mark.parametrize("options, message", [
    ({"valence": 1.5, "radius": 3.0}, "valence must be in [0, 1]"),
    ({"valence": 0.5, "radius": 0.0}, "radius must be a finite number > 0, got 0.0"),
    ({"valence": 0.5, "radius": 3.0, "axis": "LD7"}, "axis must be one of LD1, LD2, LD3, got 'LD7'"),
    ({"valence": 0.5, "radius": 3.0, "longitude": 9}, "longitude must be an integer 0-7, got 9"),
    ({"valence": 0.5, "radius": 3.0, "random": True, "points": 1}, "number of points >= 2"),
    ({"valence": 0.5, "radius": 3.0, "checkpoint": "no/such.pt"}, "no/such.pt: no such checkpoint file"),
])
def test_generate_bad_arguments_give_clear_errors(options, message, tmp_path):
    """Each bad argument of `generate` is a CommandError naming it and what was expected; no file is written."""
    out = tmp_path / "x.json"
    with pytest.raises(CommandError) as info:
        call_command("generate", out=str(out), **options)
    assert message in str(info.value)
    assert not out.exists()


def test_xar_goes_through_the_safety_layer_unless_raw(rebl_dir, tmp_path):
    """A .xar is what the robot plays: the recording of Joy_1 (its glitch unrepaired) exported as a
    timeline moves no joint beyond 70 % of its URDF limit (the stretch slowed, so a little
    longer), while --raw keeps the frames as they are, glitch and all."""
    from generator.xar import MAX_ERROR_DEG
    from robot.pepper import JOINT_NAMES, MAX_VELOCITY

    vmax = np.array([MAX_VELOCITY[n] for n in JOINT_NAMES])
    joy = next(a for a in designed_animations(rebl_dir, repair=False) if a.id == "Joy_1")
    safe = read_xar(export_animation(joy, tmp_path / "safe.xar", max_error_deg=0.01))
    raw = read_xar(export_animation(joy, tmp_path / "raw.xar", max_error_deg=0.01, raw=True))
    # Keys are kept within 0.01 degree, so speeds read back are within 2 x 0.01 degree per frame.
    slack = 2 * np.deg2rad(0.01) * joy.fps
    assert (np.abs(np.diff(safe.joints, axis=0)) * safe.fps <= 0.7 * vmax + slack).all()
    assert safe.n_frames > joy.n_frames
    assert raw.n_frames == joy.n_frames and (np.abs(np.diff(raw.joints, axis=0)) * raw.fps > vmax).any()
    assert MAX_ERROR_DEG == 0.5  # the default tolerance the command uses


def test_export_animation_command_raw_and_steps(checkpoint, tmp_path):
    """`--steps constant` exports a library id on the constant time base (380 frames at every
    radius, as build_library's constant variant); the command prints the safety layer's changes
    for a .xar and none with --raw."""
    from io import StringIO

    out = tmp_path / "c.json"
    call_command("export_animation", "gen_positive_high_LD3_7", out=str(out), checkpoint=str(checkpoint), steps="constant")
    assert load_animation(out).n_frames == 380
    stdout = StringIO()
    call_command("export_animation", "gen_positive_high_LD3_7", out=str(tmp_path / "c.xar"), checkpoint=str(checkpoint),
                 raw=True, stdout=stdout)
    assert "safety layer" not in stdout.getvalue()
