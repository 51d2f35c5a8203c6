"""A small study (a pilot of 3 to 8 participants) is analysed without an error and without a
numerical warning: where the participant-clustered covariance is singular (fewer clusters than
parameters), those SEs, z and p are not estimable (NaN) and the model's warning says so."""
from __future__ import annotations

import math
import warnings

import pytest

from analysis.pipeline import run_analysis
from analysis.simulate import simulate_study


@pytest.mark.parametrize("n", [3, 6])
@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_a_pilot_sized_study_runs_without_errors_or_warnings(n, seed):
    """run_analysis of a seeded simulated study of n participants raises nothing and warns
    nothing (6 participants, seed 2 divided by a zero clustered SE before)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        results = run_analysis(simulate_study(n, seed), ci="wald", boot_draws=50)
    for scale, models in results["godspeed"]["models"].items():
        for kind, rep in models.items():
            clustered = rep.get("clustered")
            if not clustered:
                continue
            nan_se = [c for c in clustered.get("coefficients", []) if c["se"] is not None and math.isnan(c["se"])]
            if nan_se:
                assert "singular" in clustered["warning"], (scale, kind, clustered["warning"])
                assert all(math.isnan(c["p"]) for c in nan_se)
