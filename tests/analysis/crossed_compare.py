"""The crossed cumulative link mixed models against ``ordinal::clmm`` on the crossed reference
studies (tests/analysis/crossed_reference.py). Used by tests/analysis/test_clmm_crossed_vs_r.py
and bench/mixed_vs_r.py. Returns ``{"fits", "agree", "worst": {quantity: largest difference /
tolerance}, "notes", "failures"}``; a fit agrees when every quantity is within its tolerance.

Tolerances (issue 22): the logLik never more than 1e-6 below R's; estimates (thresholds and
coefficients, relative to max(|estimate|, SE)), SEs (relative) and the random-effect SDs
(relative to max(SD, 0.1): an SD at the boundary is 0 here and ~1e-6 in R) to ``REL``. R
reaches its optimum only to |gradient| ~1e-4 with crossed effects (clmm cannot use ucminf then,
and nlminb differentiates the Laplace likelihood numerically), so R's estimates themselves are
uncertain at about 1e-5 relative, and its SEs come from a numerical Hessian: ``worst`` shows
how close they are, against ``REL``.
"""
from __future__ import annotations

from collections import defaultdict

import numpy as np

from analysis.clmm import clmm_report
from analysis.data import GROUPS, SCALES
from analysis.mixed import LEVELS
from tests.analysis.crossed_reference import fingerprint, reference, study
from tests.analysis.mixed_compare import _Worst, _parse, _table

LOGLIK_BELOW = 1e-6
REL = 1e-5
SD_FLOOR = 0.1


def models(ratings, items) -> list[tuple]:
    """(name, data, response, terms, groups, levels, response levels) of a study's four models."""
    out = [(f"{item}_crossed", ratings, item, ["v_cond", "a_cond"], ["participant", "animation"], LEVELS,
            [1, 2, 3, 4, 5]) for item in ("attention", "emotion")]
    for scale in SCALES:
        rows = items[items["scale"] == scale]
        out.append((f"{scale}_crossed", rows, "score", ["group"], ["participant", "item"],
                    {"group": list(GROUPS)}, sorted(rows["score"].unique())))
    return out


def compare_crossed(studies: list[str] | None = None, rel: float = REL) -> dict:
    """clmm_report of every crossed model of each study against R."""
    ref = _table(reference())
    keys = sorted({s for s, _ in ref}) if studies is None else studies
    worst, fits, agree, failures, r_failed = defaultdict(float), 0, 0, [], 0
    for k in keys:
        ratings, items = study(*_parse(k))
        data = ref[(k, "data")]
        got = fingerprint(ratings, items)
        if any(abs(got[q] - data[(q, "")]) > 1e-9 for q in got):
            raise AssertionError(f"{k}: the simulated study changed ({got}; R saw {data}); regenerate "
                                 "the reference (tests/analysis/data/crossed_clmm_reference.R)")
        for name, df, response, terms, groups, levels, rl in models(ratings, items):
            if (k, name) not in ref:
                continue
            r = ref[(k, name)]
            fits += 1
            w = _Worst()
            rep = clmm_report(df, response, terms, groups, levels=levels, response_levels=rl)
            if ("loglik", "") not in r:
                r_failed += 1
                agree += 1
                continue
            if rep.get("error"):
                failures.append(f"{k} {name}: {rep['error']}")
                continue
            w.below("logLik below R's", rep["loglik"], r[("loglik", "")], LOGLIK_BELOW)
            key = "logLik above R's (absolute)"
            worst[key] = max(worst[key], rep["loglik"] - r[("loglik", "")])
            for c in rep["coefficients"] + rep["thresholds"]:
                se = r[("se", c["name"])]
                w.check("estimate (rel. to max(|est|, SE))", c["estimate"], r[("estimate", c["name"])], rel,
                        max(abs(r[("estimate", c["name"])]), se))
                w.check("SE (rel.)", c["se"], se, rel, se)
            for re_ in rep["random_effects"]:
                sd = r[("sd", re_["group"])]
                w.check("random-effect SD (rel. to max(SD, 0.1))", re_["sd"], sd, rel, max(sd, SD_FLOOR))
            agree += not w.bad
            if w.bad:
                failures.append(f"{k} {name}")
            for q, x in w.worst.items():
                worst[q] = max(worst[q], x)
    return {"fits": fits, "agree": agree, "worst": dict(worst), "failures": failures,
            "notes": [f"worst: largest |difference| / tolerance (<= 1 agrees; estimates, SEs, SDs at {rel:g})",
                      f"R did not fit {r_failed} of {fits}"] + failures[:10]}
