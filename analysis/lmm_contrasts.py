"""Tests of a fitted LMM's factors: Satterthwaite F tests and EMM contrasts, as lmerTest/emmeans.

- ``anova(m, type = 3)`` (lmerTest): one F test per term. In the full ``a * b`` model the type
  III hypothesis of a main effect is that its estimated marginal means (equal weights over the
  other factor's levels) are equal; of the interaction, that every product coefficient is 0.
- ``emmeans(m, pairwise ~ a, lmer.df = "satterthwaite", adjust = "none")``: each pair of
  marginal means, its SE and Satterthwaite df; the Bonferroni-adjusted p (x the number of
  pairs, capped at 1) beside it, as the paper's post hoc tests.
"""
from __future__ import annotations

from itertools import combinations

import numpy as np
import pandas as pd
from scipy import stats

from .lmm import LmmFit, lmer, model_matrix
from .threads import one_blas_thread


def emm_rows(fit: LmmFit, factor: str) -> tuple[list[str], np.ndarray]:
    """(levels, L): row i of L gives the marginal mean of level i of ``factor`` (averaged with
    equal weights over the other term's observed levels)."""
    design = fit.design
    terms = design.terms
    grid = pd.MultiIndex.from_product([design.levels[t] for t in terms], names=terms).to_frame(index=False)
    X, _ = model_matrix(design, grid, fit.interaction)
    levels = list(design.levels[factor])
    return levels, np.array([X[(grid[factor] == lv).to_numpy()].mean(axis=0) for lv in levels])


def emm_contrasts(fit: LmmFit, factor: str) -> list[dict]:
    """Every pair ``level1 - level2`` of the marginal means of ``factor`` (in level order):
    estimate, SE, Satterthwaite df, t, p and Bonferroni-adjusted p."""
    levels, E = emm_rows(fit, factor)
    pairs = list(combinations(range(len(levels)), 2))
    L = np.array([E[i] - E[j] for i, j in pairs])
    out = []
    for (i, j), (est, se, df) in zip(pairs, fit.satterthwaite(L)):
        t = est / se
        p = float(2 * stats.t.sf(abs(t), df))
        out.append({"contrast": f"{levels[i]} - {levels[j]}", "level1": levels[i], "level2": levels[j],
                    "estimate": est, "se": se, "df": df, "t": t, "p": p,
                    "p_adj": min(1.0, p * len(pairs)), "adjust": "bonferroni"})
    return out


def f_tests(fit: LmmFit) -> list[dict]:
    """lmerTest's type III F test of each term (main effects, then the interaction)."""
    out = []
    for term in fit.design.terms:
        _, E = emm_rows(fit, term)
        out.append((term, E[1:] - E[0]))
    if fit.interaction is not None:
        a, b = fit.interaction
        cols = [k for k, n in enumerate(fit.names) if ":" in n]
        out.append((f"{a}:{b}", np.eye(len(fit.names))[cols]))
    rows = []
    for term, L in out:
        F, ndf, ddf = fit.f_test(L)
        rows.append({"term": term, "F": F, "num_df": ndf, "den_df": ddf, "p": float(stats.f.sf(F, ndf, ddf))})
    return rows


def formula_of(response: str, interaction: tuple[str, str], groups: list[str],
               slopes: list[str] | None = None, correlated: bool = True, factor_of: dict | None = None) -> str:
    """R's formula of the model: ``(1 + v_cond + a_cond | participant)`` when the slopes are
    whole factors and correlated, ``(1 + v_condneutral + ... || participant)`` (0/1 columns)
    when uncorrelated, ``(1 | g)`` for an intercept."""
    a, b = interaction
    terms = []
    for k, g in enumerate(groups):
        if k == 0 and slopes:
            cols = list(slopes)
            if correlated and factor_of:
                seen = []
                for c in cols:
                    if factor_of[c] not in seen:
                        seen.append(factor_of[c])
                cols = seen
            terms.append(f"(1 + {' + '.join(cols)} {'|' if correlated else '||'} {g})")
        else:
            terms.append(f"(1 | {g})")
    return f"{response} ~ {a} * {b} + " + " + ".join(terms)


def fit_report(fit: LmmFit, formula: str) -> dict:
    """The report of a fitted LMM (see :func:`lmm_report`): Satterthwaite df, F tests, EMM
    contrasts (the costly part: derivatives of the REML deviance)."""
    fixed = []
    for name, (est, se, ddf) in zip(fit.names, fit.satterthwaite(np.eye(len(fit.beta)))):
        t = est / se
        fixed.append({"name": name, "estimate": est, "se": se, "df": ddf, "t": t,
                      "p": float(2 * stats.t.sf(abs(t), ddf))})
    var = fit.variances
    total = sum(var.values())
    slopes = len(fit.re_columns) > 1
    # an ICC is a share of one total variance: with slopes the participant variance depends on
    # the condition, so none is given
    components = []
    for key, v in var.items():
        group, _, name = key.partition(" ")
        components.append({"group": group, "name": name or ("(Intercept)" if group != "Residual" else ""),
                           "variance": v, "sd": float(np.sqrt(v)),
                           "icc": None if slopes or group == "Residual" else v / total})
    zero = fit.zero_components
    return {"formula": formula, "n": fit.n, "method": "REML", "df_method": "Satterthwaite",
            "n_levels": dict(zip(fit.groups, fit.n_levels)), "fixed_effects": fixed,
            "random_slopes": list(fit.re_columns[1:]), "correlated": fit.correlated,
            "variance_components": components,
            "correlations": [{"group": fit.groups[0], "term1": a, "term2": b,
                              "correlation": None if np.isnan(c) else c} for a, b, c in fit.correlations],
            "icc": None if slopes else {g: var[g] / total for g in fit.groups}, "remlcrit": fit.remlcrit,
            "singular": fit.singular, "zero_variance": zero,
            "anova": f_tests(fit),
            "emmeans": {t: emm_contrasts(fit, t) for t in fit.design.terms},
            "warning": "singular fit: a random-effect variance is estimated at 0 "
                       f"({', '.join(zero)})" if zero else None}


def not_estimable(formula: str, exc: ValueError) -> dict:
    """The report of a model that cannot be estimated: ``{"formula", "error"}``."""
    msg = str(exc)
    return {"formula": formula, "error": msg if msg.startswith("not estimable") else f"not estimable: {msg}"}


@one_blas_thread
def lmm_report(df: pd.DataFrame, response: str, *, levels: dict, groups: list[str],
               interaction: tuple[str, str], slopes: list[str] | None = None,
               correlated: bool = True) -> dict:
    """The report of ``lmer(response ~ a * b + (1 [+ slopes] | g1) + (1 | g2))``: fixed effects
    (estimate, SE, Satterthwaite df, t, p), variance components (variance and SD per random
    effect and the residual; correlations of correlated slopes), ICCs (each random factor's
    share of the total variance; intercept models only), REML criterion. A model that cannot be
    estimated gives ``{"formula", "error"}``."""
    a, b = interaction
    factor_of = {f"{t}{lv}": t for t in (a, b) for lv in levels.get(t, [])}
    formula = formula_of(response, interaction, groups, slopes, correlated, factor_of)
    try:
        fit = lmer(df, response, [a, b], groups, levels=levels, interaction=interaction,
                   slopes=slopes, correlated=correlated)
    except ValueError as exc:
        return not_estimable(formula, exc)
    return fit_report(fit, formula)
