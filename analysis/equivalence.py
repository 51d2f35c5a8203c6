"""Equivalence test for H3: two one-sided tests (TOST, Schuirmann 1987) on the participants'
Godspeed median scores, generated minus designed, paired by participant, within each phase.

H3 says generated animations are not perceived as less anthropomorphic or animate than the
designed ones. A non-significant difference test cannot show that; TOST can: with bound delta
(scale points), H0 is |mu_d| >= delta, rejected when both

    t_lower = (mean(d) + delta) / SE   (R: t.test(d, mu = -delta, alternative = "greater"))
    t_upper = (mean(d) - delta) / SE   (R: t.test(d, mu =  delta, alternative = "less"))

are significant at alpha, i.e. when the 1 - 2 alpha (90 %) CI of mu_d lies inside (-delta,
delta). The lower test alone is the non-inferiority test of "not less". The two-sided paired
t-test (``t.test(d)``) is reported beside it as the difference test.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from .tables import apa_p

DEFAULT_BOUND = 0.5   # scale points of a 1-5 Godspeed item; a study setting (analyze --equivalence-bound)
ALPHA = 0.05


def tost_paired(d: np.ndarray, bound: float, alpha: float = ALPHA) -> dict:
    """TOST of the paired differences ``d`` against (-bound, bound); see the module docstring.
    Returns n, mean, SD, SE, df, both one-sided t and p, the TOST p (the larger), the
    1 - 2 alpha CI, ``equivalent``, and the two-sided difference test (t, p, 95 % CI)."""
    if not bound > 0:
        raise ValueError(f"equivalence bound must be a positive number of scale points, got {bound!r}")
    d = np.asarray(d, dtype=float)
    n = len(d)
    if n < 2:
        raise ValueError(f"not estimable: {n} paired difference(s); TOST needs at least 2")
    mean, sd = float(d.mean()), float(d.std(ddof=1))
    if sd == 0:
        raise ValueError("not estimable: zero variance (every participant's difference is "
                         f"{mean:g})")
    se, df = sd / np.sqrt(n), n - 1
    t_lo, t_hi = (mean + bound) / se, (mean - bound) / se
    p_lo, p_hi = float(stats.t.sf(t_lo, df)), float(stats.t.cdf(t_hi, df))
    q = float(stats.t.ppf(1 - alpha, df))
    t0 = mean / se
    q95 = float(stats.t.ppf(0.975, df))
    return {"n": n, "mean_difference": mean, "sd": sd, "se": float(se), "df": float(df),
            "bound": float(bound), "alpha": alpha,
            "t_lower": float(t_lo), "p_lower": p_lo, "t_upper": float(t_hi), "p_upper": p_hi,
            "p_tost": max(p_lo, p_hi), "conf_level": 1 - 2 * alpha,
            "conf_low": mean - q * se, "conf_high": mean + q * se,
            "equivalent": bool(max(p_lo, p_hi) < alpha), "non_inferior": bool(p_lo < alpha),
            "difference_test": {"t": float(t0), "df": float(df), "p": float(2 * stats.t.sf(abs(t0), df)),
                                "conf_low": mean - q95 * se, "conf_high": mean + q95 * se}}


def h3_equivalence(medians: pd.DataFrame, bound: float = DEFAULT_BOUND, alpha: float = ALPHA) -> dict:
    """TOST of generated - designed medians per scale and phase (``medians``: participant,
    scale, group, median, as :func:`analysis.godspeed.medians`). Participants without both
    medians of a pair are dropped from that test and named. Returns ``{"bound", "alpha",
    "tests": [...], "dropped": [...], "verdict", "statement"}``."""
    if not bound > 0:
        raise ValueError(f"equivalence bound must be a positive number of scale points, got {bound!r}")
    tests, dropped = [], []
    for scale in sorted(medians["scale"].unique()):
        rows = medians[medians["scale"] == scale]
        wide = rows.pivot_table(index="participant", columns="group", values="median", aggfunc="first")
        for phase in ("pre", "post"):
            gen, des = f"generated_{phase}", f"designed_{phase}"
            pair = wide.reindex(columns=[gen, des])
            gone = pair.index[pair.isna().any(axis=1)]
            dropped += [{"participant": str(p), "scale": scale, "phase": phase,
                         "reason": f"no {scale} median for both {des} and {gen}"} for p in gone]
            pair = pair.dropna()
            rec = {"scale": scale, "phase": phase, "contrast": f"{gen} - {des}"}
            try:
                rec.update(tost_paired((pair[gen] - pair[des]).to_numpy(), bound, alpha))
            except ValueError as exc:
                rec.update(n=int(len(pair)), error=str(exc) if str(exc).startswith("not estimable")
                           else f"not estimable: {exc}", equivalent=None)
            tests.append(rec)
    ok = [t for t in tests if t.get("equivalent") is not None]
    if not ok:
        verdict = "not tested"
    elif all(t["equivalent"] for t in ok) and len(ok) == len(tests):
        verdict = "equivalent"
    elif all(t["non_inferior"] for t in ok) and len(ok) == len(tests):
        verdict = "non-inferior"
    else:
        verdict = "not shown"
    detail = "; ".join(
        f"{t['scale']} {t['phase']}: " + (t["error"] if t.get("error") else
                                          f"mean difference {t['mean_difference']:.3f} (90 % CI "
                                          f"{t['conf_low']:.3f} to {t['conf_high']:.3f}), TOST {apa_p(t['p_tost'])}"
                                          f" ({'equivalent' if t['equivalent'] else 'not shown equivalent'})")
        for t in tests)
    statement = (f"Equivalence (TOST, bound ±{bound:g} scale points, alpha {alpha:g}): {verdict}. {detail}.")
    return {"bound": float(bound), "alpha": alpha, "tests": tests, "dropped": dropped,
            "verdict": verdict, "statement": statement}
