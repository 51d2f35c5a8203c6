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


def _summary(name: str, verdicts: list[dict]) -> str:
    kinds = [v["verdict"] for v in verdicts]
    if all(k == "supported" for k in kinds):
        overall = "supported"
    elif any(k == "supported" for k in kinds):
        overall = "partially supported"
    else:
        overall = "not supported"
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


def h3_verdict(checks: list[dict]) -> str:
    """H3's verdict from its designed-generated contrasts (each ``verdict`` "difference
    detected", "no difference detected" or "not tested"): not supported as soon as one tested
    contrast differs, consistent when none does, not tested when none could be tested."""
    tested = [c for c in checks if c["verdict"] != "not tested"]
    if not tested:
        return "not tested"
    if any(c["verdict"] == "difference detected" for c in tested):
        return "not supported"
    return "consistent"


def h3(godspeed_models: dict) -> dict:
    """H3 from the group models of both scales: consistent when no designed-generated contrast
    within a phase is significant after Tukey's adjustment (the paper's method for pairwise
    differences; the unadjusted p is given too). Not finding a difference is not evidence of
    equivalence: the statement says so."""
    checks = []
    for scale, models in godspeed_models.items():
        model = models.get("group")
        if model is None or model.get("error"):
            checks.append({"scale": scale, "contrast": None, "verdict": "not tested",
                           "reason": (model or {}).get("error", "no group model")})
            continue
        for c in model["contrasts"]:
            pair = {c["level1"], c["level2"]}
            if pair in ({"designed_pre", "generated_pre"}, {"designed_post", "generated_post"}):
                differ = c["p_adj"] < ALPHA
                checks.append({"scale": scale, "contrast": c["contrast"], "z": c["z"],
                               "p_adj": c["p_adj"],
                               "p_unadjusted": float(2 * stats.norm.sf(abs(c["z"]))),
                               "verdict": "difference detected" if differ else "no difference detected"})
    verdict = h3_verdict(checks)
    detail = "; ".join(f"{c['scale']} {c['contrast']}: {c['verdict']}"
                       + (f" (z = {c['z']:.2f}, Tukey-adjusted {apa_p(c['p_adj'])})" if c.get("z") is not None else "")
                       for c in checks)
    statement = (f"H3 {verdict}: {detail}. A non-significant contrast does not show equivalence; "
                 "it shows no difference was detected with this sample.")
    return {"contrasts": checks, "verdict": verdict, "statement": statement}
