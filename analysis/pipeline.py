"""The whole analysis of the paper's "Statistical analysis" and "Results" sections, as one dict.

``run_analysis(data)`` returns a JSON-serialisable nested dict (numbers at full precision, tables
as lists of records); ``docs/results-schema.md`` documents it. Top-level keys:

- ``schema_version`` (str, :data:`SCHEMA_VERSION`), ``simulated`` (bool), ``protocol_version``,
  ``n_participants``, ``notes`` (the loader's stated exclusions), ``ci_method`` ("profile"/"wald").
- ``participants``: the profile (n, counts by sex, age and robot experience mean/SD/min/max).
- ``vad``: Part B, as :func:`run_vad`: ``summary`` (mean/SD per rating, factor, level),
  ``means`` (per participant and level), ``analyses`` keyed ``"{rating}~{factor}"`` (outliers,
  normality, anova, posthoc_run/posthoc_reason, posthoc).
- ``hypotheses``: ``H1``, ``H2`` (contrast by contrast), ``H3``.
- ``godspeed``: ``reliability`` (alpha per scale), ``medians`` (per participant, scale, group),
  ``half_points`` (the note on half-point medians), ``distribution`` (counts/percent of each
  median per group), ``models`` keyed scale then "group", "phase", "sex" (see
  :func:`analysis.ordinal.fit_report`).
- ``likert``: keyed item ("attention", "emotion") then factor ("v_cond", "a_cond"): an ordinal
  model report with naive and participant-clustered SEs; ``likert_distribution``: counts and
  percent of each response per item, factor and level.
- ``mixed_models``: the repeated-measures models beside the paper's (:mod:`analysis.mixed`):
  CLMMs, LMMs, the two-way RM ANOVA, the TOST equivalence test; H3's verdict rests on its CLMM.
- ``log``: the assumption/decision log, a list of ``{check, target, result, decision}``.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from tqdm import tqdm

from .aggregate import FACTORS, check_levels, participant_means, participant_profile, summary_table
from .anova import rm_anova_matrix
from .data import RATINGS, StudyData
from .godspeed import run_godspeed
from .hypotheses import h3, vad_hypotheses
from .likert import run_likert
from .equivalence import DEFAULT_BOUND
from .mixed import h3_mixed, run_mixed
from .normality import shapiro_columns
from .outliers import boxplot_flags
from .posthoc import paired_t_matrix, posthoc_decision

SCHEMA_VERSION = "2.0"
MIN_PARTICIPANTS = 3


def _wide_means(ratings: pd.DataFrame, factor: str) -> tuple[dict[str, pd.DataFrame], list[dict]]:
    """Per-participant means per level of ``factor``, as one wide frame per rating (complete
    cases only), and the participants dropped for a missing level. numpy bincounts rather than
    a pandas groupby: the power simulation calls this thousands of times."""
    check_levels(ratings, factor)
    levels = list(FACTORS[factor])
    pid_codes, pids = pd.factorize(ratings["participant"], sort=True)
    lvl_codes = pd.Index(levels).get_indexer(ratings[factor])    # check_levels: no -1
    cell = pid_codes * len(levels) + lvl_codes                    # (n_trials,) flat cell index
    size = len(pids) * len(levels)
    counts = np.bincount(cell, minlength=size).reshape(len(pids), len(levels))
    dropped, out = [], {}
    for dv in RATINGS:
        sums = np.bincount(cell, weights=ratings[dv].to_numpy(dtype=float), minlength=size)
        with np.errstate(invalid="ignore", divide="ignore"):
            means = sums.reshape(len(pids), len(levels)) / counts  # NaN where no trial
        complete = counts.min(axis=1) > 0
        for r in np.flatnonzero(~complete):
            missing = [lvl for lvl, c in zip(levels, counts[r]) if c == 0]
            dropped.append({"participant": str(pids[r]), "rating": dv, "factor": factor,
                            "reason": f"no {dv} rating in {factor} level(s) {missing}: the "
                                      "repeated-measures ANOVA needs complete cases"})
        out[dv] = pd.DataFrame(means[complete], index=pd.Index(pids[complete].astype(str), name="participant"),
                               columns=pd.Index(levels, name=factor))
    return out, dropped


def _analyse_pair(wide: pd.DataFrame, dv: str, factor: str, log: list[dict]) -> dict:
    target = f"{dv} ~ {factor}"
    levels = [str(c) for c in wide.columns]
    x = wide.to_numpy(dtype=float)
    ids = [str(i) for i in wide.index]
    if len(ids) < MIN_PARTICIPANTS:
        raise ValueError(f"{target}: {len(ids)} complete participant(s); the repeated-measures "
                         f"ANOVA needs at least {MIN_PARTICIPANTS}")
    outliers = []
    out, ext = boxplot_flags(x)                 # per column: complete cases have no NaN
    for i, j in zip(*np.nonzero(out)):
        outliers.append({"participant": ids[i], "level": levels[j], "value": float(x[i, j]),
                         "is_outlier": True, "is_extreme": bool(ext[i, j])})
    n_ext = sum(o["is_extreme"] for o in outliers)
    log.append({"check": "outliers (boxplot, rstatix::identify_outliers)", "target": target,
                "result": f"{len(outliers)} outlier(s), {n_ext} extreme",
                "decision": "proceed; extreme outliers reported, not removed (as the paper)"
                if n_ext else "proceed"})
    normality = shapiro_columns(x, levels)
    bad = [r["level"] for r in normality if r["normal"] is False]
    log.append({"check": "normality (Shapiro-Wilk per level)", "target": target,
                "result": "violated at " + ", ".join(f"{r['level']} (p = {r['p']:.4g})" for r in normality
                                                     if r["normal"] is False) if bad else "not violated",
                "decision": "ANOVA run (robust); no post hoc tests" if bad else "proceed"})
    anova = rm_anova_matrix(x)
    anova["levels"] = levels
    if anova["mauchly_p"] is not None:
        log.append({"check": "sphericity (Mauchly)", "target": target,
                    "result": f"W = {anova['W']:.4g}, p = {anova['mauchly_p']:.4g}",
                    "decision": f"Greenhouse-Geisser correction (epsilon = {anova['gg_epsilon']:.4g})"
                    if anova["sphericity_violated"] else "no correction"})
    run, reason = posthoc_decision(anova, normality)
    log.append({"check": "post hoc rule (significant ANOVA, normality not violated)", "target": target,
                "result": f"F({anova['df1_used']:.4g}, {anova['df2_used']:.4g}) = {anova['F']:.4g}, "
                          f"p = {anova['p_used']:.4g}", "decision": reason})
    return {"rating": dv, "factor": factor, "levels": levels, "participants": ids,
            "outliers": outliers, "normality": normality, "anova": anova,
            "posthoc_run": run, "posthoc_reason": reason,
            "posthoc": paired_t_matrix(x, levels) if run else []}


def run_vad(ratings: pd.DataFrame) -> dict:
    """Part B: for each of the six rating x factor pairs, outliers, Shapiro-Wilk, Mauchly, the
    repeated-measures ANOVA (GG when needed) and the rule-based post hoc tests; then H1 and H2.

    Returns ``{"analyses": {"valence~v_cond": {...}, ...}, "hypotheses": {"H1", "H2"},
    "dropped": [...], "log": [...]}``. This is the power engine's fast path (no summary tables).
    """
    missing = [c for c in ("participant", *FACTORS, *RATINGS) if c not in ratings.columns]
    if missing:
        raise ValueError(f"ratings: missing column(s) {missing}")
    for dv in RATINGS:
        values = pd.to_numeric(ratings[dv], errors="coerce")
        bad = values.isna() | (values < 0) | (values > 1)
        if bad.any():
            # a NaN would silently drop out of a mean: refuse it
            raise ValueError(f"ratings: column {dv!r} must be a number in [0, 1]; got "
                             f"{ratings.loc[bad, dv].head(3).tolist()} at row(s) {list(ratings.index[bad][:5])}")
    ratings = ratings.assign(participant=ratings["participant"].astype(str))
    log: list[dict] = []
    analyses, dropped = {}, []
    for factor in FACTORS:
        wides, gone = _wide_means(ratings, factor)
        dropped += gone
        for dv in RATINGS:
            analyses[f"{dv}~{factor}"] = _analyse_pair(wides[dv], dv, factor, log)
    for d in dropped:
        log.append({"check": "complete cases", "target": f"{d['rating']} ~ {d['factor']}",
                    "result": f"participant {d['participant']} dropped", "decision": d["reason"]})
    return {"analyses": analyses, "hypotheses": vad_hypotheses(analyses), "dropped": dropped,
            "log": log}


def run_analysis(data: StudyData, *, ci: str = "profile", nagq: int = 1,
                 equivalence_bound: float = DEFAULT_BOUND, progress: bool = False) -> dict:
    """Every statistic of the paper's analysis on ``data`` (see the module docstring for the
    keys). ``ci`` chooses the ordinal models' 95 % intervals: ``"profile"`` (likelihood, as
    ``confint(clm)``) or ``"wald"``; ``nagq`` the mixed ordinal models' quadrature nodes (1 =
    Laplace, R's default); ``equivalence_bound`` H3's TOST bound in scale points;
    ``progress`` shows a bar over the mixed models."""
    if ci not in ("profile", "wald"):
        raise ValueError(f"ci must be 'profile' or 'wald', got {ci!r}")
    if isinstance(nagq, bool) or not isinstance(nagq, (int, np.integer)) or nagq < 1:
        raise ValueError(f"nAGQ must be a positive integer (1 = Laplace), got {nagq!r}")
    if not (isinstance(equivalence_bound, (int, float)) and equivalence_bound > 0):
        raise ValueError(f"equivalence bound must be a positive number of scale points, got {equivalence_bound!r}")
    ratings = data.ratings
    for name, frame in (("participants", data.participants), ("ratings", ratings),
                        ("godspeed", data.godspeed)):
        if "protocol_version" in frame.columns and frame["protocol_version"].nunique() > 1:
            raise ValueError(f"{name}: rows from several protocol versions "
                             f"{sorted(frame['protocol_version'].astype(str).unique())}; analyse one at a time")
    n = ratings["participant"].nunique() if "participant" in ratings else 0
    if n < MIN_PARTICIPANTS:
        raise ValueError(f"ratings: {n} participant(s); the analysis needs at least {MIN_PARTICIPANTS}")
    vad = run_vad(ratings)
    means = []
    for factor in FACTORS:
        m = participant_means(ratings, factor)
        m = m.rename(columns={factor: "level"}).assign(factor=factor, level=lambda d: d["level"].astype(str))
        means += m.to_dict("records")
    godspeed = run_godspeed(data.godspeed, data.participants, ci=ci)
    likert = run_likert(ratings, ci=ci)
    with tqdm(total=10, desc="mixed models", disable=not progress, leave=False) as bar:
        def step(label: str) -> None:
            bar.set_postfix_str(label)
            bar.update(1)
        mixed = run_mixed(ratings, pd.DataFrame(godspeed["medians"]), data.participants, nagq=nagq,
                          equivalence_bound=equivalence_bound, progress=step)
    log = list(vad["log"]) + godspeed.pop("log") + likert["log"] + mixed.pop("log")
    hypotheses = dict(vad["hypotheses"])
    hypotheses["H3"] = h3_mixed(mixed, godspeed["models"])
    hypotheses["H3"]["naive_only"] = h3(godspeed["models"])
    log.append({"check": "H3 basis", "target": "H3",
                "result": f"mixed model: {hypotheses['H3']['verdict']}; naive ordinal logit (the paper's): "
                          f"{hypotheses['H3']['naive_only']['verdict']}; equivalence (TOST, "
                          f"±{equivalence_bound:g}): {mixed['equivalence']['verdict']}",
                "decision": "the verdict uses the cumulative link mixed model: " + hypotheses["H3"]["why"]})
    log.append({"check": "hypotheses", "target": "H1, H2, H3",
                "result": "; ".join(f"{k}: {v['verdict']}" for k, v in hypotheses.items()),
                "decision": "stated in the report contrast by contrast"})
    result = {
        "schema_version": SCHEMA_VERSION,
        "simulated": bool(data.simulated),
        "protocol_version": data.protocol_version,
        "n_participants": int(n),
        "notes": list(data.notes),
        "ci_method": ci,
        "participants": participant_profile(data.participants),
        "vad": {"summary": summary_table(ratings), "means": means, "analyses": vad["analyses"],
                "dropped": vad["dropped"]},
        "hypotheses": hypotheses,
        "godspeed": godspeed,
        "likert": likert["models"],
        "likert_distribution": likert["distribution"],
        "mixed_models": mixed,
        "log": log,
    }
    return _jsonable(result)


def _jsonable(obj):
    """Plain Python types throughout (numpy scalars to float/int/bool, NaN/inf to None)."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj
