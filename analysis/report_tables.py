"""The report's tables, built from the results dict only (``results.json``), laid out as the
paper's. Each builder returns a ``Table`` whose cells are formatted from the dict and whose
``raw`` rows keep the full-precision values for the CSV."""
from __future__ import annotations

import pandas as pd

from analysis.data import A_LEVELS, V_LEVELS
from analysis.flags import codes_of, flag_counts
from analysis.tables import Table, fmt_num, fmt_p

NOT_ESTIMABLE = "not estimable"

OLR_NOTE = ("DV = dependent variable, IV = independent variable, Coef. = coefficient of the "
            "ordered logistic regression (log odds; reference level first in the model), SE = "
            "standard error, z = Wald z statistic, p = p value, CI = 95 % confidence interval, "
            "OR = odds ratio (exp of the coefficient and of its CI's limits)")


def demographics(participants: pd.DataFrame) -> dict:
    """Sex counts, age and robot experience (mean, SD, min, max) of the analysed participants."""
    def describe(col: str) -> dict:
        x = participants[col].astype(float)
        return {"mean": float(x.mean()), "sd": float(x.std(ddof=1)) if len(x) > 1 else None,
                "min": float(x.min()), "max": float(x.max())}
    out = {"n": int(len(participants)),
           "sex": {k: int(v) for k, v in participants["sex"].value_counts().sort_index().items()},
           "age": describe("age"), "robot_experience": describe("robot_experience")}
    flags = flag_counts(participants)  # exports since issue 20: the data-quality flags
    if flags is not None:
        out["flags"] = flags
        out["flagged"] = int(sum(bool(codes_of(c)) for c in participants["flags"]))
    if "active_minutes" in participants.columns and participants["active_minutes"].notna().any():
        out["active_minutes"] = describe("active_minutes")
    return out


def _cap(level: str) -> str:
    """Conditioning levels capitalised as the paper prints them; other levels as they are."""
    return level.capitalize() if level in V_LEVELS + A_LEVELS else level


def _ci(lo: float | None, hi: float | None, digits: int = 2, brackets: str = "()") -> str:
    return f"{brackets[0]}{fmt_num(lo, digits)}, {fmt_num(hi, digits)}{brackets[1]}"


def demographics_table(d: dict) -> Table:
    sex = ", ".join(f"{k}: {v}" for k, v in d["sex"].items())
    rows = [["participants", str(d["n"]), sex]]
    for key, label in (("age", "age (years)"), ("robot_experience", "robot experience (0-10)")):
        s = d[key]
        rows.append([label, f"{fmt_num(s['mean'])} (SD {fmt_num(s['sd'])})",
                     f"min {s['min']:g}, max {s['max']:g}"])
    described = [k for k in ("age", "robot_experience", "active_minutes") if k in d]
    if "active_minutes" in d:
        s = d["active_minutes"]
        rows.append(["active time (minutes)", f"{fmt_num(s['mean'])} (SD {fmt_num(s['sd'])})",
                     f"min {s['min']:g}, max {s['max']:g}"])
    if "flags" in d:
        flagged = ", ".join(f"{code}: {n}" for code, n in d["flags"].items() if n) or "none"
        rows.append(["with a data-quality flag", str(d["flagged"]), flagged])
    raw = [{"n": d["n"], **{f"sex_{k}": v for k, v in d["sex"].items()},
            **{f"{k}_{s}": d[k][s] for k in described for s in ("mean", "sd", "min", "max")},
            **({"flagged": d["flagged"], **{f"flag_{k}": v for k, v in d["flags"].items()}} if "flags" in d else {})}]
    return Table("demographics", "Participants", ["", "value", "detail"], rows, raw)


