"""H1, H2 and H3 of the paper, stated with what the data says, contrast by contrast.

H1: valence ratings negative < neutral, negative < positive, neutral < positive (v_cond).
H2: arousal ratings low < medium, low < high, medium < high (a_cond).
H3: anthropomorphism and animacy do not differ between designed and generated animations, in the
pretest (Part A) or the posttest (Part C).
"""
from __future__ import annotations

from scipy import stats

from .tables import apa_p


def _num(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.2f}"

ALPHA = 0.05
H1 = ("valence", "v_cond", (("negative", "neutral"), ("negative", "positive"), ("neutral", "positive")))
H2 = ("arousal", "a_cond", (("low", "medium"), ("low", "high"), ("medium", "high")))
H3_PAIRS = ({"designed_pre", "generated_pre"}, {"designed_post", "generated_post"})


def contrast_verdicts(analysis: dict, contrasts: tuple[tuple[str, str], ...]) -> list[dict]:
    """For each predicted ``lower < higher`` contrast: ``supported`` (Bonferroni p < .05 in the
    predicted direction), ``contradicted`` (significant the other way), ``unresolved`` (not
    significant after adjustment) or ``not tested`` (post hoc skipped, with the reason)."""
    by_pair = {(r["group1"], r["group2"]): r for r in analysis.get("posthoc") or []}
    out = []
    for lower, higher in contrasts:
        rec = {"lower": lower, "higher": higher}
        test = by_pair.get((lower, higher))
        if not analysis.get("posthoc_run") or test is None:
            rec.update(verdict="not tested", reason=analysis.get("posthoc_reason", "no post hoc test"),
                       t=None, p_adj=None)
        else:
            # group1 - group2 = lower - higher: the prediction is a negative difference
            rec.update(t=test["t"], df=test["df"], p=test["p"], p_adj=test["p_adj"],
                       estimate=test["estimate"])
            if test["p_adj"] < ALPHA:
                rec["verdict"] = "supported" if test["estimate"] < 0 else "contradicted"
            else:
                rec["verdict"] = "unresolved"
            rec["reason"] = (f"t({test['df']:g}) = {test['t']:.2f}, Bonferroni-adjusted "
                             f"{apa_p(test['p_adj'])}, d_z = {_num(test.get('d_z'))}")
        out.append(rec)
    return out


VERDICTS = ("supported", "partly supported", "not supported", "not tested")
# what each contrast verdict says of the hypothesis: for it, against it, neither, or not tested
FOR, AGAINST, NEITHER, UNTESTED = "for", "against", "neither", "not tested"
CONTRAST_WEIGHT = {"supported": FOR, "contradicted": AGAINST, "unresolved": NEITHER, "not tested": UNTESTED,
                   "no difference detected": FOR, "difference detected": AGAINST}


def overall_verdict(contrast_verdicts: list[str]) -> str:
    """A hypothesis's verdict from its contrasts' (each a key of ``CONTRAST_WEIGHT``):

    - ``not tested`` when no contrast was tested;
    - ``supported`` when every contrast was tested and each is as predicted;
    - ``partly supported`` when some contrast is as predicted and not all are;
    - ``not supported`` when none is as predicted and either one goes against the prediction
      or every contrast was tested;
    - ``not tested`` otherwise (some contrasts not tested, the tested ones inconclusive).
    """
    kinds = [CONTRAST_WEIGHT[v] for v in contrast_verdicts]
    if not kinds or all(k == UNTESTED for k in kinds):
        return "not tested"
    if all(k == FOR for k in kinds):
        return "supported"
    if FOR in kinds:
        return "partly supported"
    if AGAINST in kinds or UNTESTED not in kinds:
        return "not supported"
    return "not tested"


def _summary(name: str, verdicts: list[dict]) -> tuple[str, str]:
    overall = overall_verdict([v["verdict"] for v in verdicts])
    detail = "; ".join(f"{v['lower']} < {v['higher']}: {v['verdict']} ({v['reason']})" for v in verdicts)
    return overall, f"{name} {overall}: {detail}."


def vad_hypotheses(analyses: dict) -> dict:
    """H1 and H2 from ``analyses`` (keyed ``"{dv}~{factor}"``, as :func:`pipeline.run_vad`)."""
    out = {}
    for name, (dv, factor, contrasts) in (("H1", H1), ("H2", H2)):
        verdicts = contrast_verdicts(analyses[f"{dv}~{factor}"], contrasts)
        overall, text = _summary(name, verdicts)
        out[name] = {"dv": dv, "factor": factor, "contrasts": verdicts, "verdict": overall,
                     "statement": text}
    return out


