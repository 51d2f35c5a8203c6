"""The seeded synthetic studies the crossed cumulative link mixed models are checked on against
``ordinal::clmm`` (issue 22, deliverable 3), and R's numbers.

``simulate_study`` draws Likert and Godspeed answers with no animation or item effect, so on its
data the crossed models' second SD sits at 0 (a singular fit: the model reduces to the
one-factor one). To check the crossed machinery itself the reference studies add a seeded
shift per animation (to attention and emotion, drawn apart) and per Godspeed item: each level
gets ``rint(N(0, LEVEL_SHIFT_SD))`` scale points, clipped to 1-5. Studies: seeds 101-103 (not
tuned on: the code was developed on seeds 1-5) at 12, 24 and 60 participants, balanced and
unbalanced (20 % of trials and of item answers dropped at random, the first participant's
second half of trials too: :func:`tests.analysis.mixed_reference.unbalanced`).
``write_studies`` writes their CSVs for ``tests/analysis/data/crossed_clmm_reference.R``, which
writes ``crossed_clmm_reference.csv`` (kept gzipped); each study's row counts and sums are pinned
beside R's numbers, so a change in the simulation shows as a fingerprint mismatch.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from analysis.godspeed import with_groups
from analysis.simulate import simulate_study
from tests.analysis.mixed_reference import DATA, SIZES, UNBALANCED_SHARE, VARIANTS, key, unbalanced

SEEDS = (101, 102, 103)
LEVEL_SHIFT_SD = 0.7      # scale points, before rounding: about 0.5 logit of animation/item SD


def shifted(df: pd.DataFrame, column: str, by: str, rng: np.random.Generator) -> pd.Series:
    """``column`` plus a seeded integer shift per level of ``by``, clipped to 1-5."""
    levels = sorted(df[by].astype(str).unique())
    shift = dict(zip(levels, np.rint(rng.normal(0.0, LEVEL_SHIFT_SD, len(levels)))))
    return (df[column] + df[by].astype(str).map(shift)).clip(1, 5).astype(int)


def study(seed: int, n: int, variant: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(ratings, Godspeed item answers with ``group``) of one crossed reference study."""
    s = simulate_study(n, seed)
    rng = np.random.default_rng([seed, 24])
    ratings = s.ratings.assign(participant=s.ratings["participant"].astype(str))
    for item in ("attention", "emotion"):
        ratings[item] = shifted(ratings, item, "animation", rng)
    items = with_groups(s.godspeed)
    items["score"] = shifted(items.assign(level=items["scale"] + ":" + items["item"]), "score", "level", rng)
    if variant == "unbalanced":
        ratings = unbalanced(ratings, seed)
        items = items[np.random.default_rng([seed, 23]).random(len(items)) >= UNBALANCED_SHARE]
    return ratings, items.reset_index(drop=True)


def keys() -> list[tuple[int, int, str]]:
    return [(seed, n, v) for n in SIZES for seed in SEEDS for v in VARIANTS]


def fingerprint(ratings: pd.DataFrame, items: pd.DataFrame) -> dict:
    """What R saw of a study: row counts and sums of the modelled responses."""
    return {"rows": len(ratings), "sum": int(ratings[["attention", "emotion"]].to_numpy().sum()),
            "godspeed_rows": len(items), "godspeed_sum": int(items["score"].sum())}


def write_studies(out: Path) -> None:
    """The CSVs R reads: ``{key}_ratings.csv`` and ``{key}_godspeed.csv`` per study."""
    out.mkdir(parents=True, exist_ok=True)
    for seed, n, v in keys():
        ratings, items = study(seed, n, v)
        ratings[["participant", "animation", "v_cond", "a_cond", "attention", "emotion"]].to_csv(
            out / f"{key(seed, n, v)}_ratings.csv", index=False)
        items[["participant", "scale", "item", "group", "score"]].to_csv(
            out / f"{key(seed, n, v)}_godspeed.csv", index=False)


def reference() -> pd.DataFrame:
    """R's numbers (long: study, model, quantity, name, value)."""
    return pd.read_csv(DATA / "crossed_clmm_reference.csv.gz", dtype={"name": str}, keep_default_na=False,
                       na_values=["NA"])
