"""Attention and Emotion (Part B Likert items, one row per trial): ordered logistic regression on
v_cond and on a_cond, Tukey contrasts, nominal test, predicted probabilities, with naive SEs (as
the paper) and participant-clustered SEs (one participant's 18 trials are not independent)."""
from __future__ import annotations

import pandas as pd

from .aggregate import FACTORS, check_levels, response_distribution
from .data import LIKERT_ITEMS
from .ordinal import MIN_CLUSTERS, fit_report
from .tables import apa_p

RESPONSES = [1, 2, 3, 4, 5]


def run_likert(ratings: pd.DataFrame, *, ci: str = "profile", authors_coding: bool = False) -> dict:
    """``{"models": {item: {factor: report}}, "distribution": [...], "log": [...]}`` for the two
    items and two factors; each report is :func:`analysis.ordinal.fit_report` with
    ``cluster="participant"``; ``distribution`` holds ``{item, factor, level, response, count,
    percent}`` records (the stacked bars). With ``authors_coding`` v_cond and a_cond enter as
    R's ordered factors do in the authors' ``attention.R``: polynomial contrasts (.L, .Q)."""
    out, log, dist = {}, [], []
    for item in LIKERT_ITEMS:
        if item not in ratings.columns:
            raise ValueError(f"ratings: missing column {item!r}")
        values = pd.to_numeric(ratings[item], errors="coerce")
        bad = ~values.isin(RESPONSES)
        if bad.any():
            raise ValueError(f"ratings: column {item!r} must be an integer 1-5; got "
                             f"{ratings.loc[bad, item].head(3).tolist()} at row(s) {list(ratings.index[bad][:5])}")
        out[item] = {}
        for factor, levels in FACTORS.items():
            check_levels(ratings, factor)
            df = pd.DataFrame({item: values.astype(int), factor: ratings[factor].astype(str),
                               "participant": ratings["participant"].astype(str)})
            rep = fit_report(df, item, factor, levels=list(levels), response_levels=RESPONSES,
                             ci=ci, cluster="participant",
                             contrasts="poly" if authors_coding else "treatment")
            out[item][factor] = rep
            dist += [{"item": item, "factor": factor, **r}
                     for r in response_distribution(df, item, factor, list(levels), RESPONSES)]
            if rep.get("error"):
                log.append({"check": "ordinal model fit", "target": rep["formula"],
                            "result": rep["error"], "decision": f"not estimable: {rep['reason']}; "
                                                                    "the table says so and the rest of the analysis goes on"})
                continue
            unused = [r for r in RESPONSES if str(r) not in rep["response_levels"]]
            if unused:
                log.append({"check": "response levels", "target": rep["formula"],
                            "result": f"no trial answered {unused}",
                            "decision": "unobserved levels left out of the model (their "
                                        "thresholds are not identifiable)"})
            if rep.get("warning"):
                log.append({"check": "ordinal model fit", "target": rep["formula"],
                            "result": rep["warning"], "decision": "reported with this warning"})
            for r in rep["nominal_test"][1:]:
                log.append({"check": "proportional odds (nominal_test LRT)", "target": rep["formula"],
                            "result": f"LRT = {r['lrt']:.4g} on {r['df']} df, {apa_p(r['p'])}"
                            if r.get("p") is not None else r.get("note", "not tested"),
                            "decision": ("not tested" if r.get("p") is None else "assumption tenable"
                                         if r["p"] > 0.05 else "WARNING: proportional odds rejected for this term")
                            + (f" ({r['warning']})" if r.get("warning") else "")})
            log.append({"check": "independence of trials", "target": rep["formula"],
                        "result": f"{rep['clustered']['n_clusters']} participants x trials",
                        "decision": "naive SEs (as the paper) and participant-clustered SEs both reported"})
            if rep["clustered"]["warning"]:
                log.append({"check": "clusters for the clustered SEs", "target": rep["formula"],
                            "result": f"{rep['clustered']['n_clusters']} participants (fewer than {MIN_CLUSTERS})",
                            "decision": "WARNING: " + rep["clustered"]["warning"]})
    return {"models": out, "distribution": dist, "log": log}
