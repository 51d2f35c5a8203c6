"""The power engine: simulated studies analysed by the paper's rule, counted per contrast."""
from __future__ import annotations

import json

import pytest

from analysis.power import (CONTRASTS, analytic_n, run_power, unresolved_statement, wilson,
                            write_power)


@pytest.fixture(scope="module")
def small():
    """A tiny power run: 2 study sizes x 10 replicates, one process."""
    return run_power([10, 40], reps=10, seed=3, jobs=1, progress=False)


def test_every_contrast_at_every_size_is_counted(small):
    """Each of the six H1/H2 contrasts has a power in [0, 1] per N, and verdict counts summing to reps."""
    assert [(c["hypothesis"], c["lower"], c["higher"]) for c in small["contrasts"]] == \
        [(h, lo, hi) for h, _, _, lo, hi in CONTRASTS]
    for c in small["contrasts"]:
        for n in ("10", "40"):
            assert 0 <= c["power"][n] <= 1
            assert sum(c["verdicts"][n].values()) == 10
            lo, hi = c["power_ci"][n]
            assert lo <= c["power"][n] <= hi
    json.dumps(small, allow_nan=False)


def test_result_does_not_depend_on_the_number_of_jobs(small):
    """Replicates are seeded from (seed, N, replicate): two processes give the same counts as one."""
    parallel = run_power([10, 40], reps=10, seed=3, jobs=2, progress=False)
    assert [c["verdicts"] for c in parallel["contrasts"]] == [c["verdicts"] for c in small["contrasts"]]


def test_large_effect_gains_power_with_participants(small):
    """negative < positive valence (the paper's t = -4.47) is supported more often at N = 40 than at 10."""
    c = next(c for c in small["contrasts"] if (c["lower"], c["higher"]) == ("negative", "positive"))
    assert c["power"]["40"] > c["power"]["10"]
    assert c["power"]["40"] >= 0.6


def test_paired_t_sample_size_matches_gpower():
    """n for 80 % power of a paired t-test with d_z = 0.5 at alpha .05 is 34 (G*Power 3.1)."""
    assert analytic_n(0.5, 0.05) == 34


def test_wilson_interval():
    """Wilson interval of 5/10: (0.2366, 0.7634) (R: prop.test(5, 10, correct = FALSE)$conf.int)."""
    lo, hi = wilson(5, 10)
    assert lo == pytest.approx(0.236593, abs=1e-5) and hi == pytest.approx(0.763407, abs=1e-5)


def test_unresolved_contrasts_are_stated(small):
    """The statement names the two contrasts the paper left unresolved and how many would resolve them."""
    text = unresolved_statement(small)
    assert "valence neutral < positive (H1)" in text and "arousal low < medium (H2)" in text
    assert "noncentral t" in text


def test_write_power_files(small, tmp_path):
    """power.json, .csv, .tex, .md and .png are written; the JSON is the result."""
    paths = write_power(small, tmp_path)
    assert sorted(p.name for p in paths) == ["power.csv", "power.json", "power.md", "power.png", "power.tex"]
    assert json.loads((tmp_path / "power.json").read_text())["reps"] == 10
    assert "\\toprule" in (tmp_path / "power.tex").read_text()
    assert (tmp_path / "power.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("participants, reps, message", [([2, 10], 5, "participants"), ([10], 0, "reps")])
def test_bad_arguments(participants, reps, message):
    """Too few participants for the ANOVA, or no replicates, are refused."""
    with pytest.raises(ValueError, match=message):
        run_power(participants, reps, jobs=1, progress=False)