def vad_summary(r: dict) -> Table:
    """The paper's Table "Summary statistics for valence, arousal and dominance ratings"."""
    s = pd.DataFrame(r["vad"]["summary"])
    rows = []
    for dv in ("valence", "arousal", "dominance"):
        v = s[(s["rating"] == dv) & (s["factor"] == "v_cond")].reset_index(drop=True)
        a = s[(s["rating"] == dv) & (s["factor"] == "a_cond")].reset_index(drop=True)
        for i in range(max(len(v), len(a))):
            rows.append([dv if i == 0 else ""]
                        + ([_cap(v.at[i, "level"]), fmt_num(v.at[i, "mean"]), fmt_num(v.at[i, "sd"])]
                           if i < len(v) else ["", "", ""])
                        + ([_cap(a.at[i, "level"]), fmt_num(a.at[i, "mean"]), fmt_num(a.at[i, "sd"])]
                           if i < len(a) else ["", "", ""]))
    return Table("vad_summary", "Summary statistics for valence, arousal and dominance ratings",
                 ["Aggregated ratings", "v_cond level", "Mean", "SD", "a_cond level", "Mean", "SD"],
                 rows, r["vad"]["summary"],
                 note="Mean and SD (n - 1) of each participant's mean rating within a level.")


def vad_assumptions(r: dict) -> Table:
    rows, raw = [], []
    for a in r["vad"]["analyses"].values():
        an = a["anova"]
        n_out = len(a["outliers"])
        n_ext = sum(o["is_extreme"] for o in a["outliers"])
        shapiro = " / ".join(f"{n['level']} {fmt_p(n['p'])}" for n in a["normality"])
        mauchly = (f"{NOT_ESTIMABLE}: {an['mauchly_reason']}" if an.get("mauchly_estimable") is False
                   else f"{fmt_num(an['W'], 3)} ({fmt_p(an['mauchly_p'])})")
        rows.append([a["rating"], a["factor"], str(a["n"]), f"{n_out} ({n_ext})", shapiro, mauchly,
                     fmt_num(an["gg_epsilon"], 3), "GG" if an["correction"] != "none" else "none"])
        raw.append({"rating": a["rating"], "factor": a["factor"], "n": a["n"], "outliers": n_out, "extreme": n_ext,
                    **{f"shapiro_W_{n['level']}": n["W"] for n in a["normality"]},
                    **{f"shapiro_p_{n['level']}": n["p"] for n in a["normality"]},
                    "mauchly_W": an["W"], "mauchly_p": an["mauchly_p"], "gg_epsilon": an["gg_epsilon"],
                    "correction": an["correction"]})
    return Table("vad_assumptions", "Assumption checks for the repeated-measures ANOVAs",
                 ["DV", "IV", "n", "Outliers (extreme)", "Shapiro-Wilk p per level", "Mauchly W (p)",
                  "GG ε", "Correction"], rows, raw,
                 note="Outliers by the boxplot method (beyond 1.5 IQR; extreme beyond 3 IQR). "
                      "Greenhouse-Geisser correction when Mauchly's p <= .05.")


def vad_anova(r: dict) -> Table:
    rows, raw = [], []
    for a in r["vad"]["analyses"].values():
        an = a["anova"]
        if not an.get("estimable", True):
            rows.append([a["rating"], a["factor"], str(a["n"]), f"{NOT_ESTIMABLE}: {an['reason']}",
                         "—", "—", "—", "no"])
        else:
            corrected = an["correction"] != "none"
            dfs = (f"{an['df1_used']:.2f}, {an['df2_used']:.2f}" if corrected
                   else f"{an['df1_used']:.0f}, {an['df2_used']:.0f}")
            ci = an.get("ges_ci") or {}
            rows.append([a["rating"], a["factor"], str(a["n"]), f"F({dfs}) = {fmt_num(an['F'])}",
                         fmt_p(an["p_used"]), fmt_num(an["ges"], 3),
                         f"[{fmt_num(ci.get('conf_low'), 3)}, {fmt_num(ci.get('conf_high'), 3)}]",
                         "yes" if a["posthoc_run"] else "no"])
        ci = an.get("ges_ci") or {}
        raw.append({"rating": a["rating"], "factor": a["factor"], "n": a["n"],
                    **{k: v for k, v in an.items() if not isinstance(v, (list, dict))},
                    "ges_conf_low": ci.get("conf_low"), "ges_conf_high": ci.get("conf_high"),
                    "posthoc_run": a["posthoc_run"], "posthoc_reason": a["posthoc_reason"]})
    draws = next((a["anova"]["ges_ci"]["draws"] for a in r["vad"]["analyses"].values()
                  if a["anova"].get("ges_ci")), None)
    return Table("vad_anova", "One-way repeated-measures ANOVAs", ["DV", "IV", "n", "F(df1, df2)", "p",
                 "η²G", "η²G 95% CI", "Post hoc"], rows, raw,
                 note="n = participants with every level; η²G = generalised eta squared, its 95 % CI "
                      f"a percentile bootstrap over participants ({draws or 'no'} draws, seeded); "
                      "degrees of freedom Greenhouse-Geisser corrected where sphericity was violated "
                      "(decimal df).")


