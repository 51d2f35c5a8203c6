"""Post hoc paired t-tests, Bonferroni-adjusted, as ``rstatix::pairwise_t_test(paired = TRUE,
p.adjust.method = "bonferroni")`` — but paired by participant id (rstatix pairs by row order,
which is only right when the rows happen to be sorted the same way in every level).
"""
from __future__ import annotations

from itertools import combinations

import numpy as np
import pandas as pd
from scipy import special

from .effect_sizes import dz_ci
from .tables import apa_p

ALPHA = 0.05


def paired_t_matrix(wide: np.ndarray, levels: list[str], *, with_dz: bool = True) -> list[dict]:
    """Paired t-tests between every pair of columns of ``wide`` (n subjects, k levels; rows are
    subjects, so pairing is by construction). ``group1 - group2`` differences, as R's
    ``t.test(x1, x2, paired = TRUE)`` (mean difference with its 95 % CI); ``p_adj`` = min(1, p *
    number of pairs); ``d_z`` = mean / SD of the differences with its noncentral-t 95 % CI
    (:func:`analysis.effect_sizes.dz_ci`; None when the differences do not vary; ``with_dz``
    False skips the interval, for the power simulation)."""
    wide = np.asarray(wide, dtype=float)
    n = wide.shape[0]
    pairs = list(combinations(range(len(levels)), 2))
    records = []
    for i, j in pairs:
        d = wide[:, i] - wide[:, j]
        mean, sd = d.mean(), d.std(ddof=1)
        se = sd / np.sqrt(n)
        t = mean / se if se > 0 else (np.inf * np.sign(mean) if mean else np.nan)
        p = float(2 * special.stdtr(n - 1, -abs(t))) if np.isfinite(t) else (0.0 if mean else 1.0)
        half = special.stdtrit(n - 1, 0.975) * se
        dz = mean / sd if sd > 0 else None
        dz_lo, dz_hi = dz_ci(float(t), n) if dz is not None and with_dz else (None, None)
        records.append({"group1": levels[i], "group2": levels[j], "n": int(n), "estimate": float(mean),
                        "conf_low": float(mean - half), "conf_high": float(mean + half),
                        "t": float(t), "df": float(n - 1), "p": p,
                        "p_adj": float(min(1.0, p * len(pairs))),
                        "d_z": dz, "d_z_conf_low": dz_lo, "d_z_conf_high": dz_hi})
    for r in records:
        r["significant"] = bool(r["p_adj"] < ALPHA)
    return records


def pairwise_paired_t(df: pd.DataFrame, dv: str, within: str, subject: str = "participant",
                      levels: tuple[str, ...] | None = None) -> list[dict]:
    """Bonferroni-adjusted paired t-tests between the levels of ``within``, pairing rows by
    ``subject`` (a merge on the id, never row order). Subjects without every level are left out,
    as in the ANOVA the tests follow. R: ``pairwise_t_test(df, dv ~ within, paired = TRUE,
    p.adjust.method = "bonferroni")`` on data sorted by subject."""
    from .anova import complete_cases
    wide, _ = complete_cases(df, dv, within, subject, levels)
    if len(wide) < 2:
        raise ValueError(f"paired t-tests of {dv!r} by {within!r} need at least 2 complete "
                         f"participants, got {len(wide)}")
    return paired_t_matrix(wide.to_numpy(), [str(c) for c in wide.columns])


def posthoc_decision(anova: dict, normality: list[dict]) -> tuple[bool, str]:
    """The paper's rule: post hoc tests only for a significant ANOVA whose normality was not
    violated at any level. Returns ``(run, reason)``."""
    if not anova.get("estimable", True):
        return False, f"ANOVA {anova['error']}: no post hoc tests"
    if not anova["significant"]:
        return False, (f"ANOVA not significant ({apa_p(anova['p_used'])}, not below .05): "
                       "no post hoc tests")
    violated = [r["level"] for r in normality if r["normal"] is False]
    if violated:
        return False, (f"normality violated (Shapiro-Wilk p <= .05) at level(s) {violated}: "
                       "no post hoc tests, as in the paper")
    return True, "ANOVA significant and normality not violated: post hoc paired t-tests"
