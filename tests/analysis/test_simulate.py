"""Simulated studies: reproducible from the seed, shaped like the protocol, with the paper's effects."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pingouin as pg
import pytest

from analysis.data import A_LEVELS, GODSPEED_ITEMS, RATINGS, V_LEVELS
from analysis.io import load_study_dir
from analysis.simulate import (FACTORS, PAPER_PAIRED_T, PAPER_SUMMARY, SimulationConfig,
                               simulate_ratings, simulate_study, write_simulated_study)


@pytest.fixture(scope="module")
def study():
    return simulate_study(12, seed=5)


@pytest.fixture(scope="module")
def large_ratings():
    """Part B of 4,000 simulated participants: enough for the marginal means to settle."""
    return simulate_ratings(4000, np.random.default_rng(1), SimulationConfig(), likert=True)


def test_same_seed_same_study_other_seed_other_study(study):
    """The seed fixes every table; another seed changes the answers."""
    again = simulate_study(12, seed=5)
    for name in ("participants", "ratings", "godspeed", "stimuli", "presentations"):
        pd.testing.assert_frame_equal(getattr(study, name), getattr(again, name))
    other = simulate_study(12, seed=6)
    assert not np.array_equal(study.ratings["valence"], other.ratings["valence"])


def test_files_are_reproducible_byte_for_byte(tmp_path):
    """Writing the same seed twice gives identical files."""
    a = write_simulated_study(3, 9, tmp_path / "a")
    b = write_simulated_study(3, 9, tmp_path / "b")
    for f in ("participants.csv", "ratings.csv", "godspeed.csv", "stimuli.csv", "presentations.csv"):
        assert (a / f).read_bytes() == (b / f).read_bytes()


def test_every_table_is_marked_simulated(study, tmp_path):
    """Every table carries simulated = true, and the loader says the study is simulated."""
    for name in ("participants", "ratings", "godspeed", "stimuli", "presentations"):
        assert getattr(study, name)["simulated"].all()
    assert load_study_dir(write_simulated_study(3, 1, tmp_path)).simulated is True


def test_protocol_shape(study):
    """18 Part B trials per participant, 2 per cell, each animation of its cell and never repeated;
    every Godspeed item answered for the four groups; A and C use different animations."""
    r = study.ratings
    per = r.groupby("participant").size()
    assert (per == 18).all()
    assert (r.groupby(["participant", "v_cond", "a_cond"]).size() == 2).all()
    assert not r.duplicated(["participant", "animation"]).any()
    assert all(a.startswith(f"gen_{v}_{c}_") for a, v, c in zip(r["animation"], r["v_cond"], r["a_cond"]))
    g = study.godspeed
    assert len(g) == 12 * 4 * sum(len(i) for i in GODSPEED_ITEMS.values())
    p = study.presentations
    for pid, rows in p.groupby("participant"):
        a = set(rows.loc[rows["part"] == "A", "animation"])
        c = set(rows.loc[rows["part"] == "C", "animation"])
        b = set(rows.loc[rows["part"] == "B", "animation"])
        assert len(a) == 18 and len(c) == 18 and not (a & c) and not (b & (a | c))


@pytest.mark.parametrize("rating", RATINGS)
@pytest.mark.parametrize("factor", list(FACTORS))
def test_marginal_means_and_sds_near_the_paper(large_ratings, rating, factor):
    """Each participant's mean per level has the paper's mean (within 0.01) and SD (within 0.04:
    the fit favours the paired differences, see analysis.simulate)."""
    means = large_ratings.groupby(["participant", factor])[rating].mean().unstack()[list(FACTORS[factor])]
    target_mean, target_sd = map(np.asarray, PAPER_SUMMARY[rating][factor])
    np.testing.assert_allclose(means.mean().to_numpy(), target_mean, atol=0.01)
    np.testing.assert_allclose(means.std().to_numpy(), target_sd, atol=0.04)


def test_paired_effects_near_the_paper(large_ratings):
    """The standardised paired differences behind the paper's t(19) statistics are reproduced:
    t at n = 20 within 15 % of the paper's (the power analysis depends on them)."""
    for rating, factors in PAPER_PAIRED_T.items():
        for factor, pairs in factors.items():
            levels = list(FACTORS[factor])
            means = large_ratings.groupby(["participant", factor])[rating].mean().unstack()[levels]
            for (i, j), t_paper in pairs.items():
                d = means[levels[i]] - means[levels[j]]
                t20 = d.mean() / d.std() * np.sqrt(20)
                assert t20 == pytest.approx(t_paper, rel=0.15), (rating, factor, levels[i], levels[j])


def test_likert_effects_point_the_paper_way(large_ratings):
    """Negative valence conditioning draws more attention than neutral; high arousal more than low."""
    att = large_ratings.groupby("v_cond")["attention"].mean()
    assert att["negative"] > att["neutral"]
    att_a = large_ratings.groupby("a_cond")["attention"].mean()
    assert att_a["high"] > att_a["medium"] > att_a["low"]
    assert set(large_ratings["attention"].unique()) == {1, 2, 3, 4, 5}


def test_godspeed_items_are_consistent():
    """Godspeed items are correlated enough for Cronbach's alpha above 0.7, as in the paper."""
    g = simulate_study(60, seed=2).godspeed
    for scale in GODSPEED_ITEMS:
        wide = g[g["scale"] == scale].pivot_table(index=["participant", "part", "set"], columns="item",
                                                  values="score")
        alpha, _ = pg.cronbach_alpha(data=wide)
        assert alpha > 0.7, scale


def test_sliders_are_in_range_and_discretised(study):
    """Slider values lie in [0, 1] on the sliders' 100 steps."""
    for rating in RATINGS:
        v = study.ratings[rating].to_numpy()
        assert v.min() >= 0 and v.max() <= 1
        np.testing.assert_allclose(v * 100, np.round(v * 100), atol=1e-9)


def test_levels_are_the_protocol_levels(study):
    """Only the export format's levels appear."""
    assert set(study.ratings["v_cond"]) == set(V_LEVELS)
    assert set(study.ratings["a_cond"]) == set(A_LEVELS)


def test_zero_participants_is_refused():
    """A study needs at least one participant."""
    with pytest.raises(ValueError, match="at least 1 participant"):
        simulate_study(0, seed=1)
