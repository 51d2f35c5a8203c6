"""Effect sizes with confidence intervals, APA style: d_z of a paired difference and the
generalised eta squared of a one-way repeated-measures ANOVA.

- ``dz_ci``: Cohen's d_z = mean(d) / sd(d) with the exact interval from the noncentral t
  distribution (invert ``pt(t, df, ncp)``; the method of ``MBESS::ci.sm`` and of
  ``effectsize::cohens_d(paired = TRUE)``, neither installed here: the tests pin the numbers R's
  ``uniroot`` on ``pt`` gives, with the R code in a comment).
- ``ges_bootstrap_ci``: a percentile bootstrap over participants (rows resampled with
  replacement, seeded), since no closed-form interval exists for eta squared of a within design.
"""
from __future__ import annotations

import numpy as np
from scipy import optimize, stats

DEFAULT_DRAWS = 2000   # bootstrap resamples for the eta squared intervals
CHUNK = 200            # resamples drawn at once (memory: CHUNK x n x k doubles)


def dz_ci(t: float, n: int, level: float = 0.95) -> tuple[float | None, float | None]:
    """The ``level`` interval of d_z from the observed paired ``t`` on ``n`` pairs: the
    noncentrality parameters whose t distribution puts ``t`` at the upper and lower tail
    quantiles, divided by sqrt(n). None when t is not finite or n < 2."""
    if n < 2 or t is None or not np.isfinite(t):
        return None, None
    if t < 0:   # the t distribution's symmetry: scipy's nct is inaccurate far in its left tail
        lo, hi = dz_ci(-t, n, level)
        return -hi, -lo
    df = n - 1
    tail = (1 - level) / 2

    def cdf(ncp: float) -> float:
        value = stats.nct.cdf(t, df, ncp)
        # far tails can come back NaN: the cdf there is 0 (ncp >> t) or 1 (ncp << t)
        return value if np.isfinite(value) else float(ncp < t)

    def limit(prob: float) -> float:
        f = lambda ncp: cdf(ncp) - prob   # decreasing in ncp
        lo, hi = t - 10.0, t + 10.0
        while f(lo) < 0:
            lo -= 10.0
        while f(hi) > 0:
            hi += 10.0
        return optimize.brentq(f, lo, hi, xtol=1e-12)
    return float(limit(1 - tail) / np.sqrt(n)), float(limit(tail) / np.sqrt(n))


def ges_matrix(x: np.ndarray) -> np.ndarray:
    """Generalised eta squared of one-way within designs, vectorised: ``x`` is (..., n, k);
    SS_effect / (SS_effect + SS_subjects + SS_error) = SS_effect / SS_total."""
    n = x.shape[-2]
    grand = x.mean(axis=(-2, -1), keepdims=True)
    ss_effect = n * ((x.mean(axis=-2, keepdims=True) - grand) ** 2).sum(axis=(-2, -1))
    ss_total = ((x - grand) ** 2).sum(axis=(-2, -1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return ss_effect / ss_total


def ges_bootstrap_ci(x: np.ndarray, *, draws: int = DEFAULT_DRAWS, seed: int | list = 0,
                     level: float = 0.95) -> dict:
    """Percentile bootstrap interval of the generalised eta squared of ``x`` (n participants x
    k levels): ``draws`` resamples of the participants (with replacement) from
    ``numpy.random.default_rng(seed)``. Resamples with zero variance are left out and counted.
    Returns ``{conf_low, conf_high, draws, draws_used, seed, method}``."""
    if draws < 1:
        raise ValueError(f"bootstrap draws must be at least 1, got {draws}")
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    rng = np.random.default_rng(seed)
    values = []
    for start in range(0, draws, CHUNK):
        size = min(CHUNK, draws - start)
        idx = rng.integers(0, n, size=(size, n))
        values.append(ges_matrix(x[idx]))           # (size,)
    values = np.concatenate(values)
    ok = values[np.isfinite(values)]
    tail = (1 - level) / 2
    lo, hi = (np.quantile(ok, [tail, 1 - tail]) if ok.size else (None, None))
    return {"conf_low": None if lo is None else float(lo), "conf_high": None if hi is None else float(hi),
            "ci_level": level, "draws": int(draws), "draws_used": int(ok.size),
            "seed": seed if isinstance(seed, int) else list(seed),
            "method": "percentile bootstrap over participants"}
