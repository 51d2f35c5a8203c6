"""Cronbach's alpha as psych::alpha, with the Feldt interval."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pingouin as pg
import pytest
from numpy.testing import assert_allclose

from analysis.reliability import cronbach_alpha, scale_reliability


def test_alpha_equals_psych():
    """pingouin's cronbach_wide_missing data, complete rows: alpha equals psych's."""
    data = pg.read_dataset("cronbach_wide_missing")
    # R: psych::alpha(data, use = "complete.obs")$total$raw_alpha (value from pingouin's docs)
    res = cronbach_alpha(data)
    assert_allclose(res["alpha"], 0.8016949152542373, rtol=1e-6)
    assert (res["n"], res["k"]) == (9, 11)


def test_feldt_interval_on_complete_data():
    """On complete data the Feldt interval equals psych's/pingouin's (pingouin rounds it to 3
    decimals): 1 - (1 - alpha) F quantiles with n - 1 and (n - 1)(k - 1) df."""
    long = pg.read_dataset("cronbach_alpha")
    wide = long.pivot(index="Subj", columns="Items", values="Scores")
    res = cronbach_alpha(wide)
    alpha, ci = pg.cronbach_alpha(data=wide)
    assert_allclose(res["alpha"], alpha, rtol=1e-12)
    assert_allclose([res["conf_low"], res["conf_high"]], ci, atol=5e-4)
    assert res["conf_low"] < res["alpha"] < res["conf_high"]
    assert res["ci_method"] == "Feldt"


def _godspeed(noise: float, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(30):
        trait = rng.normal()
        for group in ("designed_pre", "generated_pre"):
            for item in ("i1", "i2", "i3", "i4"):
                rows.append({"participant": p, "group": group, "scale": "s", "item": item,
                             "score": float(np.clip(np.round(3 + trait + rng.normal(0, noise)), 1, 5))})
    return pd.DataFrame(rows)


def test_low_alpha_warns():
    """Items that are mostly noise give alpha <= 0.7 and a warning; consistent items do not."""
    noisy = scale_reliability(_godspeed(noise=3.0), ("s",))
    pooled = next(r for r in noisy if r["group"] == "all")
    assert pooled["alpha"] <= 0.7 and "warning" in pooled and not pooled["acceptable"]
    tight = next(r for r in scale_reliability(_godspeed(noise=0.3), ("s",)) if r["group"] == "all")
    assert tight["alpha"] > 0.7 and "warning" not in tight
    assert {r["group"] for r in noisy} == {"all", "designed_pre", "generated_pre"}


def test_too_few_items_or_rows_is_an_error():
    """One item or fewer than three complete responses is a ValueError."""
    with pytest.raises(ValueError, match="at least 2 items"):
        cronbach_alpha(pd.DataFrame({"a": [1, 2, 3, 4]}))
    with pytest.raises(ValueError, match="at least 3 complete"):
        cronbach_alpha(pd.DataFrame({"a": [1, 2], "b": [2, 3]}))
