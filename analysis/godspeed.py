"""Godspeed (Parts A and C): reliability, each participant's median per scale and group, and the
ordered logistic models of the paper (on group, on phase, on sex) for each scale.

A median of an even number of items (animacy has six) can fall on a half point (3.5): it is kept
as its own ordered level between its neighbours (3 < 3.5 < 4), never rounded.
"""
from __future__ import annotations

import pandas as pd

from .aggregate import response_distribution
from .data import GODSPEED_ITEMS, GROUPS, SCALES
from .ordinal import MIN_CLUSTERS, fit_report
from .reliability import scale_reliability
from .tables import apa_p

PHASES = ("pre", "post")
SEXES = ("F", "M", "O", "N", "X")  # X: "other / prefer not to say" of studies before O and N
HALF_POINT_NOTE = ("A median of an even number of items can fall on a half point (e.g. 3.5); "
                   "such a median is kept as its own ordered level between its neighbours, "
                   "not rounded.")


def with_groups(godspeed: pd.DataFrame) -> pd.DataFrame:
    """Validate the Godspeed rows and add ``group`` (e.g. ``designed_pre``) and ``phase``."""
    needed = ["participant", "part", "set", "scale", "item", "score"]
    missing = [c for c in needed if c not in godspeed.columns]
    if missing:
        raise ValueError(f"godspeed: missing column(s) {missing}")
    checks = {"part": ("A", "C"), "set": ("designed", "generated"), "scale": SCALES}
    for col, allowed in checks.items():
        bad = ~godspeed[col].isin(allowed)
        if bad.any():
            raise ValueError(f"godspeed: column {col!r} holds {sorted(set(godspeed.loc[bad, col].astype(str)))} "
                             f"at row(s) {list(godspeed.index[bad][:5])}; expected one of {list(allowed)}")
    for scale, items in GODSPEED_ITEMS.items():
        rows = godspeed["scale"] == scale
        bad = rows & ~godspeed["item"].isin(items)
        if bad.any():
            raise ValueError(f"godspeed: unknown {scale} item(s) {sorted(set(godspeed.loc[bad, 'item']))} "
                             f"at row(s) {list(godspeed.index[bad][:5])}; expected one of {list(items)}")
    score = pd.to_numeric(godspeed["score"], errors="coerce")
    bad = score.isna() | ~score.isin([1, 2, 3, 4, 5])
    if bad.any():
        raise ValueError(f"godspeed: column 'score' must be an integer 1-5; got "
                         f"{godspeed.loc[bad, 'score'].head(3).tolist()} at row(s) {list(godspeed.index[bad][:5])}")
    phase = godspeed["part"].map({"A": "pre", "C": "post"})
    return godspeed.assign(participant=godspeed["participant"].astype(str), score=score.astype(int),
                           phase=phase, group=godspeed["set"] + "_" + phase)


def medians(godspeed: pd.DataFrame) -> pd.DataFrame:
    """One row per participant, scale and group: ``median`` of the scale's items, ``n_items``,
    and ``phase``."""
    g = with_groups(godspeed)
    out = g.groupby(["participant", "scale", "group", "phase"], observed=True)["score"] \
        .agg(median="median", n_items="size").reset_index()
    return out


def authors_recode(med: pd.DataFrame) -> tuple[pd.DataFrame, dict]:
    """The authors' coding of one scale's medians (``designed_vs_generated.R``):
    ``factor(as.numeric(ordered(median)), levels = 1:5, ordered = TRUE)``, i.e. each median
    becomes its rank among the distinct medians observed, and a rank above 5 becomes NA, which
    ``polr`` drops. With half points (3.5) the ranks no longer are the scale's values and the
    highest medians are lost. Returns the kept rows (``median`` = the rank) and what was done."""
    observed = sorted(med["median"].unique())
    rank = {v: k + 1 for k, v in enumerate(observed)}
    coded = med["median"].map(rank)
    kept = med.assign(median=coded)[coded <= 5].reset_index(drop=True)
    lost = med[coded > 5]
    return kept, {"observed_levels": [float(v) for v in observed],
                  "codes": {f"{v:g}": (rank[v] if rank[v] <= 5 else None) for v in observed},
                  "n": int(len(med)), "n_dropped": int(len(lost)),
                  "dropped_values": sorted(float(v) for v in lost["median"].unique())}


def _models(med: pd.DataFrame, participants: pd.DataFrame, ci: str) -> dict:
    """The three models of one scale: on group, on phase and on sex."""
    levels = sorted(med["median"].unique())
    with_sex = med.merge(participants[["participant", "sex"]].astype({"participant": str}),
                         on="participant", how="left")
    if with_sex["sex"].isna().any():
        who = sorted(with_sex.loc[with_sex["sex"].isna(), "participant"].unique())
        raise ValueError(f"godspeed: participant(s) {who} have no row (or no sex) in participants.csv")
    sexes = [s for s in SEXES if (with_sex["sex"] == s).any()]
    return {
        "group": fit_report(med, "median", "group", levels=list(GROUPS), response_levels=levels, ci=ci,
                            cluster="participant"),
        "phase": fit_report(med, "median", "phase", levels=list(PHASES), response_levels=levels, ci=ci,
                            cluster="participant"),
        "sex": fit_report(with_sex, "median", "sex", levels=sexes, response_levels=levels, ci=ci,
                          cluster="participant"),
    }


