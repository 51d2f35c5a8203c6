"""The seeded synthetic studies the mixed models are checked on against R, and the R numbers.

Studies: ``simulate_study(n, seed)`` for seeds 101-130 (not the seeds 1-30 the defects of issue
22 were found and fixed on) at 12, 24 and 60 participants, each ``balanced`` (as simulated) and
``unbalanced`` (:func:`unbalanced`); and one study of 2,000 participants (seed 101) for
``bench/mixed_vs_r.py``. ``write_studies`` writes their CSVs for
``tests/analysis/data/mixed_studies_reference.R``, which writes the reference CSVs (kept gzipped) read by
``reference``. Each study's CSV row count and rating sum are pinned beside R's numbers, so a
change in the simulation shows as a fingerprint mismatch, not as a statistics failure.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from analysis.godspeed import medians
from analysis.simulate import simulate_study

DATA = Path(__file__).parent / "data"
SEEDS = tuple(range(101, 131))
SIZES = (12, 24, 60)
VARIANTS = ("balanced", "unbalanced")
BIG = 2000
UNBALANCED_SHARE = 0.2      # share of trials dropped at random in the unbalanced variant


def unbalanced(ratings: pd.DataFrame, seed: int) -> pd.DataFrame:
    """The ratings with a seeded random 20 % of trials dropped, and the first participant's
    trials halved: unequal cell sizes, as missing answers give."""
    rng = np.random.default_rng([seed, 22])
    keep = rng.random(len(ratings)) >= UNBALANCED_SHARE
    first = ratings["participant"] == ratings["participant"].iloc[0]
    keep &= ~(first & (ratings["trial"] > ratings["trial"].max() // 2)).to_numpy()
    return ratings[keep].reset_index(drop=True)


def key(seed: int, n: int, variant: str) -> str:
    return f"s{seed}_n{n}_{variant}"


def study(seed: int, n: int, variant: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(ratings, Godspeed medians) of one reference study."""
    s = simulate_study(n, seed)
    ratings = s.ratings.assign(participant=s.ratings["participant"].astype(str))
    if variant == "unbalanced":
        ratings = unbalanced(ratings, seed)
    return ratings, medians(s.godspeed)


def keys(big: bool = False) -> list[tuple[int, int, str]]:
    out = [(seed, n, v) for n in SIZES for seed in SEEDS for v in VARIANTS]
    return out + ([(SEEDS[0], BIG, "balanced")] if big else [])


def fingerprint(ratings: pd.DataFrame) -> tuple[int, float]:
    return len(ratings), round(float(ratings[["valence", "arousal", "dominance"]].to_numpy().sum()), 6)


def write_studies(out: Path, big: bool = False) -> None:
    """The CSVs R reads: ``{key}_ratings.csv`` and ``{key}_medians.csv`` per study."""
    out.mkdir(parents=True, exist_ok=True)
    cols = ["participant", "trial", "animation", "v_cond", "a_cond", "valence", "arousal", "dominance",
            "attention", "emotion"]
    for seed, n, v in keys(big):
        ratings, med = study(seed, n, v)
        ratings[cols].to_csv(out / f"{key(seed, n, v)}_ratings.csv", index=False)
        if v == "balanced":
            med.to_csv(out / f"{key(seed, n, v)}_medians.csv", index=False)


def reference(name: str) -> pd.DataFrame:
    """A reference CSV written by the R script (long: study, model, quantity, name, value)."""
    return pd.read_csv(DATA / f"{name}.csv.gz", dtype={"name": str}, keep_default_na=False,
                       na_values=["NA"])