def vad_posthoc(r: dict) -> Table:
    """The paper's Table "Post hoc tests for valence, arousal and dominance ratings"."""
    rows, raw = [], []
    for a in r["vad"]["analyses"].values():
        for k, t in enumerate(a["posthoc"]):
            rows.append([a["rating"] if k == 0 else "", a["factor"] if k == 0 else "",
                         _cap(t["group1"]), _cap(t["group2"]),
                         f"{fmt_num(t['estimate'], 3)} {_ci(t['conf_low'], t['conf_high'], 3, '[]')}",
                         f"t({t['df']:.0f}) = {fmt_num(t['t'])}", fmt_p(t["p"]), fmt_p(t["p_adj"]),
                         f"{fmt_num(t.get('d_z'))} {_ci(t.get('d_z_conf_low'), t.get('d_z_conf_high'), 2, '[]')}"])
            raw.append({"rating": a["rating"], "factor": a["factor"], **t})
    return Table("vad_posthoc", "Post hoc tests for valence, arousal and dominance ratings",
                 ["DV", "IV", "Group 1", "Group 2", "M diff. [95% CI]", "t(df)", "p", "p (adjusted)",
                  "d_z [95% CI]"], rows, raw,
                 note="Paired t-tests by participant (M diff. = Group 1 - Group 2); p (adjusted) with "
                      "Bonferroni correction; d_z = mean / SD of the differences, its CI from the "
                      "noncentral t distribution. Only for ANOVAs that were significant with "
                      "normality not violated; results.json lists every pair.")


def hypotheses(r: dict) -> Table:
    rows, raw = [], []
    for h in ("H1", "H2"):
        hyp = r["hypotheses"][h]
        for c in hyp["contrasts"]:
            rows.append([h, hyp["dv"], f"{c['lower']} < {c['higher']}",
                         fmt_num(c.get("t")), fmt_p(c.get("p_adj")), c["verdict"]])
            raw.append({"hypothesis": h, "dv": hyp["dv"], "factor": hyp["factor"], **c})
    return Table("hypotheses", "H1 and H2, contrast by contrast",
                 ["Hypothesis", "DV", "Predicted", "t", "p (Bonferroni)", "Verdict"], rows, raw,
                 note="supported: adjusted p < .05 in the predicted direction; unresolved: not "
                      "significant after adjustment; not tested: the paper's rule skipped the post hoc tests.")


