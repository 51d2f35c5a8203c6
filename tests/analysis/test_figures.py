"""Publication-ready figures: brackets whose labels no line strikes, PNG (300 dpi) + SVG +
PDF, the HTML at the former on-screen size, and a sample of lines above a participant count."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis import figures
from analysis.figures import anova_boxplot, anova_label, bracket_levels, save
from analysis.pipeline import _analyse_pair


def _strong(n: int, seed: int = 0, effect: float = 0.15, sd: float = 0.05) -> tuple[dict, list[dict]]:
    """A valence ~ v_cond analysis whose three post hoc pairs all run (strong, normal effects)."""
    rng = np.random.default_rng(seed)
    x = rng.normal(0.5, sd, (n, 1)) + np.array([-effect, 0.0, effect]) + rng.normal(0, sd / 2.5, (n, 3))
    ids = [f"P{i:04d}" for i in range(n)]
    wide = pd.DataFrame(x, index=pd.Index(ids, name="participant"), columns=["negative", "neutral", "positive"])
    analysis = _analyse_pair(wide, "valence", "v_cond", [])
    means = [{"participant": pid, "factor": "v_cond", "level": lv, "valence": float(wide.at[pid, lv])}
             for pid in ids for lv in wide.columns]
    return analysis, means


def _struck_labels(fig) -> list[str]:
    """Bracket labels crossed by any bracket line, in display coordinates."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    lines = [ln for ln in ax.lines if ln.get_gid() == "bracket"]
    labels = [t for t in ax.texts if t.get_gid() == "bracket-label"]
    struck = []
    for t in labels:
        box = t.get_window_extent(renderer)
        for ln in lines:
            path = ln.get_transform().transform_path(ln.get_path())
            if path.intersects_bbox(box, filled=False):
                struck.append(t.get_text())
    return struck


@pytest.mark.parametrize("effect,sd", [(0.15, 0.05), (0.02, 0.005)])
def test_no_bracket_line_strikes_a_label(effect, sd):
    """With three brackets, no bracket's line runs through another's label, whether the means
    spread widely or sit close together (a narrow spread once put the middle label under the
    next bracket's leg): the two short pairs share the lowest level, the long one is above."""
    analysis, means = _strong(20, effect=effect, sd=sd)
    assert analysis["posthoc_run"] and len(analysis["posthoc"]) == 3
    fig = anova_boxplot(analysis, means)
    assert len([t for t in fig.axes[0].texts if t.get_gid() == "bracket-label"]) == 3
    assert _struck_labels(fig) == []
    assert bracket_levels([(0, 1), (0, 2), (1, 2)]) == [0, 1, 0]


def test_each_figure_is_written_as_png_svg_and_pdf(tmp_path):
    """save writes a 300-dpi PNG and an SVG and PDF beside it, without creation dates (the
    same figure gives the same bytes)."""
    analysis, means = _strong(12)
    path = save(anova_boxplot(analysis, means), tmp_path / "box.png")
    png = path.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width = int.from_bytes(png[16:20], "big")
    assert width == round(4.6 * 300)                 # figsize 4.6 in at 300 dpi
    assert (tmp_path / "box.svg").read_text().lstrip().startswith("<?xml")
    assert (tmp_path / "box.pdf").read_bytes()[:5] == b"%PDF-"
    again = save(anova_boxplot(analysis, means), tmp_path / "again.png")
    assert again.read_bytes() == png
    assert (tmp_path / "again.pdf").read_bytes() == (tmp_path / "box.pdf").read_bytes()


def test_many_participants_draw_a_sample_of_lines():
    """Above the threshold the boxplot draws one line per sampled participant (not all of
    them) and says so in the figure; at or below it every participant has a line."""
    analysis, means = _strong(40)
    fig = anova_boxplot(analysis, means, threshold=25)
    grey = [ln for ln in fig.axes[0].lines if ln.get_gid() is None and ln.get_color() == "0.75"]
    assert len(grey) == 25
    assert any("random sample of 25 of the 40 participants" in t.get_text() for t in fig.axes[0].texts)
    fig = anova_boxplot(analysis, means, threshold=40)
    grey = [ln for ln in fig.axes[0].lines if ln.get_gid() is None and ln.get_color() == "0.75"]
    assert len(grey) == 40
    assert figures.sample_note(2000) == ("lines and points: a random sample of 150 of the 2,000 "
                                         "participants (seed 0); boxes: all 2,000")


def test_anova_label_says_not_estimable():
    """The title of a boxplot whose ANOVA cannot be computed says why (no TypeError)."""
    assert anova_label({"estimable": False, "reason": "zero variance"}) == "ANOVA not estimable: zero variance"


@pytest.mark.parametrize("png_width,expected", [(1380, 598)])
def test_html_keeps_the_on_screen_size(png_width, expected):
    """report.html shows a 300-dpi PNG at the size the 130-dpi PNG had (width x 130 / 300)."""
    from analysis.report import _screen_size
    header = b"\x89PNG\r\n\x1a\n" + b"\x00\x00\x00\rIHDR" + png_width.to_bytes(4, "big") + (1260).to_bytes(4, "big")
    assert _screen_size(header) == (expected, 546)
