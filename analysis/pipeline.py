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
- 2.0: ``counts`` (who has which data), ``settings``, ``posthoc_comparisons`` (every pair of
  levels, flagged by its omnibus test); a model that cannot be estimated keeps its place with
  ``{"estimable": False, "reason": ...}``.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from generator.progress import progress_bar

from .aggregate import FACTORS, check_levels, participant_means, participant_profile, summary_table
from .anova import not_estimable, rm_anova_matrix
from .data import RATINGS, StudyData
from .effect_sizes import DEFAULT_DRAWS, ges_bootstrap_ci
from .godspeed import run_godspeed
from .hypotheses import h3, lmm_hypothesis, vad_hypotheses
from .likert import run_likert
from .equivalence import DEFAULT_BOUND
from .mixed import GODSPEED_NAGQ, h3_mixed, run_mixed
from .normality import shapiro_columns
from .outliers import boxplot_flags
from .posthoc import paired_t_matrix, posthoc_decision
from .tables import apa_p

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
        out[dv].attrs["empty_levels"] = [lvl for lvl, c in zip(levels, counts.sum(axis=0)) if c == 0]
    return out, dropped


def _anova_text(anova: dict) -> str:
    if not anova["estimable"]:
        return anova["error"]
    return (f"F({anova['df1_used']:.4g}, {anova['df2_used']:.4g}) = {anova['F']:.4g}, "
            f"{apa_p(anova['p_used'])}")


def _analyse_pair(wide: pd.DataFrame, dv: str, factor: str, log: list[dict], *,
                  effect_sizes: bool = False, boot_draws: int = DEFAULT_DRAWS, seed: int = 0) -> dict:
    target = f"{dv} ~ {factor}"
    levels = [str(c) for c in wide.columns]
    x = wide.to_numpy(dtype=float)
    ids = [str(i) for i in wide.index]
    if len(ids) < MIN_PARTICIPANTS:
        # e.g. a condition nobody saw: this analysis is not estimable, the rest goes on
        empty = wide.attrs.get("empty_levels", [])
        detail = (f"no participant has a {dv} rating in {factor} level(s) {empty}" if empty
                  else f"{len(ids)} complete participant(s), fewer than {MIN_PARTICIPANTS}")
        anova = not_estimable(len(ids), len(levels), "too few complete participants", detail)
        anova["levels"] = levels
        reason = f"no post hoc tests: the ANOVA is {anova['error']}"
        log.append({"check": "repeated-measures ANOVA", "target": target, "result": anova["error"],
                    "decision": "not estimable: outliers, normality, ANOVA, post hoc tests and effect "
                                "sizes not reported; the rest of the analysis goes on"})
        return {"rating": dv, "factor": factor, "levels": levels, "participants": ids, "n": len(ids),
                "outliers": [], "normality": [], "anova": anova, "posthoc_run": False,
                "posthoc_reason": reason, "posthoc": [], "pairwise": []}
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
                "result": "violated at " + ", ".join(f"{r['level']} ({apa_p(r['p'])})" for r in normality
                                                     if r["normal"] is False) if bad else "not violated",
                "decision": "ANOVA run (robust); no post hoc tests" if bad else "proceed"})
    anova = rm_anova_matrix(x)
    anova["levels"] = levels
    if not anova["estimable"]:
        log.append({"check": "repeated-measures ANOVA", "target": target, "result": anova["error"],
                    "decision": "not estimable: ANOVA, post hoc tests and effect sizes not reported; "
                                "the rest of the analysis goes on"})
    elif anova.get("mauchly_estimable") is False:
        log.append({"check": "sphericity (Mauchly)", "target": target,
                    "result": f"not estimable: {anova['mauchly_reason']} (Mauchly's W = 0)",
                    "decision": f"Greenhouse-Geisser correction (epsilon = {anova['gg_epsilon']:.4g}), "
                                "as for the most extreme violation"})
    elif anova["mauchly_p"] is not None:
        log.append({"check": "sphericity (Mauchly)", "target": target,
                    "result": f"W = {anova['W']:.4g}, {apa_p(anova['mauchly_p'])}",
                    "decision": f"Greenhouse-Geisser correction (epsilon = {anova['gg_epsilon']:.4g})"
                    if anova["sphericity_violated"] else "no correction"})
    if anova["estimable"] and effect_sizes:
        # one seed per analysis, derived from the study seed: reproducible, not shared draws
        key = list(RATINGS).index(dv) * len(FACTORS) + list(FACTORS).index(factor)
        anova["ges_ci"] = ges_bootstrap_ci(x, draws=boot_draws, seed=[seed, key])
    run, reason = posthoc_decision(anova, normality)
    log.append({"check": "post hoc rule (significant ANOVA, normality not violated)", "target": target,
                "result": _anova_text(anova), "decision": reason})
    # every pair is tested (results.json lists them all, flagged by the omnibus test); the
    # report shows them only where the paper's rule ran them. The power engine (no effect
    # sizes) only needs the pairs the rule runs.
    every = paired_t_matrix(x, levels, with_dz=effect_sizes) \
        if anova["estimable"] and (run or effect_sizes) else []
    return {"rating": dv, "factor": factor, "levels": levels, "participants": ids, "n": len(ids),
            "outliers": outliers, "normality": normality, "anova": anova,
            "posthoc_run": run, "posthoc_reason": reason,
            "posthoc": every if run else [], "pairwise": every}


