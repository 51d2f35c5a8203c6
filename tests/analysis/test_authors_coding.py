"""--authors-coding: the ordinal models as the authors' R scripts fit them (attention.R: ordered
factors, so polynomial contrasts; designed_vs_generated.R: medians recoded to ranks, ranks
above 5 dropped), pinned against R on the committed demo study."""
from __future__ import annotations

import json

import pytest
from django.core.management import call_command
from numpy.testing import assert_allclose

from analysis.io import load_study_dir
from analysis.ordinal import contr_poly
from analysis.pipeline import run_analysis
from analysis.report import DEMO_STUDY


@pytest.fixture(scope="module")
def authors() -> dict:
    return run_analysis(load_study_dir(DEMO_STUDY), ci="wald", boot_draws=20, authors_coding=True)


def test_contr_poly_equals_r():
    """contr_poly(4) is R's contr.poly(4) (print(contr.poly(4)))."""
    assert_allclose(contr_poly(4), [[-0.6708204, 0.5, -0.2236068], [-0.2236068, -0.5, 0.6708204],
                                    [0.2236068, -0.5, -0.6708204], [0.6708204, 0.5, 0.2236068]], atol=5e-8)


def test_likert_models_use_polynomial_contrasts(authors):
    """attention ~ v_cond with v_cond an ordered factor gives R's .L and .Q coefficients."""
    m = authors["likert"]["attention"]["v_cond"]
    coef = {c["name"]: c for c in m["coefficients"]}
    assert list(coef) == ["v_cond.L", "v_cond.Q"] and m["coding"] == "poly"
    # R: r <- read.csv("fixtures/demo_study/ratings.csv")
    #    r$attention <- factor(r$attention, levels = 1:5, ordered = TRUE)
    #    r$v_cat <- factor(r$v_cond, levels = c("negative", "neutral", "positive"), ordered = TRUE)
    #    m <- clm(attention ~ v_cat, data = r); coef(m); sqrt(diag(vcov(m)))
    assert_allclose([coef["v_cond.L"]["estimate"], coef["v_cond.Q"]["estimate"]],
                    [-0.246075609382, 0.301931554959], rtol=1e-6)
    assert_allclose([coef["v_cond.L"]["se"], coef["v_cond.Q"]["se"]], [0.164002639770, 0.165164594265], rtol=1e-6)
    assert_allclose([t["estimate"] for t in m["thresholds"]],
                    [-2.311545103784, -1.020690543904, -0.259893644369, 1.434960730107], rtol=1e-6)


def test_contrasts_do_not_depend_on_the_coding(authors):
    """The Tukey contrasts are the same under either coding (only the coefficients differ)."""
    default = run_analysis(load_study_dir(DEMO_STUDY), ci="wald", boot_draws=20)
    a = authors["likert"]["emotion"]["a_cond"]["contrasts"]
    b = default["likert"]["emotion"]["a_cond"]["contrasts"]
    assert_allclose([c["estimate"] for c in a], [c["estimate"] for c in b], rtol=1e-6)


def test_half_point_medians_become_ranks_and_some_are_dropped(authors):
    """Animacy's medians are recoded to their rank among the 9 observed levels; ranks above 5
    (3.5 to 5) become NA and drop 23 of 80 medians, as R's coding does; the group model is
    R's clm on what remains."""
    rc = authors["godspeed"]["authors_coding"]["animacy"]
    assert rc["n_dropped"] == 23 and rc["n"] == 80 and rc["dropped_values"] == [3.5, 4.0, 4.5, 5.0]
    assert rc["codes"]["1.5"] == 2 and rc["codes"]["3"] == 5 and rc["codes"]["4"] is None
    m = authors["godspeed"]["models"]["animacy"]["group"]
    assert m["n"] == 57
    # R: med <- aggregate(score ~ participant + part + set + scale, data = g, FUN = median)
    #    anim <- subset(med, scale == "animacy"); anim$likert <- ordered(anim$score)
    #    anim$likert <- factor(as.numeric(anim$likert), levels = 1:5, ordered = TRUE)
    #    anim$condition <- factor(paste(anim$set, ifelse(anim$part == "A", "pre", "post"), sep = "_"),
    #                             levels = c("designed_pre", "generated_pre", "designed_post", "generated_post"))
    #    coef(clm(likert ~ condition, data = anim))      # nobs: 57 (23 NA dropped)
    assert_allclose([c["estimate"] for c in m["coefficients"]],
                    [0.909000389158, 0.425193842925, 1.933285740564], rtol=1e-6)
    assert_allclose([t["estimate"] for t in m["thresholds"]],
                    [-2.022234633993, -1.566946910716, 0.142115290270, 1.256446716904], rtol=1e-6)
    assert authors["godspeed"]["authors_coding"]["anthropomorphism"]["n_dropped"] == 0


def test_analyze_authors_coding_says_so(tmp_path):
    """analyze --authors-coding states the coding at the top of the report and in the log, and
    the tables carry the .L/.Q rows; without it the report has treatment-coded levels."""
    call_command("analyze", "--demo", "--out", str(tmp_path), "--ci", "wald", "--authors-coding",
                 "--boot-draws", "20")
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["settings"]["authors_coding"] is True
    md = (tmp_path / "report.md").read_text()
    assert "AUTHORS' CODING (--authors-coding)" in md
    assert "| v_cond: .L |" in md and "v_cond.L" in (tmp_path / "tables" / "likert_olr.csv").read_text()
    assert "polynomial contrasts" in md
    assert any(x["check"] == "authors' coding (--authors-coding)" and x["target"] == "animacy"
               and "23 of 80" in x["result"] for x in res["log"])
