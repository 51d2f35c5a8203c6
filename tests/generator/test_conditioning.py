"""Does the conditioning do what the paper claims? The measures, and the committed checkpoint's library."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from django.core.management import CommandError, call_command

from generator.checkpoint import DEFAULT_CHECKPOINT
from generator.conditioning_report import MEASURES, build_report, measures, paper_animations, write_report
from generator.library import A_LEVELS, V_LEVELS
from robot.animation import Animation


@pytest.fixture(scope="module")
def report(rebl_dir):
    """The report of the committed checkpoint (fixtures/cvae_rebl.pt)."""
    if not DEFAULT_CHECKPOINT.exists():
        pytest.fail(f"the committed checkpoint {DEFAULT_CHECKPOINT} is missing")
    return build_report(None, rebl_dir)


def test_measures_of_a_known_motion():
    """A 1 Hz sine of amplitude A on every joint: std A/sqrt(2), mean speed 4A rad/s; pure red LEDs:
    hue 0, brightness 1; pure blue: hue 240."""
    t = np.arange(250) / 25.0
    joints = np.tile((0.3 * np.sin(2 * np.pi * t))[:, None], (1, 17))
    red = np.tile([1.0, 0.0, 0.0], (250, 16))
    m = measures(Animation("sine", joints, red))
    assert m["amplitude"] == pytest.approx(0.3 / np.sqrt(2), rel=1e-3)
    assert m["speed"] == pytest.approx(4 * 0.3, rel=0.01)  # mean |A w cos(w t)| = 2 A w / pi = 4 A
    assert m["jerk"] == pytest.approx(0.3 * (2 * np.pi) ** 3 * 2 / np.pi, rel=0.02)
    assert m["led_hue"] == pytest.approx(0.0, abs=1e-6) and m["led_brightness"] == pytest.approx(1.0)
    blue = np.tile([0.0, 0.0, 0.5], (250, 16))
    m = measures(Animation("blue", joints, blue))
    assert m["led_hue"] == pytest.approx(240.0) and m["led_brightness"] == pytest.approx(0.5)


def test_papers_generated_animations_are_read_with_their_levels(rebl_dir):
    """The paper's 18 files give 6 per v_cond and 6 per a_cond level, from their names."""
    paper = paper_animations(rebl_dir)
    assert len(paper) == 18
    levels = pd.DataFrame([a.meta for a in paper])
    assert (levels.v_cond.value_counts() == 6).all() and (levels.a_cond.value_counts() == 6).all()


def test_amplitude_grows_with_the_radius(report):
    """With the committed checkpoint, mean amplitude grows from low to medium to high arousal
    (radius 3, 4, 5): the paper's arousal premise."""
    table = report.levels[(report.levels.source == "library") & (report.levels.factor == "a_cond")]
    assert list(table.level) == list(A_LEVELS) and (table.n == 72).all()
    assert report.monotone_in_radius("amplitude"), table[["level", "amplitude"]]


def test_speed_grows_with_the_radius_on_one_time_base(report):
    """With the committed checkpoint, the decoded angular speed grows with the radius when the longitudes
    are played on one time base (20 steps per segment). The paper's 15/20/25 steps keep the latent
    distance per frame constant, so there larger tori last longer instead (the speed is reported, and
    the README gives both)."""
    speeds = report.speeds
    assert list(speeds.frames_equal) == [380, 380, 380] and list(speeds.frames_paper) == [285, 380, 475]
    assert report.speed_grows_at_equal_duration(), speeds
    # Same trajectories, same amplitudes: only the time base differs between the two columns.
    np.testing.assert_allclose(speeds.amplitude_equal, speeds.amplitude_paper, rtol=0.01)


def test_the_valence_label_changes_the_animation(report):
    """c = 0 and c = 1 on the same trajectory decode to measurably different animations: on average more
    than 2 degrees apart per joint and frame, or more than 0.05 apart per LED value."""
    from generator.decode import Generator
    from generator.interpolate import bspline_path, steps_for_radius
    from generator.torus import longitude_points

    gen = Generator.from_checkpoint(None)
    gaps = []
    for axis in ("LD1", "LD2", "LD3"):
        path = bspline_path(longitude_points(4.0, axis, 2), steps_for_radius(4.0))
        negative, positive = gen.decode_paths([path, path], [V_LEVELS["negative"], V_LEVELS["positive"]], ["n", "p"])
        gaps.append((np.degrees(np.abs(negative.joints - positive.joints)).mean(),
                     np.abs(negative.leds - positive.leds).mean()))
    joint_gap, led_gap = np.mean(gaps, axis=0)
    assert joint_gap > 2.0 or led_gap > 0.05, gaps