def run_vad(ratings: pd.DataFrame, *, effect_sizes: bool = False, boot_draws: int = DEFAULT_DRAWS,
            seed: int = 0) -> dict:
    """Part B: for each of the six rating x factor pairs, outliers, Shapiro-Wilk, Mauchly, the
    repeated-measures ANOVA (GG when needed) and the rule-based post hoc tests; then H1 and H2.

    Returns ``{"analyses": {"valence~v_cond": {...}, ...}, "hypotheses": {"H1", "H2"},
    "dropped": [...], "log": [...]}``. This is the power engine's fast path (no summary tables);
    ``effect_sizes`` adds the d_z intervals and the bootstrap interval of eta squared
    (``boot_draws`` resamples, ``seed``).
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
            analyses[f"{dv}~{factor}"] = _analyse_pair(wides[dv], dv, factor, log, effect_sizes=effect_sizes,
                                                       boot_draws=boot_draws, seed=seed)
    for d in dropped:
        log.append({"check": "complete cases", "target": f"{d['rating']} ~ {d['factor']}",
                    "result": f"participant {d['participant']} dropped", "decision": d["reason"]})
    return {"analyses": analyses, "hypotheses": vad_hypotheses(analyses), "dropped": dropped,
            "log": log}


def completeness(data: StudyData) -> tuple[dict, list[dict]]:
    """Who has which data: the counts each analysis rests on, and a log entry naming every
    participant with missing trials, no Part B ratings, or a missing Godspeed questionnaire
    (which analyses leave them out, and why)."""
    listed = [str(p) for p in data.participants["participant"]]
    ratings, godspeed = data.ratings, data.godspeed
    trials = ratings.groupby(ratings["participant"].astype(str)).size()
    expected = int(trials.max()) if len(trials) else 0
    log = []
    for pid in listed:
        if pid not in trials.index:
            log.append({"check": "complete data (Part B)", "target": f"participant {pid}",
                        "result": "no Part B ratings",
                        "decision": "dropped from every Part B analysis (valence, arousal, dominance "
                                    "ANOVAs, Attention, Emotion); kept in the demographics and Godspeed"})
        elif trials[pid] < expected:
            log.append({"check": "complete data (Part B)", "target": f"participant {pid}",
                        "result": f"{trials[pid]} of {expected} trials",
                        "decision": "analysed on the trials answered (each level's mean over its "
                                    "trials; a level with none drops the participant from that ANOVA)"})
    groups = godspeed.assign(participant=godspeed["participant"].astype(str),
                             group=godspeed["set"].astype(str) + "_" + godspeed["part"].map({"A": "pre", "C": "post"}))
    have = groups.groupby("participant")["group"].agg(set) if len(groups) else pd.Series(dtype=object)
    from .data import GROUPS
    n_questionnaires = 0
    for pid in listed:
        got = have.get(pid, set())
        n_questionnaires += len(got)
        missing = [g for g in GROUPS if g not in got]
        if missing:
            parts = sorted({"Part A" if g.endswith("_pre") else "Part C" for g in missing})
            log.append({"check": "complete data (Godspeed)", "target": f"participant {pid}",
                        "result": f"no Godspeed answers for {', '.join(missing)} ({', '.join(parts)})",
                        "decision": "left out of the Godspeed reliability, medians and models for "
                                    "those groups; kept for the others"})
    counts = {"participants": len(listed), "part_b": int(len(trials)),
              "godspeed": int(have.size), "godspeed_questionnaires": n_questionnaires,
              "godspeed_questionnaires_expected": len(listed) * 4, "trials_expected": expected}
    return counts, log


def posthoc_listing(vad: dict, godspeed: dict | None, likert: dict | None) -> list[dict]:
    """Every pairwise post hoc comparison of the analysis, each flagged by whether its omnibus
    test (the ANOVA, or the ordinal model's likelihood-ratio test against the thresholds-only
    model) was significant and whether the paper's procedure reports it."""
    out = []
    for key, a in vad["analyses"].items():
        an = a["anova"]
        for t in a["pairwise"]:
            out.append({"family": "vad", "analysis": key, "omnibus": "repeated-measures ANOVA",
                        "omnibus_estimable": an["estimable"], "omnibus_p": an["p_used"],
                        "omnibus_significant": an["significant"], "reported": a["posthoc_run"],
                        "group1": t["group1"], "group2": t["group2"], "estimate": t["estimate"],
                        "statistic": "t", "value": t["t"], "df": t["df"], "p": t["p"],
                        "p_adj": t["p_adj"], "adjust": "bonferroni", "d_z": t.get("d_z")})
    models = [(f"{scale}: {m['formula']}", "godspeed", m) for scale, ms in (godspeed or {}).items()
              for m in ms.values()]
    models += [(m["formula"], "likert", m) for ms in (likert or {}).values() for m in ms.values()]
    for key, family, m in models:
        if not m.get("estimable", True):
            continue
        om = m["omnibus"]
        for c in m["contrasts"]:
            out.append({"family": family, "analysis": key, "omnibus": "likelihood-ratio test vs y ~ 1",
                        "omnibus_estimable": True, "omnibus_p": om["p"],
                        "omnibus_significant": om["significant"], "reported": True,
                        "group1": c["level1"], "group2": c["level2"], "estimate": c["estimate"],
                        "statistic": "z", "value": c["z"], "df": None,
                        "p": float(2 * stats.norm.sf(abs(c["z"]))), "p_adj": c["p_adj"],
                        "adjust": "tukey", "d_z": None})
    return out


