"""The repeated-measures models of issue 15, beside the paper's procedure.

Each participant gives 18 trials and 4 Godspeed medians; the paper's models treat them as
independent. Here:

- cumulative link mixed models with a participant random intercept (:mod:`analysis.clmm`) for
  the Likert items at trial level (``v_cond + a_cond``) and the Godspeed medians (``group``);
- linear mixed models for the three sliders at trial level, by-participant random slopes for
  v_cond and a_cond (reduced by the fallback rule of :mod:`analysis.lmm_fallback`) and a crossed
  animation intercept, REML, Satterthwaite df (:mod:`analysis.lmm`);
- the two-way (v_cond x a_cond) repeated-measures ANOVA on participant cell means
  (:mod:`analysis.anova2`);
- H3 from the Godspeed CLMM, with the naive and participant-clustered ordinal-logit results
  beside it, and a TOST equivalence test (:mod:`analysis.equivalence`).

``run_mixed`` returns the ``mixed_models`` block of ``results.json`` (docs/results-schema.md)
and the log entries; ``h3_mixed`` the H3 record.
"""
from __future__ import annotations

import pandas as pd
from scipy import stats

from .anova2 import rm_anova2
from .clmm import clmm_report
from .data import A_LEVELS, GROUPS, LIKERT_ITEMS, RATINGS, SCALES, V_LEVELS
from .equivalence import DEFAULT_BOUND, h3_equivalence
from .godspeed import SEXES
from .godspeed_items import item_models, laplace_why
from .hypotheses import H3_PAIRS, contrast_label, h3_verdict
from .lmm_fallback import lmm_by_rule
from .tables import apa_p

ALPHA = 0.05
MIN_CLUSTERS = 20   # below this, random-effect variances (and clustered SEs) are poorly estimated
LEVELS = {"v_cond": list(V_LEVELS), "a_cond": list(A_LEVELS)}
# The Godspeed CLMMs default to adaptive Gauss-Hermite quadrature: with four medians per
# participant and a random-intercept SD of 2-4 logits, the Laplace approximation's logLik is
# 0.2-0.4 below the integral (issue 22); 10 nodes come within 1e-3 of it.
GODSPEED_NAGQ = 10
GODSPEED_NAGQ_WHY = ("four medians per participant and a participant SD of several logits make the "
                     "Laplace approximation of the likelihood poor (its logLik 0.2-0.4 below the "
                     "integral); 10 adaptive Gauss-Hermite nodes come within 1e-3 of it")


def _fit_log(log: list, check: str, target: str, rep: dict) -> None:
    if rep.get("error"):
        log.append({"check": check, "target": target, "result": rep["error"], "decision": "model not reported"})
    elif rep.get("warning"):
        log.append({"check": check, "target": target, "result": rep["warning"],
                    "decision": "reported with this warning"})


