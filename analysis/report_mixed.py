"""The report's tables of the repeated-measures models (``results["mixed_models"]``), built from
the results dict only, as :mod:`analysis.report_tables`. A model that could not be estimated
gets one row saying so."""
from __future__ import annotations

from analysis.tables import Table, fmt_num, fmt_p

MIXED_NOTE = ("Cumulative link mixed models (logit link) with a participant random intercept (and "
              "crossed animation or item intercepts where the formula has them), fitted by {method}; "
              "as ordinal::clmm. Coefficients in log odds; reference levels negative, low, designed_pre.")


def _one_method(q: int) -> str:
    return "the Laplace approximation (nAGQ = 1)" if q == 1 else f"adaptive Gauss-Hermite quadrature (nAGQ = {q})"


def _method(r: dict) -> str:
    st = r["mixed_models"]["settings"]
    q, g = st["nagq"], st.get("godspeed_nagq", st["nagq"])
    if "godspeed_items_method" in st:       # crossed Likert and item models: Laplace, as clmm
        likert = 1 if st.get("likert_method", "Laplace") == "Laplace" else q
        return (f"{_one_method(likert)} for Attention and Emotion and the Godspeed item models "
                f"(crossed random effects), {_one_method(g)} for the Godspeed median models")
    if q == g:
        return _one_method(q)
    return f"{_one_method(q)} for Attention and Emotion, {_one_method(g)} for the Godspeed scales"


def _clmm_models(r: dict):
    mm = r["mixed_models"]["clmm"]
    for item, rep in mm["likert"].items():
        yield item.capitalize(), rep
    for scale, rep in mm["godspeed"].items():
        yield scale.capitalize(), rep
    for scale, rep in mm.get("godspeed_sex", {}).items():
        yield scale.capitalize(), rep
    for scale, rep in mm.get("godspeed_items", {}).items():
        yield f"{scale.capitalize()} (items)", rep


def _random_effects(rep: dict) -> list[dict]:
    """A CLMM report's random intercepts (reports before crossed effects had one SD)."""
    return rep.get("random_effects") or [{"group": rep.get("group", "participant"),
                                          "sd": rep["random_intercept_sd"]}]


def mixed_clmm(r: dict) -> Table:
    rows, raw = [], []
    for dv, rep in _clmm_models(r):
        if rep.get("error"):
            rows.append([dv, rep["formula"], rep["error"], "", "", "", ""])
            raw.append({"dv": dv, "formula": rep["formula"], "error": rep["error"]})
            continue
        for k, c in enumerate(rep["coefficients"]):
            rows.append([dv if k == 0 else "", rep["formula"] if k == 0 else "", f"{c['term']}: {c['level']}",
                         fmt_num(c["estimate"]), fmt_num(c["se"]), fmt_num(c["z"]), fmt_p(c["p"])])
            raw.append({"dv": dv, "formula": rep["formula"], **c})
        for re_ in _random_effects(rep):
            rows.append(["", "", f"{re_['group']} SD (random intercept)", fmt_num(re_["sd"]), "", "", ""])
            raw.append({"dv": dv, "formula": rep["formula"], "name": f"sd({re_['group']})",
                        "estimate": re_["sd"], "loglik": rep["loglik"]})
    return Table("mixed_clmm", "Cumulative link mixed models (repeated measures)",
                 ["DV", "Model", "Term", "Coef.", "SE", "z", "p"], rows, raw,
                 note=MIXED_NOTE.format(method=_method(r)) + " SE from the observed information; "
                      "z = Wald z.")


def _naive_lookup(r: dict, dv: str, factor: str) -> tuple[dict, dict]:
    """The paper's single-factor ordinal logit of ``dv`` on ``factor``: naive and clustered
    contrasts keyed by the pair of levels."""
    if dv in r.get("likert", {}):
        m = r["likert"][dv].get(factor) or {}
    else:
        m = (r.get("godspeed", {}).get("models", {}).get(dv) or {}).get(factor) or {}
    if m.get("error"):
        return {}, {}
    key = lambda c: frozenset((c["level1"], c["level2"]))  # noqa: E731
    return ({key(c): c for c in m.get("contrasts", [])},
            {key(c): c for c in m.get("clustered", {}).get("contrasts", [])})