def godspeed_alpha(r: dict) -> Table:
    rows, raw = [], []
    for x in r["godspeed"]["reliability"]:
        if x.get("alpha") is None:
            rows.append([x["scale"], x["group"], str(x.get("k", "—")), str(x.get("n", "—")),
                         f"{NOT_ESTIMABLE}: {x.get('reason', x.get('note', ''))}", "—", "—"])
            raw.append(x)
            continue
        rows.append([x["scale"], x["group"], str(x["k"]), str(x["n"]), fmt_num(x["alpha"], 3),
                     f"({fmt_num(x['conf_low'], 3)}, {fmt_num(x['conf_high'], 3)})",
                     "yes" if x["acceptable"] else "NO (< 0.7)"])
        raw.append(x)
    return Table("godspeed_alpha", "Internal consistency of the Godspeed scales (Cronbach's alpha)",
                 ["Scale", "Group", "Items", "n", "α", "95 % CI", "α > 0.7"], rows, raw,
                 note="Confidence interval by Feldt's method. Alpha from the pairwise-complete item "
                      "covariances, as psych::alpha's default: an incomplete questionnaire counts in n "
                      "and its answered items are used (the count of incomplete ones is in the log).")


def _olr_rows(dv: str, model: dict, clustered: bool) -> tuple[list, list]:
    rows, raw = [], []
    if not model.get("estimable", True):
        width = 8 + (3 if clustered else 0)
        row = [dv, model["formula"], f"{NOT_ESTIMABLE}: {model['reason']}"] + ["—"] * (width - 3)
        return [row], [{"dv": dv, "formula": model["formula"], "estimable": False, "reason": model["reason"],
                        "n": model.get("n")}]
    cl = {c["name"]: c for c in model.get("clustered", {}).get("coefficients", [])} if clustered else {}
    for k, c in enumerate(model["coefficients"]):
        row = [dv if k == 0 else "", f"{c['term']}: {c['level']}", fmt_num(c["estimate"]),
               fmt_num(c["se"]), fmt_num(c["z"]), fmt_p(c["p"]), _ci(c["conf_low"], c["conf_high"]),
               f"{fmt_num(c.get('odds_ratio'))} {_ci(c.get('or_conf_low'), c.get('or_conf_high'), 2, '[]')}"]
        rec = {"dv": dv, "formula": model["formula"], **c}
        if clustered:
            cc = cl.get(c["name"], {})
            row += [fmt_num(cc.get("se")), fmt_num(cc.get("z")), fmt_p(cc.get("p"))]
            rec.update({f"clustered_{k2}": cc.get(k2) for k2 in ("se", "z", "p", "conf_low", "conf_high")})
        rows.append(row)
        raw.append(rec)
    return rows, raw


def godspeed_olr(r: dict) -> Table:
    """The paper's Table "Ordered logistic regression results for Anthropomorphism and Animacy"."""
    rows, raw = [], []
    for kind in ("group", "phase", "sex"):
        for scale, models in r["godspeed"]["models"].items():
            m = models.get(kind)
            if m:
                a, b = _olr_rows(scale.capitalize(), m, clustered=False)
                rows += a
                raw += b
    return Table("godspeed_olr", "Ordered logistic regression results for Anthropomorphism and Animacy",
                 ["DV", "IV", "Coef.", "SE", "z", "p", "95% CI", "OR [95% CI]"], rows, raw,
                 note=OLR_NOTE + f" ({r['ci_method']}). Reference levels: designed_pre, pre, F.")


def _godspeed_models(r: dict) -> list[tuple[str, str, dict]]:
    """(scale, kind, model) of every Godspeed model that was fitted, by scale, then kind."""
    return [(scale, kind, m) for scale, models in r["godspeed"]["models"].items() for kind, m in models.items() if m]


def _fit_rows(label: str, m: dict) -> tuple[list, dict]:
    if not m.get("estimable", True):
        return ([label, m["formula"], str(m.get("n", "—")), f"{NOT_ESTIMABLE}: {m['reason']}", "—", "—", "—"],
                {"model": label, "formula": m["formula"], "n": m.get("n"), "estimable": False,
                 "reason": m["reason"]})
    nt = [x for x in m["nominal_test"] if x.get("lrt") is not None]
    lrt = nt[0] if nt else {}
    row = [label, m["formula"], str(m["n"]), fmt_num(m["loglik"]), fmt_num(m["aic"]),
           f"{fmt_num(lrt.get('lrt'))} ({lrt.get('df', '—')})", fmt_p(lrt.get("p"))]
    rec = {"model": label, "formula": m["formula"], "n": m["n"], "loglik": m["loglik"], "aic": m["aic"],
           "nominal_lrt": lrt.get("lrt"), "nominal_df": lrt.get("df"), "nominal_p": lrt.get("p"),
           "converged": m.get("converged")}
    return row, rec