def run_godspeed(godspeed: pd.DataFrame, participants: pd.DataFrame, *, ci: str = "profile",
                 authors_coding: bool = False) -> dict:
    """Reliability, medians and models for both scales, with a decision log. With
    ``authors_coding`` the models are fitted on the authors' recoded medians
    (:func:`authors_recode`, reported under ``authors_coding``) instead of the medians themselves.

    Returns ``{"reliability": [...], "medians": [...], "half_points": {...}, "distribution":
    [{scale, level (group), response (median), count, percent}], "models": {scale: {"group",
    "phase", "sex"}}, "log": [...]}``.
    """
    g = with_groups(godspeed)
    log = []
    reliability = scale_reliability(g, SCALES)
    for rec in reliability:
        if rec["group"] != "all":
            continue
        ok = rec.get("alpha") is not None and rec["acceptable"]
        log.append({"check": "reliability (Cronbach's alpha > 0.7)", "target": rec["scale"],
                    "result": f"alpha = {rec['alpha']:.4g} (95% CI {rec['conf_low']:.3g} to "
                              f"{rec['conf_high']:.3g})" if rec.get("alpha") is not None else rec.get("note"),
                    "decision": "items collapsed into the median" if ok else
                    "WARNING: alpha not above 0.7; items collapsed into the median anyway, as the "
                    "paper's design requires, but the scale's consistency is questionable"})
        if rec.get("missing_note"):
            log.append({"check": "reliability: incomplete questionnaires", "target": rec["scale"],
                        "result": rec["missing_note"], "decision": "pairwise-complete covariances, as psych"})
    med = medians(godspeed)
    expected = med["scale"].map({k: len(v) for k, v in GODSPEED_ITEMS.items()})
    short = med[med["n_items"] != expected]
    for rec in short.to_dict("records"):
        log.append({"check": "questionnaire complete", "target": f"{rec['scale']}, {rec['group']}",
                    "result": f"participant {rec['participant']} answered {rec['n_items']} of "
                              f"{len(GODSPEED_ITEMS[rec['scale']])} items",
                    "decision": "median of the items answered"})
    half = med[med["median"] % 1 != 0]
    half_points = {"count": int(len(half)), "levels": sorted(float(v) for v in half["median"].unique()),
                   "note": HALF_POINT_NOTE}
    if len(half):
        log.append({"check": "half-point medians", "target": ", ".join(sorted(half["scale"].unique())),
                    "result": f"{len(half)} median(s) on a half point", "decision": HALF_POINT_NOTE})
    distribution = []
    for scale in SCALES:
        rows = med[med["scale"] == scale]
        distribution += [{"scale": scale, **r} for r in response_distribution(
            rows, "median", "group", list(GROUPS), sorted(rows["median"].unique()))]
    models, recoding = {}, {}
    for scale in SCALES:
        rows = med[med["scale"] == scale]
        if authors_coding:
            rows, recoding[scale] = authors_recode(rows)
            rc = recoding[scale]
            log.append({"check": "authors' coding (--authors-coding)", "target": scale,
                        "result": f"medians recoded to their rank among {len(rc['observed_levels'])} observed "
                                  f"levels; {rc['n_dropped']} of {rc['n']} medians above rank 5 became NA "
                                  f"(values {', '.join(f'{v:g}' for v in rc['dropped_values']) or 'none'})",
                        "decision": "models fitted as designed_vs_generated.R does, to compare with the "
                                    "paper's tables; not the analysis this report recommends"})
        models[scale] = _models(rows, participants, ci)
        for name, rep in models[scale].items():
            if rep.get("error"):
                log.append({"check": "ordinal model fit", "target": f"{scale}: {rep['formula']}",
                            "result": rep["error"], "decision": f"not estimable: {rep['reason']}; "
                                                                    "the table says so and the rest of the analysis goes on"})
                continue
            if rep.get("warning"):
                log.append({"check": "ordinal model fit", "target": f"{scale}: {rep['formula']}",
                            "result": rep["warning"], "decision": "reported with this warning"})
            if rep["clustered"]["warning"]:
                log.append({"check": "clusters for the clustered SEs", "target": f"{scale}: {rep['formula']}",
                            "result": f"{rep['clustered']['n_clusters']} participants (fewer than {MIN_CLUSTERS})",
                            "decision": "WARNING: " + rep["clustered"]["warning"]})
            nt = [r for r in rep["nominal_test"] if r["term"] != "<none>"]
            for r in nt:
                log.append({"check": "proportional odds (nominal_test LRT)",
                            "target": f"{scale}: {rep['formula']}",
                            "result": f"LRT = {r['lrt']:.4g} on {r['df']} df, {apa_p(r['p'])}"
                            if r.get("p") is not None else r.get("note", "not tested"),
                            "decision": ("not tested" if r.get("p") is None else "assumption tenable"
                                         if r["p"] > 0.05 else "WARNING: proportional odds rejected for this term")
                            + (f" ({r['warning']})" if r.get("warning") else "")})
    out = {"reliability": reliability, "medians": med.to_dict("records"), "half_points": half_points,
           "distribution": distribution, "models": models, "log": log}
    if authors_coding:
        out["authors_coding"] = recoding
    return out