def lmm_hypothesis(name: str, lmm: dict) -> dict:
    """H1 or H2 tested in the trial-level linear mixed model (``lmm``: the report of
    :func:`analysis.lmm_fallback.lmm_by_rule`, the model its random-slopes rule chose): the type
    III F test of the factor (Satterthwaite df) and each predicted contrast of its marginal means (Satterthwaite df, Bonferroni over the
    three pairs, as the paper's post hoc tests; not gated by the F test, since Bonferroni holds
    the family-wise error by itself). Unlike the paper's ANOVA on participant means, it keeps the
    animation random intercept (Judd, Westfall and Kenny 2012)."""
    dv, factor, contrasts = {"H1": H1, "H2": H2}[name]
    error = lmm.get("error")
    emm = {frozenset((c["level1"], c["level2"])): c for c in (lmm.get("emmeans") or {}).get(factor, [])}
    ftest = next((a for a in lmm.get("anova") or [] if a["term"] == factor), None)
    verdicts = []
    for lower, higher in contrasts:
        rec = {"lower": lower, "higher": higher}
        c = emm.get(frozenset((lower, higher)))
        if c is None:
            rec.update(verdict="not tested", t=None, p_adj=None,
                       reason=error or f"no {lower} or no {higher} trials in the model")
        else:
            sign = 1.0 if c["level1"] == lower else -1.0      # report lower - higher
            est, t = sign * c["estimate"], sign * c["t"]
            rec.update(estimate=est, se=c["se"], df=c["df"], t=t, p=c["p"], p_adj=c["p_adj"],
                       verdict=("supported" if est < 0 else "contradicted") if c["p_adj"] < ALPHA else "unresolved",
                       reason=f"t({c['df']:.1f}) = {t:.2f}, Bonferroni-adjusted {apa_p(c['p_adj'])}")
        verdicts.append(rec)
    overall, text = _summary(f"{name} (linear mixed model)", verdicts)
    omnibus = (f"F({ftest['num_df']}, {ftest['den_df']:.1f}) = {ftest['F']:.2f}, {apa_p(ftest['p'])}"
               if ftest else (error or f"no F test of {factor}"))
    structure = (lmm.get("random_effects") or {}).get("structure")
    model = f"; model {lmm.get('formula')}, chosen by the random-slopes rule" if structure else ""
    return {"basis": "lmm", "dv": dv, "factor": factor, "formula": lmm.get("formula"),
            "random_effects": structure, "omnibus": ftest, "contrasts": verdicts, "verdict": overall,
            "statement": text[:-1] + f" (type III F test of {factor}, Satterthwaite df: {omnibus}{model})."}


def h3_verdict(checks: list[dict]) -> str:
    """H3's verdict from its designed-generated contrasts (each ``verdict`` "difference
    detected", "no difference detected" or "not tested"), by :func:`overall_verdict`: a
    contrast with no difference detected is as predicted. Not finding a difference is not
    evidence of equivalence (the TOST result stands beside it)."""
    return overall_verdict([c["verdict"] for c in checks])


def contrast_label(pair: set) -> str:
    """"designed_pre - generated_pre": the H3 pair's contrast, designed first."""
    return " - ".join(sorted(pair))


def h3(godspeed_models: dict) -> dict:
    """H3 from the group models of both scales: supported when no designed-generated contrast
    within a phase is significant after Tukey's adjustment (the paper's method for pairwise
    differences; the unadjusted p is given too). Not finding a difference is not evidence of
    equivalence: the statement says so."""
    checks = []
    for scale, models in godspeed_models.items():
        model = models.get("group")
        if model is None or model.get("error"):
            checks += [{"scale": scale, "contrast": contrast_label(pair), "verdict": "not tested",
                        "reason": (model or {}).get("error", "no group model")} for pair in H3_PAIRS]
            continue
        by_pair = {frozenset((c["level1"], c["level2"])): c for c in model["contrasts"]}
        for pair in H3_PAIRS:
            c = by_pair.get(frozenset(pair))
            if c is None:
                checks.append({"scale": scale, "contrast": contrast_label(pair), "verdict": "not tested",
                               "reason": f"the group model has no {contrast_label(pair)} contrast (a group "
                                         "without medians)"})
                continue
            differ = c["p_adj"] < ALPHA
            checks.append({"scale": scale, "contrast": c["contrast"], "z": c["z"], "p_adj": c["p_adj"],
                           "p_unadjusted": float(2 * stats.norm.sf(abs(c["z"]))),
                           "verdict": "difference detected" if differ else "no difference detected"})
    verdict = h3_verdict(checks)
    detail = "; ".join(f"{c['scale']} {c['contrast']}: {c['verdict']}"
                       + (f" (z = {c['z']:.2f}, Tukey-adjusted {apa_p(c['p_adj'])})" if c.get("z") is not None
                          else f" ({c['reason']})")
                       for c in checks)
    statement = (f"H3 {verdict}: {detail}. A non-significant contrast does not show equivalence; "
                 "it shows no difference was detected with this sample.")
    return {"contrasts": checks, "verdict": verdict, "statement": statement}