def godspeed_fit(r: dict) -> Table:
    rows, raw = [], []
    for scale, _kind, m in _godspeed_models(r):
        row, rec = _fit_rows(scale, m)
        rows.append(row)
        raw.append(rec)
    return Table("godspeed_fit", "Godspeed models: fit and proportional-odds test",
                 ["Scale", "Model", "n", "logLik", "AIC", "Nominal LRT (df)", "p"], rows, raw,
                 note="Proportional-odds likelihood-ratio test as ordinal::nominal_test; p > .05: "
                      "the assumption is tenable.")


def _contrast_rows(label: str, iv: str, m: dict, clustered: bool) -> tuple[list, list]:
    rows, raw = [], []
    if not m.get("estimable", True):
        row = [label, iv, f"{NOT_ESTIMABLE}: {m['reason']}"] + ["—"] * (5 + (2 if clustered else 0))
        return [row], [{"dv": label, "iv": iv, "estimable": False, "reason": m["reason"]}]
    cl = {c["contrast"]: c for c in m.get("clustered", {}).get("contrasts", [])} if clustered else {}
    for k, c in enumerate(m["contrasts"]):
        row = [label if k == 0 else "", iv if k == 0 else "", _cap(c["level1"]), _cap(c["level2"]),
               fmt_num(c["estimate"]), fmt_num(c["se"]), fmt_num(c["z"]), fmt_p(c["p_adj"])]
        rec = {"dv": label, "iv": iv, **c}
        if clustered:
            cc = cl.get(c["contrast"], {})
            row += [fmt_num(cc.get("z")), fmt_p(cc.get("p_adj"))]
            rec.update({"clustered_se": cc.get("se"), "clustered_z": cc.get("z"),
                        "clustered_p_adj": cc.get("p_adj")})
        rows.append(row)
        raw.append(rec)
    return rows, raw


def godspeed_contrasts(r: dict) -> Table:
    rows, raw = [], []
    for scale, kind, m in _godspeed_models(r):
        a, b = _contrast_rows(scale.capitalize(), kind, m, clustered=False)
        rows += a
        raw += b
    return Table("godspeed_contrasts", "Pairwise contrasts of the Godspeed models (estimated marginal means)",
                 ["DV", "IV", "Group 1", "Group 2", "Estimate", "SE", "z", "p (adjusted)"], rows, raw,
                 note="As pairs(emmeans(m, ~group), adjust = \"tukey\"); estimates in log odds.")


def likert_olr(r: dict) -> Table:
    """The paper's Table "Ordered logistic regression results for Attention and Emotion", with
    participant-clustered SEs beside the model's own."""
    rows, raw = [], []
    for item, models in r["likert"].items():
        for factor, m in models.items():
            a, b = _olr_rows(item.capitalize(), m, clustered=True)
            rows += a
            raw += b
    return Table("likert_olr", "Ordered logistic regression results for Attention and Emotion",
                 ["DV", "IV", "Coef.", "SE", "z", "p", "95% CI", "OR [95% CI]", "SE (clustered)",
                  "z (clustered)", "p (clustered)"], rows, raw,
                 note=OLR_NOTE + f" ({r['ci_method']}); clustered: participant-clustered sandwich "
                      "SEs. " + ("v_cond and a_cond as ordered factors (the authors' coding): polynomial "
                                 "contrasts .L (linear) and .Q (quadratic), not level effects."
                                 if r.get("settings", {}).get("authors_coding") else
                                 "Reference levels: negative, low."))


