"""Godspeed as an item-level cumulative link mixed model per scale (issue 22):
``ordinal::clmm(score ~ group + (1 | participant) + (1 | item), link = "logit")`` on the item
answers, crossed participant and item intercepts, by the Laplace approximation.

The paper collapses each questionnaire into the median of its items, which for animacy's six
items falls on half points (nine ordered levels for four answers per participant). The item
model keeps every answer on the scale's own five levels and lets items differ in how high
they are answered; H3's mixed verdict rests on it (:func:`analysis.mixed.h3_mixed`), with the
median models beside it.
"""
from __future__ import annotations

import pandas as pd

from .clmm import clmm_report
from .data import GROUPS, SCALES
from .godspeed import with_groups

GROUPS_ITEMS = ["participant", "item"]
# Measured by `python bench/mixed_vs_r.py --laplace` (docs/analysis-matched-to-r.md): the same
# item answers with the participant intercept alone, where AGQ is possible.
LAPLACE_WHY = (
    "crossed participant and item intercepts cannot be integrated by adaptive Gauss-Hermite "
    "quadrature (ordinal::clmm allows nAGQ > 1 only for a single grouping factor), so this model "
    "uses the Laplace approximation. The median models use AGQ-10 because with four medians per "
    "participant Laplace's logLik is 0.2-0.4 below the integral. Here a participant gives 20 "
    "(anthropomorphism) or 24 (animacy) answers per scale, and Laplace is close: on the item "
    "answers with the participant intercept alone (where AGQ is possible), over {studies}, "
    "Laplace's logLik is at most {ll:.2g} per participant below AGQ-10's and its group "
    "coefficients differ from AGQ-10's by at most {coef:.2g} SE")
LAPLACE_MEASURED = {"studies": "36 fits on 18 reference studies (seeds 101-103; 12, 24, 60 participants; "
                               "balanced and unbalanced)", "ll": 0.0055, "coef": 0.00083}


def laplace_why() -> str:
    return LAPLACE_WHY.format(**LAPLACE_MEASURED)


def _missing(rows: pd.DataFrame, scale: str) -> str | None:
    """Why a scale's item model cannot be fitted before trying: no answers, or a group without."""
    if rows.empty:
        return f"no Godspeed answers on the {scale} scale"
    absent = [g for g in GROUPS if not (rows["group"] == g).any()]
    if absent:
        return f"no {scale} answers for group(s) {absent}"
    return None


def item_models(godspeed: pd.DataFrame, progress=None) -> tuple[dict, list[dict]]:
    """``({scale: CLMM report}, log entries)`` of ``score ~ group + (1 | participant) + (1 |
    item)`` per scale on the Godspeed item answers (godspeed.csv rows). A scale with no answers,
    or a group with none, is ``{formula, estimable: False, reason, error}`` and the other scale
    is fitted. ``progress`` (optional) is called with a label before each model."""
    step = progress or (lambda label: None)
    items = with_groups(godspeed)
    formula = "score ~ group + (1 | participant) + (1 | item)"
    out, log = {}, []
    for scale in SCALES:
        step(f"CLMM {scale} items")
        rows = items[items["scale"] == scale]
        why = _missing(rows, scale)
        if why:
            rep = {"formula": formula, "estimable": False, "reason": "missing data", "error": f"not estimable: {why}"}
        else:
            rep = clmm_report(rows, "score", ["group"], GROUPS_ITEMS, levels={"group": list(GROUPS)},
                              response_levels=sorted(rows["score"].unique()))
        out[scale] = rep
        target = f"{scale} (item level): {formula}"
        if rep.get("error"):
            log.append({"check": "mixed ordinal model fit (clmm)", "target": target, "result": rep["error"],
                        "decision": "model not reported; H3 uses the median model for this scale"})
        elif rep.get("warning"):
            log.append({"check": "mixed ordinal model fit (clmm)", "target": target, "result": rep["warning"],
                        "decision": "reported with this warning"})
    return out, log
