"""Cronbach's alpha as psych::alpha, with the Feldt interval."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pingouin as pg
import pytest
from numpy.testing import assert_allclose

from analysis.reliability import cronbach_alpha, scale_reliability


def test_alpha_equals_psych():
    """pingouin's cronbach_wide_missing data (12 responses, 3 incomplete): alpha from the
    pairwise-complete covariances, as psych::alpha's default, and the incomplete responses are
    counted and named in a note rather than dropped silently."""
    data = pg.read_dataset("cronbach_wide_missing")
    # R: C <- cov(x, use = "pairwise"); k <- ncol(x); k / (k - 1) * (1 - sum(diag(C)) / sum(C))
    #    (psych::alpha(x)$total$raw_alpha's formula with its default use = "pairwise")
    res = cronbach_alpha(data)
    assert_allclose(res["alpha"], 0.732660835214447, rtol=1e-9)
    assert (res["n"], res["n_complete"], res["n_incomplete"], res["k"]) == (12, 9, 3, 11)
    assert "3 of 12 questionnaires incomplete" in res["missing_note"] and "pairwise" in res["missing_note"]


def test_alpha_listwise_when_complete():
    """On the complete rows alone, alpha is psych's use = "complete.obs" value and there is no
    missing-data note."""
    data = pg.read_dataset("cronbach_wide_missing").dropna()
    # R: psych::alpha(data, use = "complete.obs")$total$raw_alpha (value from pingouin's docs)
    res = cronbach_alpha(data)
    assert_allclose(res["alpha"], 0.8016949152542373, rtol=1e-6)
    assert res["n_incomplete"] == 0 and "missing_note" not in res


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
    """One item or fewer than three responses is a ValueError."""
    with pytest.raises(ValueError, match="at least 2 items"):
        cronbach_alpha(pd.DataFrame({"a": [1, 2, 3, 4]}))
    with pytest.raises(ValueError, match="at least 3 responses"):
        cronbach_alpha(pd.DataFrame({"a": [1, 2], "b": [2, 3]}))