def _contrast_table(r: dict, name: str, title: str, sources: list) -> Table:
    rows, raw = [], []
    for dv, rep, factor, *model in sources:
        shown = dv.capitalize() + (" (items)" if model == ["items"] else "")
        tag = {"model": model[0]} if model else {}
        if rep.get("error"):
            rows.append([shown, factor, rep["error"]] + [""] * 7)
            raw.append({"dv": dv, "factor": factor, **tag, "error": rep["error"]})
            continue
        naive, clus = _naive_lookup(r, dv, factor)
        for k, c in enumerate(rep["emmeans"][factor]["contrasts"]):
            key = frozenset((c["level1"], c["level2"]))
            n, cl = naive.get(key, {}), clus.get(key, {})
            rows.append([shown if k == 0 else "", factor if k == 0 else "", c["level1"], c["level2"],
                         fmt_num(c["estimate"]), fmt_num(c["se"]), fmt_num(c["z"]), fmt_p(c["p_adj"]),
                         fmt_p(n.get("p_adj")), fmt_p(cl.get("p_adj"))])
            raw.append({"dv": dv, "factor": factor, **tag, **c, "naive_estimate": n.get("estimate"),
                        "naive_se": n.get("se"), "naive_z": n.get("z"), "naive_p_adj": n.get("p_adj"),
                        "clustered_se": cl.get("se"), "clustered_z": cl.get("z"), "clustered_p_adj": cl.get("p_adj")})
    return Table(name, title,
                 ["DV", "IV", "Group 1", "Group 2", "Estimate", "SE", "z", "p", "p (naive)", "p (clust.)"],
                 rows, raw,
                 note="Estimate, SE, z, p: the mixed model, the CLMM's estimated marginal means (latent scale; Likert contrasts "
                      "averaged over the other factor), as emmeans(m, pairwise ~ x, adjust = \"tukey\"); "
                      "naive: the paper's ordinal logit on the one factor; clustered: the same with "
                      "participant-clustered sandwich SEs (clust.); their z values are in results.json. "
                      "Every p is Tukey-adjusted. H3 and its verdict use the mixed model: the item-level "
                      "one (items) where it was fitted, else the median one.")


def mixed_contrasts(r: dict) -> Table:
    """Tukey-adjusted EMM contrasts of the Likert CLMMs, with the paper's naive ordinal logit
    and its participant-clustered version beside each (labelled)."""
    mm = r["mixed_models"]["clmm"]
    return _contrast_table(r, "mixed_contrasts", "Attention and Emotion: contrasts of the mixed "
                           "model, the naive and the clustered models",
                           [(item, rep, f) for item, rep in mm["likert"].items() for f in ("v_cond", "a_cond")])


def godspeed_mixed_contrasts(r: dict) -> Table:
    """The Godspeed group contrasts H3 rests on: the CLMM's, with the naive and clustered
    ordinal logit beside each (labelled)."""
    mm = r["mixed_models"]["clmm"]
    return _contrast_table(r, "godspeed_mixed_contrasts", "Godspeed: contrasts of the mixed model "
                           "(H3), the naive and the clustered models",
                           [(scale, rep, "group", "items") for scale, rep in mm.get("godspeed_items", {}).items()]
                           + [(scale, rep, "group", "medians") for scale, rep in mm["godspeed"].items()]
                           + [(scale, rep, "sex", "medians") for scale, rep in mm.get("godspeed_sex", {}).items()])


def mixed_lmm(r: dict) -> Table:
    rows, raw = [], []
    for dv, rep in r["mixed_models"]["lmm"].items():
        if rep.get("error"):
            rows.append([dv, rep["error"], "", "", "", "", ""])
            raw.append({"dv": dv, "formula": rep["formula"], "error": rep["error"]})
            continue
        for k, f in enumerate(rep["fixed_effects"]):
            rows.append([dv if k == 0 else "", f["name"], fmt_num(f["estimate"], 3), fmt_num(f["se"], 3),
                         fmt_num(f["df"], 1), fmt_num(f["t"]), fmt_p(f["p"])])
            raw.append({"dv": dv, "formula": rep["formula"], **f})
    return Table("mixed_lmm", "Linear mixed models of the slider ratings (trial level)",
                 ["DV", "Term", "Estimate", "SE", "df", "t", "p"], rows, raw,
                 note="; ".join(rep["formula"] for rep in r["mixed_models"]["lmm"].values())
                      + " (the random slopes as the fallback rule chose them), REML, as lme4::lmer; df by "
                        "Satterthwaite's method (as lmerTest).")