def test_report_tables_and_figure_are_written(report, tmp_path):
    """The report writes the level table (all three sources, both factors), per-animation measures,
    reconstruction errors of the 36 designed animations, Markdown and a PNG figure."""
    files = write_report(report, tmp_path)
    assert [f.name for f in files] == ["conditioning.csv", "animations.csv", "reconstruction.csv",
                                       "speed_by_radius.csv", "report.md", "repairs.csv", "conditioning.png",
                                       "fidelity_summary.csv", "fidelity_levels.csv", "fidelity_animations.csv",
                                       "fidelity.png", "fidelity.svg"]
    # The designed animations' glitch repairs are listed, with the rule in the report.
    repairs = pd.read_csv(tmp_path / "repairs.csv")
    assert {"Joy_1", "Loving_01"} <= set(repairs.animation) and (repairs.fraction > 1).all()
    assert "Repaired recording glitches of the designed animations" in (tmp_path / "report.md").read_text()
    levels = pd.read_csv(tmp_path / "conditioning.csv")
    assert set(levels.source) == {"library", "paper", "designed"} and set(levels.factor) == {"a_cond", "v_cond"}
    assert set(MEASURES) <= set(levels.columns)
    assert len(pd.read_csv(tmp_path / "animations.csv")) == 216 + 18 + 36
    rec = pd.read_csv(tmp_path / "reconstruction.csv")
    assert len(rec) == 36 and (rec.joint_mae_deg > 0).all()
    assert (tmp_path / "conditioning.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (tmp_path / "report.md").read_text()
    assert "| library | a_cond | low | 72 |" in text and "## Fidelity" in text
    summary = pd.read_csv(tmp_path / "fidelity_summary.csv")
    assert list(summary.source) == ["library", "library_constant", "paper", "designed"]
    assert list(summary.n) == [216, 216, 18, 36]
    assert len(pd.read_csv(tmp_path / "fidelity_animations.csv")) == 216 * 2 + 18 + 36
    assert (tmp_path / "fidelity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<svg" in (tmp_path / "fidelity.svg").read_text()[:500]


def test_committed_library_moves_like_the_papers(report):
    """The committed checkpoint's library (the paper's steps): at least 210 distinct animations
    of 216, mean range at high arousal at least 1.3x low, head-yaw p95 at least 0.15 rad, and a
    mean range within 0.5-2x the paper's 18 generated animations."""
    fid = report.fidelity
    library, paper = fid.row("library"), fid.row("paper")
    assert library.n == 216 and library.distinct >= 210, library
    high, low = (fid.level("library", "a_cond", level, "range") for level in ("high", "low"))
    assert high / low >= 1.3, (high, low)
    assert library.head_yaw_p95 >= 0.15, library
    assert 0.5 <= library["range"] / paper["range"] <= 2.0, (library["range"], paper["range"])


def test_committed_library_plays_within_the_velocity_limits(report):
    """Every library animation's peak joint velocity, on both time bases, is counted against the
    URDF limits; the committed library needs no time-scaling (peaks below 70 % of every limit),
    and the count matches the per-animation factors."""
    fid = report.fidelity
    for source in ("library", "library_constant"):
        row, mine = fid.row(source), fid.animations[fid.animations.source == source]
        assert row.needs_time_scaling == int((mine.time_scale > 1).sum()) == 0, row
        assert 0 < row.peak_velocity_fraction_max < 0.7
    designed = fid.row("designed")
    assert designed.needs_time_scaling == int((fid.animations.query("source == 'designed'").time_scale > 1).sum())


def test_constant_steps_make_arousal_speed(report):
    """With --steps constant, mean speed grows from low to high radius; with the paper's steps it
    does not grow as much (the library lasts longer instead)."""
    fid = report.fidelity
    constant = [fid.level("library_constant", "a_cond", a, "speed") for a in A_LEVELS]
    paper_steps = [fid.level("library", "a_cond", a, "speed") for a in A_LEVELS]
    assert constant[0] < constant[1] < constant[2], constant
    assert constant[2] / constant[0] > paper_steps[2] / paper_steps[0], (constant, paper_steps)


def test_library_report_command_with_a_missing_checkpoint(tmp_path):
    """`library_report --checkpoint missing.pt` is a CommandError naming the file."""
    with pytest.raises(CommandError, match="missing.pt: no such checkpoint file"):
        call_command("library_report", checkpoint=str(tmp_path / "missing.pt"), out=str(tmp_path / "r"))