def run_mixed(ratings: pd.DataFrame, medians: pd.DataFrame, participants: pd.DataFrame | None = None, *,
              nagq: int = 1, godspeed_nagq: int = GODSPEED_NAGQ, equivalence_bound: float = DEFAULT_BOUND,
              godspeed: pd.DataFrame | None = None, progress=None) -> dict:
    """The ``mixed_models`` block: ``{"settings", "clmm": {"likert", "godspeed"}, "lmm",
    "anova2", "equivalence", "log"}``. ``ratings`` one row per trial (participant, animation,
    v_cond, a_cond, the sliders and Likert items), ``medians`` one row per participant, scale
    and group (:func:`analysis.godspeed.medians`); with ``participants`` (participant, sex) also
    the between-subject sex effect, ``median ~ sex + (1 | participant)``, per scale
    (``clmm.godspeed_sex``); with ``godspeed`` (the item answers, godspeed.csv) also the item-level
    ``score ~ group + (1 | participant) + (1 | item)`` per scale (``clmm.godspeed_items``,
    :mod:`analysis.godspeed_items`). The Likert CLMMs have crossed participant and animation
    intercepts (Laplace, as clmm: ``nagq`` then applies only without an animation column);
    ``godspeed_nagq``: quadrature nodes of the Godspeed median models (default 10, see
    ``GODSPEED_NAGQ``). ``progress`` (optional) is called with a label before each model."""
    step = progress or (lambda label: None)
    log: list[dict] = []
    ratings = ratings.assign(participant=ratings["participant"].astype(str))
    n_part = ratings["participant"].nunique()
    if n_part < MIN_CLUSTERS:
        log.append({"check": "number of clusters", "target": "mixed models",
                    "result": f"{n_part} participants (fewer than {MIN_CLUSTERS})",
                    "decision": "WARNING: random-effect variances and clustered SEs rest on few "
                                "clusters; read the mixed models with care"})
    groups = ["participant", "animation"]
    if "animation" not in ratings.columns:
        groups = ["participant"]
        log.append({"check": "random effects", "target": "linear and cumulative link mixed models",
                    "result": "the ratings have no animation column",
                    "decision": "participant random intercept only (no crossed animation intercept)"})
    elif nagq > 1:
        log.append({"check": "quadrature (nAGQ)", "target": "Likert CLMMs",
                    "result": f"nAGQ = {nagq} asked; the models have crossed participant and animation intercepts",
                    "decision": "Laplace approximation (ordinal::clmm allows nAGQ > 1 only for one grouping factor)"})
    clmm_likert = {}
    for item in LIKERT_ITEMS:
        step(f"CLMM {item}")
        rep = clmm_report(ratings, item, ["v_cond", "a_cond"], groups, levels=LEVELS,
                          response_levels=[1, 2, 3, 4, 5], nagq=nagq if len(groups) == 1 else 1)
        clmm_likert[item] = rep
        _fit_log(log, "mixed ordinal model fit (clmm)", rep["formula"], rep)
    clmm_godspeed = {}
    for scale in SCALES:
        step(f"CLMM {scale}")
        rows = medians[medians["scale"] == scale]
        rep = clmm_report(rows, "median", ["group"], "participant", levels={"group": list(GROUPS)},
                          response_levels=sorted(rows["median"].unique()), nagq=godspeed_nagq)
        clmm_godspeed[scale] = rep
        _fit_log(log, "mixed ordinal model fit (clmm)", f"{scale}: {rep['formula']}", rep)
    clmm_items, items_log = item_models(godspeed, step) if godspeed is not None else ({}, [])
    log += items_log
    clmm_sex = {}
    if participants is not None:
        sex = medians.merge(participants[["participant", "sex"]].astype({"participant": str}),
                            on="participant", how="inner")
        for scale in SCALES:
            step(f"CLMM {scale} ~ sex")
            rows = sex[sex["scale"] == scale]
            levels = [s for s in SEXES if (rows["sex"] == s).any()]
            rep = clmm_report(rows, "median", ["sex"], "participant", levels={"sex": levels},
                              response_levels=sorted(rows["median"].unique()), nagq=godspeed_nagq)
            clmm_sex[scale] = rep
            _fit_log(log, "mixed ordinal model fit (clmm)", f"{scale}: {rep['formula']}", rep)
    lmm, anova2 = {}, {}
    for dv in RATINGS:
        step(f"LMM {dv}")
        rep = lmm_by_rule(ratings, dv, levels=LEVELS, groups=groups, interaction=("v_cond", "a_cond"))
        lmm[dv] = rep
        for s in rep["random_effects"]["path"]:
            log.append({"check": "random slopes (fallback rule)", "target": s["formula"],
                        "result": s.get("error") or ("zero variance: " + ", ".join(s["zero_variance"])
                                                     if s["zero_variance"] else "no variance at 0"),
                        "decision": s.get("decision", "")})
        _fit_log(log, "linear mixed model fit (lmer, REML)", rep["formula"], rep)
        res = rm_anova2(ratings, dv, levels_a=LEVELS["v_cond"], levels_b=LEVELS["a_cond"])
        anova2[dv] = res
        for d in res["dropped"]:
            log.append({"check": "complete cases", "target": f"{dv} ~ v_cond * a_cond (two-way RM ANOVA)",
                        "result": f"participant {d['participant']} dropped", "decision": d["reason"]})
        if res.get("error"):
            log.append({"check": "two-way RM ANOVA", "target": f"{dv} ~ v_cond * a_cond",
                        "result": res["error"], "decision": "not reported"})
            continue
        for e in res["effects"]:
            if e["mauchly_p"] is not None:
                log.append({"check": "two-way RM ANOVA: sphericity (Mauchly)", "target": f"{dv}: {e['effect']}",
                            "result": f"W = {e['mauchly_W']:.4g}, {apa_p(e['mauchly_p'])}",
                            "decision": f"Greenhouse-Geisser correction (epsilon = {e['gg_epsilon']:.4g})"
                            if e["correction"] == "GG" else "no correction"})
    step("equivalence (TOST)")
    equivalence = h3_equivalence(medians, bound=equivalence_bound)
    for d in equivalence["dropped"]:
        log.append({"check": "complete pairs", "target": f"TOST {d['scale']} {d['phase']}",
                    "result": f"participant {d['participant']} dropped", "decision": d["reason"]})
    return {"settings": {"nagq": int(nagq), "godspeed_nagq": int(godspeed_nagq),
                         "godspeed_nagq_why": GODSPEED_NAGQ_WHY if godspeed_nagq > 1 else None,
                         "likert_method": "Laplace" if len(groups) == 2 or nagq == 1 else f"AGQ-{nagq}",
                         "godspeed_items_method": "Laplace", "godspeed_items_why": laplace_why(),
                         "equivalence_bound": float(equivalence_bound),
                         "lmm_df": "Satterthwaite", "n_participants": int(n_part)},
            "clmm": {"likert": clmm_likert, "godspeed": clmm_godspeed, "godspeed_sex": clmm_sex,
                     "godspeed_items": clmm_items},
            "lmm": lmm, "anova2": anova2,
            "equivalence": equivalence, "log": log}