def mixed_variance(r: dict) -> Table:
    rows, raw = [], []
    for dv, rep in r["mixed_models"]["lmm"].items():
        if rep.get("error"):
            rows.append([dv, rep["error"], "", "", ""])
            raw.append({"dv": dv, "error": rep["error"]})
            continue
        for k, c in enumerate(rep["variance_components"]):
            label = c["group"] if c.get("name") in (None, "", "(Intercept)") else f"{c['group']}: {c['name']}"
            rows.append([dv if k == 0 else "", label, fmt_num(c["variance"], 5), fmt_num(c["sd"], 4),
                         fmt_num(c["icc"], 3) if c["icc"] is not None else ""])
            raw.append({"dv": dv, **c, "remlcrit": rep["remlcrit"], "singular": rep["singular"]})
        for c in rep.get("correlations") or []:
            rows.append(["", f"{c['group']}: corr({c['term1']}, {c['term2']})", "",
                         fmt_num(c["correlation"], 3) if c["correlation"] is not None else "NA", ""])
            raw.append({"dv": dv, **c})
        if rep.get("warning"):
            rows.append(["", rep["warning"], "", "", ""])
            raw.append({"dv": dv, "warning": rep["warning"]})
    for dv, rep in _clmm_models(r):
        if not rep.get("error"):
            for k, re_ in enumerate(_random_effects(rep)):
                rows.append([dv if k == 0 else "", f"{re_['group']} (latent logit scale)", fmt_num(re_["sd"] ** 2, 4),
                             fmt_num(re_["sd"], 4), ""])
                raw.append({"dv": dv, "group": re_["group"], "variance": re_["sd"] ** 2,
                            "sd": re_["sd"], "loglik": rep["loglik"]})
    return Table("mixed_variance", "Variance components and intraclass correlations",
                 ["DV", "Random effect", "Variance", "SD", "ICC"], rows, raw,
                 note="ICC: the random effect's share of the total variance (participant + "
                      "animation + residual) of a linear mixed model with intercepts only (with random "
                      "slopes the participant variance depends on the condition: no ICC); corr: the "
                      "correlation of two correlated random effects, in the SD column. The CLMMs' variances "
                      "are on the latent logit scale (residual variance pi^2 / 3).")


def vad_anova2(r: dict) -> Table:
    rows, raw = [], []
    for dv, res in r["mixed_models"]["anova2"].items():
        if res.get("error"):
            rows.append([dv, res["error"], "", "", "", "", "", ""])
            raw.append({"rating": dv, "error": res["error"]})
            continue
        for k, e in enumerate(res["effects"]):
            corrected = e["correction"] != "none"
            dfs = (f"{e['df1_used']:.2f}, {e['df2_used']:.2f}" if corrected
                   else f"{e['df1_used']:.0f}, {e['df2_used']:.0f}")
            rows.append([dv if k == 0 else "", e["effect"], f"F({dfs}) = {fmt_num(e['F'])}",
                         fmt_p(e["p_used"]), fmt_num(e["ges"], 3),
                         f"{fmt_num(e['mauchly_W'], 3)} ({fmt_p(e['mauchly_p'])})", fmt_num(e["gg_epsilon"], 3),
                         e["correction"]])
            raw.append({"rating": dv, "n": res["n"], **e})
    return Table("vad_anova2", "Two-way repeated-measures ANOVAs (v_cond x a_cond)",
                 ["DV", "Effect", "F(df1, df2)", "p", "η²G", "Mauchly W (p)", "GG ε", "Correction"], rows, raw,
                 note="On each participant's mean per cell, as rstatix::anova_test(within = c(v_cond, "
                      "a_cond)); Greenhouse-Geisser per effect when Mauchly's p <= .05.")


def h3_equivalence(r: dict) -> Table:
    eq = r["mixed_models"]["equivalence"]
    rows, raw = [], []
    for t in eq["tests"]:
        if t.get("error"):
            rows.append([t["scale"], t["phase"], t["contrast"], str(t.get("n", "")), t["error"], "", "", "", ""])
        else:
            dt = t["difference_test"]
            rows.append([t["scale"], t["phase"], t["contrast"], str(t["n"]), fmt_num(t["mean_difference"], 3),
                         f"({fmt_num(t['conf_low'], 3)}, {fmt_num(t['conf_high'], 3)})", fmt_p(t["p_tost"]),
                         "yes" if t["equivalent"] else "no", f"t({dt['df']:.0f}) = {fmt_num(dt['t'])}, p = {fmt_p(dt['p'])}"])
        raw.append(t)
    return Table("h3_equivalence", "H3: equivalence of generated and designed animations (TOST)",
                 ["Scale", "Phase", "Difference", "n", "Mean", "90 % CI", "TOST p", "Equivalent",
                  "Difference test"], rows, raw,
                 note=f"Two one-sided paired t-tests on the participants' median scores, equivalence "
                      f"bound ±{eq['bound']:g} scale points (a study setting: analyze "
                      "--equivalence-bound); equivalent when the 90 % CI lies inside the bounds. "
                      "Difference test: the two-sided paired t-test.")


BUILDERS = [mixed_clmm, mixed_contrasts, godspeed_mixed_contrasts, mixed_lmm, mixed_variance, vad_anova2, h3_equivalence]


def mixed_tables(r: dict) -> dict[str, Table]:
    """Every table of the repeated-measures models, by name (none without ``mixed_models``)."""
    if "mixed_models" not in r:
        return {}
    return {t.name: t for t in (build(r) for build in BUILDERS)}