def run_analysis(data: StudyData, *, ci: str = "profile", nagq: int = 1, godspeed_nagq: int = GODSPEED_NAGQ,
                 equivalence_bound: float = DEFAULT_BOUND, progress: bool = False,
                 boot_draws: int = DEFAULT_DRAWS, seed: int = 0, authors_coding: bool = False) -> dict:
    """Every statistic of the paper's analysis on ``data`` (see the module docstring for the
    keys). ``ci`` chooses the ordinal models' 95 % intervals: ``"profile"`` (likelihood, as
    ``confint(clm)``) or ``"wald"``; ``nagq`` the Likert mixed ordinal models' quadrature nodes
    (1 = Laplace, R's default), ``godspeed_nagq`` the Godspeed ones' (default 10);
    ``equivalence_bound`` H3's TOST bound in scale points; ``progress``
    shows a bar over the mixed models; ``boot_draws`` and ``seed`` set the bootstrap of the eta
    squared intervals; ``authors_coding`` fits the ordinal models as the authors' R scripts do
    (polynomial contrasts for v_cond/a_cond, half-point medians recoded to ranks), to compare
    with the paper's tables (docs/analysis-vs-authors.md)."""
    if ci not in ("profile", "wald"):
        raise ValueError(f"ci must be 'profile' or 'wald', got {ci!r}")
    for q in (nagq, godspeed_nagq):
        if isinstance(q, bool) or not isinstance(q, (int, np.integer)) or q < 1:
            raise ValueError(f"nAGQ must be a positive integer (1 = Laplace), got {q!r}")
    if not (isinstance(equivalence_bound, (int, float)) and equivalence_bound > 0):
        raise ValueError(f"equivalence bound must be a positive number of scale points, got {equivalence_bound!r}")
    if int(boot_draws) < 1:
        raise ValueError(f"boot_draws must be at least 1, got {boot_draws}")
    ratings = data.ratings
    for name, frame in (("participants", data.participants), ("ratings", ratings),
                        ("godspeed", data.godspeed)):
        if "protocol_version" in frame.columns and frame["protocol_version"].nunique() > 1:
            raise ValueError(f"{name}: rows from several protocol versions "
                             f"{sorted(frame['protocol_version'].astype(str).unique())}; analyse one at a time")
    n = ratings["participant"].nunique() if "participant" in ratings else 0
    if n < MIN_PARTICIPANTS:
        raise ValueError(f"ratings: {n} participant(s); the analysis needs at least {MIN_PARTICIPANTS}")
    counts, completeness_log = completeness(data)
    vad = run_vad(ratings, effect_sizes=True, boot_draws=int(boot_draws), seed=int(seed))
    means = []
    for factor in FACTORS:
        m = participant_means(ratings, factor)
        m = m.rename(columns={factor: "level"}).assign(factor=factor, level=lambda d: d["level"].astype(str))
        means += m.to_dict("records")
    godspeed = run_godspeed(data.godspeed, data.participants, ci=ci, authors_coding=authors_coding)
    likert = run_likert(ratings, ci=ci, authors_coding=authors_coding)
    with progress_bar(total=12, desc="mixed models", disable=not progress, leave=False) as bar:
        def step(label: str) -> None:
            bar.set_postfix_str(label)
            bar.update(1)
        mixed = run_mixed(ratings, pd.DataFrame(godspeed["medians"]), data.participants, nagq=nagq,
                          godspeed_nagq=godspeed_nagq, godspeed=data.godspeed,
                          equivalence_bound=equivalence_bound, progress=step)
    log = completeness_log + list(vad["log"]) + godspeed.pop("log") + likert["log"] + mixed.pop("log")
    hypotheses = dict(vad["hypotheses"])
    for name, dv in (("H1", "valence"), ("H2", "arousal")):
        hypotheses[name]["lmm"] = lmm_hypothesis(name, mixed["lmm"][dv])
    hypotheses["H3"] = h3_mixed(mixed, godspeed["models"])
    hypotheses["H3"]["naive_only"] = h3(godspeed["models"])
    log.append({"check": "H3 basis", "target": "H3",
                "result": f"mixed model: {hypotheses['H3']['verdict']}; naive ordinal logit (the paper's): "
                          f"{hypotheses['H3']['naive_only']['verdict']}; equivalence (TOST, "
                          f"±{equivalence_bound:g}): {mixed['equivalence']['verdict']}",
                "decision": "the verdict uses the cumulative link mixed model: " + hypotheses["H3"]["why"]})
    log.append({"check": "hypotheses", "target": "H1, H2, H3",
                "result": "; ".join(f"{k}: {v['verdict']}" + (f" (linear mixed model: {v['lmm']['verdict']})"
                                                               if "lmm" in v else "") for k, v in hypotheses.items()),
                "decision": "stated in the report contrast by contrast"})
    result = {
        "schema_version": SCHEMA_VERSION,
        "simulated": bool(data.simulated),
        "protocol_version": data.protocol_version,
        "n_participants": counts["participants"],
        "counts": counts,
        "notes": list(data.notes),
        "ci_method": ci,
        "settings": {"ci": ci, "boot_draws": int(boot_draws), "seed": int(seed),
                     "authors_coding": bool(authors_coding), "nagq": int(nagq),
                     "godspeed_nagq": int(godspeed_nagq),
                     "equivalence_bound": float(equivalence_bound)},
        "participants": participant_profile(data.participants),
        "vad": {"summary": summary_table(ratings), "means": means, "analyses": vad["analyses"],
                "dropped": vad["dropped"]},
        "hypotheses": hypotheses,
        "godspeed": godspeed,
        "likert": likert["models"],
        "likert_distribution": likert["distribution"],
        "mixed_models": mixed,
        "posthoc_comparisons": posthoc_listing(vad, godspeed["models"], likert["models"]),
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
