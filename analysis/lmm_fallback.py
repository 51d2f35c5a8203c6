"""By-participant random slopes in the slider LMMs, and the rule that reduces them when the data
cannot carry them (issue 22).

The design: 18 trials per participant, 2 in each v_cond x a_cond cell; each animation belongs to
one cell (generated animations carry their condition), so v_cond and a_cond vary within
participants and not within animations. The maximal structure (Barr et al. 2013) is therefore
random slopes by participant and an intercept by animation. This analysis takes the slopes of
the main effects, ``(1 + v_cond + a_cond | participant)``: 5 random effects, 15 covariance
parameters. The interaction slopes would add 4 more (45 parameters) resting on 2 trials per
participant and cell; they are not fitted, and the two-way RM ANOVA on cell means, which allows
every participant-by-cell deviation, stands beside the LMMs.

The rule (Bates et al. 2015, Matuschek et al. 2017), each step kept unless its participant term
is singular (a diagonal element of its Cholesky factor below ``SINGULAR_THETA``, as lme4's
``isSingular``, applied to the participant term: an animation variance at 0 is reported, not
reduced, since the animation intercept is the design's stimulus effect):

1. ``(1 + v_cond + a_cond | participant) + (1 | animation)``, correlated;
2. the same slopes uncorrelated, each treatment-coded column its own term
   (``(1 + v_condneutral + ... || participant)`` on 0/1 columns: lme4's ``||`` does not split a
   factor's columns);
3. the slope columns at zero variance dropped, refitted, again while slopes at zero remain;
4. ``(1 | participant) + (1 | animation)`` when no slope is left or only the participant
   intercept is at zero.

A step that cannot be estimated (fewer observations than random effects, say) is recorded and
the rule goes on. ``tests/analysis/data/lmm_slopes_reference.R`` applies the same rule in R.
"""
from __future__ import annotations

import pandas as pd

from .lmm import SINGULAR_THETA, lmer
from .lmm_contrasts import fit_report, formula_of, not_estimable
from .threads import one_blas_thread

RULE = ("maximal by-participant random slopes for v_cond and a_cond, correlated; if the participant "
        "term is singular (a variance at 0 or a degenerate correlation matrix, as lme4's isSingular), "
        "the slopes uncorrelated; if still singular, the slopes with zero variance dropped (repeatedly); "
        "the participant intercept only as the last step (Barr et al. 2013; Bates et al. 2015; "
        "Matuschek et al. 2017)")
__all__ = ["RULE", "SINGULAR_THETA", "lmm_by_rule"]


def _participant_zero(fit, group: str) -> list[str]:
    """The participant term's random effects at zero variance, as column names."""
    out = []
    for z in fit.zero_components:
        g, _, name = z.partition(" ")
        if g == group:
            out.append(name or "(Intercept)")
    return out


@one_blas_thread
def lmm_by_rule(df: pd.DataFrame, response: str, *, levels: dict, groups: list[str],
                interaction: tuple[str, str]) -> dict:
    """The LMM report (:func:`analysis.lmm_contrasts.lmm_report`) of the model the fallback rule
    chooses, with ``random_effects``: ``{"structure" (correlated, uncorrelated, uncorrelated:
    the kept slopes joined by +, or intercepts), "rule", "path"}``; ``path`` records, per model
    tried, ``{structure, formula, remlcrit, zero_variance, decision}`` (or ``error``)."""
    a, b = interaction
    factor_of = {f"{t}{lv}": t for t in (a, b) for lv in list(levels.get(t, []))[1:]}
    all_slopes = list(factor_of)
    group = groups[0]
    path: list[dict] = []

    def attempt(structure: str, slopes: list[str], correlated: bool):
        formula = formula_of(response, interaction, groups, slopes, correlated, factor_of)
        try:
            fit = lmer(df, response, [a, b], groups, levels=levels, interaction=interaction,
                       slopes=slopes, correlated=correlated)
        except ValueError as exc:
            path.append({"structure": structure, "formula": formula, **not_estimable(formula, exc)})
            return None, formula
        path.append({"structure": structure, "formula": formula, "remlcrit": fit.remlcrit,
                     "zero_variance": fit.zero_components})
        return fit, formula

    def chosen(fit, formula, structure, why):
        path[-1]["decision"] = f"chosen: {why}"
        rep = fit_report(fit, formula)
        rep["random_effects"] = {"structure": structure, "rule": RULE, "path": path}
        return rep

    fit, formula = attempt("correlated", all_slopes, True)
    if fit is not None:
        zero = _participant_zero(fit, group)
        if not zero:
            return chosen(fit, formula, "correlated", "the participant term is not singular")
        path[-1]["decision"] = (f"singular: the participant term's Cholesky factor has a zero on its "
                                f"diagonal at {', '.join(zero)} (below {SINGULAR_THETA:g}); the slopes "
                                "uncorrelated next")
    kept, structure = list(all_slopes), "uncorrelated"
    while kept:
        fit, formula = attempt(structure, kept, False)
        if fit is None:
            path[-1]["decision"] = "not estimable; the participant intercept only next"
            break
        zero = _participant_zero(fit, group)
        if not zero:
            return chosen(fit, formula, structure, "no participant variance is at 0")
        slopes_zero = [z for z in zero if z != "(Intercept)"]
        kept = [s for s in kept if s not in slopes_zero]
        if not slopes_zero:
            path[-1]["decision"] = "singular: the participant intercept's variance is 0; the intercepts only next"
            break
        path[-1]["decision"] = (f"singular: zero variance of {', '.join(slopes_zero)}; "
                                + (f"refitted without {'it' if len(slopes_zero) == 1 else 'them'}"
                                   if kept else "no slope left; the intercepts only next"))
        structure = "uncorrelated:" + "+".join(kept)
    fit, formula = attempt("intercepts", [], True)
    if fit is None:
        rep = dict(path[-1])
        rep.pop("structure")
        rep["random_effects"] = {"structure": None, "rule": RULE, "path": path}
        return rep
    return chosen(fit, formula, "intercepts", "the last step of the rule")