def _pairs(contrasts: list[dict]) -> dict:
    return {frozenset((c["level1"], c["level2"])): c for c in contrasts}


H3_ITEMS = "item-level CLMM, score ~ group + (1 | participant) + (1 | item), Laplace"
H3_MEDIANS = "median CLMM, median ~ group + (1 | participant)"


def _h3_model(mixed: dict, scale: str) -> tuple[dict, str, str | None]:
    """The CLMM H3 uses for ``scale``: the item-level model where it was fitted, else the median
    model; ``(report, which, why the item model was not used)``."""
    items = mixed["clmm"].get("godspeed_items", {}).get(scale)
    if items and not items.get("error"):
        return items, H3_ITEMS, None
    why = items["error"] if items else None
    return mixed["clmm"]["godspeed"].get(scale, {}), H3_MEDIANS, why


def h3_mixed(mixed: dict, godspeed_models: dict) -> dict:
    """H3 from the Godspeed CLMMs (Tukey-adjusted designed - generated contrasts within each
    phase), with the paper's naive ordinal logit and its participant-clustered SEs beside each
    contrast, labelled, and the TOST equivalence result. The verdict uses the mixed model: per
    scale the item-level CLMM where it was fitted, else the median CLMM (``models`` says which)."""
    checks, models = [], {}
    for scale in SCALES:
        mm, which, fallback = _h3_model(mixed, scale)
        models[scale] = {"model": which, "item_model_not_used": fallback}
        naive = (godspeed_models.get(scale) or {}).get("group") or {}
        mixed_c = _pairs(mm.get("emmeans", {}).get("group", {}).get("contrasts", [])) if not mm.get("error") else {}
        naive_c = _pairs(naive.get("contrasts", [])) if not naive.get("error") else {}
        clus_c = _pairs(naive.get("clustered", {}).get("contrasts", [])) if not naive.get("error") else {}
        for pair in H3_PAIRS:
            key = frozenset(pair)
            rec = {"scale": scale, "model": which}
            m = mixed_c.get(key)
            if m is None:
                rec.update(contrast=contrast_label(pair), verdict="not tested",
                           reason=mm.get("error") or f"the mixed group model has no {contrast_label(pair)} contrast")
            else:
                rec.update(contrast=m["contrast"], estimate=m["estimate"], se=m["se"], z=m["z"],
                           p_adj=m["p_adj"], p_unadjusted=float(2 * stats.norm.sf(abs(m["z"]))),
                           verdict="difference detected" if m["p_adj"] < ALPHA else "no difference detected")
            for label, src in (("naive", naive_c), ("clustered", clus_c)):
                c = src.get(key)
                rec[label] = None if c is None else {"estimate": c["estimate"], "se": c["se"], "z": c["z"],
                                                     "p_adj": c["p_adj"],
                                                     "verdict": "difference detected" if c["p_adj"] < ALPHA
                                                     else "no difference detected"}
            checks.append(rec)
    verdict = h3_verdict(checks)
    detail = "; ".join(
        f"{c['scale']} {c['contrast']}: {c['verdict']}"
        + (f" (mixed z = {c['z']:.3f}, Tukey-adjusted {apa_p(c['p_adj'])}" if c.get("z") is not None else f" ({c['reason']}")
        + "".join(f"; {lab} z = {c[lab]['z']:.3f}, {apa_p(c[lab]['p_adj'])}" for lab in ("naive", "clustered")
                  if c.get(lab)) + ")"
        for c in checks)
    eq = mixed["equivalence"]
    used = sorted({m["model"] for m in models.values()})
    statement = (f"H3 {verdict} (cumulative link mixed model{'s' if len(used) > 1 else ''}: "
                 + "; ".join(f"{m} for {', '.join(sc for sc in SCALES if models[sc]['model'] == m)}" for m in used)
                 + f"): {detail}. A non-significant contrast does not show equivalence; the equivalence "
                   "test does: " + eq["statement"])
    return {"basis": "clmm", "models": models, "contrasts": checks, "verdict": verdict, "statement": statement,
            "equivalence": {"bound": eq["bound"], "verdict": eq["verdict"]},
            "why": "the mixed model accounts for a participant's Godspeed answers being correlated "
                   "(a participant random intercept), which the naive model ignores and the "
                   "clustered SEs only patch (and poorly with few clusters); the item-level model "
                   "also keeps every answer on the scale's own five levels (the medians of "
                   "animacy's six items fall on half points, nine levels for four answers per "
                   "participant) and lets the items differ (an item random intercept); where it "
                   "cannot be fitted the median model stands in"}