def likert_contrasts(r: dict) -> Table:
    """The paper's Table "Post hoc tests for Attention and Emotion", with clustered SEs."""
    rows, raw = [], []
    for item, models in r["likert"].items():
        for factor, m in models.items():
            a, b = _contrast_rows(item.capitalize(), factor, m, clustered=True)
            rows += a
            raw += b
    return Table("likert_contrasts", "Post hoc tests for Attention and Emotion",
                 ["DV", "IV", "Group 1", "Group 2", "Estimate", "SE", "z", "p (adjusted)",
                  "z (clustered)", "p (clustered, adjusted)"], rows, raw,
                 note="Tukey-adjusted pairwise contrasts of the estimated marginal means.")


def likert_fit(r: dict) -> Table:
    rows, raw = [], []
    for item, models in r["likert"].items():
        for factor, m in models.items():
            row, rec = _fit_rows(item, m)
            rows.append(row)
            raw.append(rec)
    return Table("likert_fit", "Attention and Emotion models: fit and proportional-odds test",
                 ["Item", "Model", "n", "logLik", "AIC", "Nominal LRT (df)", "p"], rows, raw,
                 note="Proportional-odds likelihood-ratio test as ordinal::nominal_test.")


def _models(r: dict):
    for scale, models in r.get("godspeed", {}).get("models", {}).items():
        for kind, m in models.items():
            if m and m.get("estimable", True):
                yield scale, m
    for item, models in r.get("likert", {}).items():
        for factor, m in models.items():
            if m.get("estimable", True):
                yield item, m


def ordinal_emmeans(r: dict) -> Table:
    rows, raw = [], []
    for dv, m in _models(r):
        for e in m["emmeans"]:
            rows.append([dv, m["formula"], _cap(e["level"]), fmt_num(e["emmean"]), fmt_num(e["se"]),
                         _ci(e["asymp_lcl"], e["asymp_ucl"])])
            raw.append({"dv": dv, "formula": m["formula"], **e})
    return Table("ordinal_emmeans", "Estimated marginal means of the ordinal models (latent scale)",
                 ["DV", "Model", "Level", "EMM", "SE", "95% CI"], rows, raw,
                 note="As emmeans(m, ~x) on the latent (log odds) scale.")


def ordinal_thresholds(r: dict) -> Table:
    rows, raw = [], []
    for dv, m in _models(r):
        for k, t in enumerate(m["thresholds"]):
            rows.append([dv if k == 0 else "", m["formula"] if k == 0 else "", t["name"],
                         fmt_num(t["estimate"]), fmt_num(t["se"]), fmt_num(t["z"])])
            raw.append({"dv": dv, "formula": m["formula"], **t})
    return Table("ordinal_thresholds", "Thresholds of the ordinal models",
                 ["DV", "Model", "Threshold", "Estimate", "SE", "z"], rows, raw)


def log_table(r: dict) -> Table:
    rows = [[x["check"], x["target"], x["result"], x["decision"]] for x in r["log"]]
    return Table("log", "Assumption checks and the decisions they led to",
                 ["Check", "Target", "Result", "Decision"], rows, list(r["log"]))


def all_tables(r: dict) -> dict[str, Table]:
    """Every table of the report, by name (the file stem under tables/)."""
    builders = [vad_summary, vad_assumptions, vad_anova, vad_posthoc, hypotheses, log_table]
    if "godspeed" in r:
        builders += [godspeed_alpha, godspeed_olr, godspeed_fit, godspeed_contrasts]
    if "likert" in r:
        builders += [likert_olr, likert_contrasts, likert_fit]
    if "godspeed" in r or "likert" in r:
        builders += [ordinal_emmeans, ordinal_thresholds]
    tables = {}
    if r.get("demographics"):
        tables["demographics"] = demographics_table(r["demographics"])
    for build in builders:
        t = build(r)
        tables[t.name] = t
    from analysis.report_mixed import mixed_tables   # the repeated-measures models (issue 15)
    tables.update(mixed_tables(r))
    return tables
