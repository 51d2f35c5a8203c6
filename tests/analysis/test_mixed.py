"""The mixed models of issue 15 (CLMM, LMM, two-way RM ANOVA, TOST) against R.

Every pinned number comes from ``tests/analysis/data/mixed_models_reference.R`` on the CSVs
beside it (R 4, ordinal 2022.11.16, lme4 1.1.31, lmerTest, emmeans, car); each assertion
carries the R call that produced it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from analysis.anova2 import rm_anova2
from analysis.clmm import clmm, clmm_report
from analysis.equivalence import h3_equivalence, tost_paired
from analysis.lmm_contrasts import lmm_report
from analysis.ordinal import clm

DATA = Path(__file__).parent / "data"
LEVELS = {"v_cond": ["negative", "neutral", "positive"], "a_cond": ["low", "medium", "high"]}
GROUPS = ["designed_pre", "generated_pre", "designed_post", "generated_post"]


@pytest.fixture(scope="module")
def ratings() -> pd.DataFrame:
    return pd.read_csv(DATA / "mixed_ratings.csv")


@pytest.fixture(scope="module")
def medians() -> pd.DataFrame:
    return pd.read_csv(DATA / "mixed_godspeed_medians.csv")


def _by_name(rows: list[dict]) -> dict:
    return {r["name"]: r for r in rows}


# ------------------------------------------------------------------------------ CLMM ----
# R: ctrl <- clmm.control(method = "ucminf", grtol = 1e-12, xtol = 1e-14, maxeval = 10000, gradTol = 1e-12)
#    m <- clmm(factor(attention, ordered = TRUE) ~ v_cond + a_cond + (1 | participant),
#              data = d, link = "logit", nAGQ = q, control = ctrl); coef(summary(m)); VarCorr(m); logLik(m)
ATTENTION = {
    1: {"theta": [-2.8006831375101910, -1.3204758110130728, -0.2761144653083846, 1.7830863413936260],
        "theta_se": [0.269295746795199, 0.232902170126680, 0.225058999707825, 0.239111441342906],
        "beta": [-0.5501028731570269, -0.2959568785240898, 0.0668031421454883, 0.9063576400743396],
        "beta_se": [0.193673012438256, 0.195631167654166, 0.192973518280442, 0.197844413992198],
        "sd": 0.708352470732626, "loglik": -766.075184600535,
        # R: summary(emmeans(m, pairwise ~ v_cond, adjust = "tukey"))$contrasts
        "contrasts": [(0.550102873157, 0.193673012438, 0.0125), (0.295956878524, 0.195631167654, 0.2848),
                      (-0.254145994633, 0.192325226949, 0.3832)]},
    10: {"theta": [-2.8008219944289614, -1.3204105367628902, -0.2760036840670156, 1.7831216532657068],
         "theta_se": [0.269443680369167, 0.233059808950028, 0.225224259426299, 0.239271369368206],
         "beta": [-0.5501458926148156, -0.2959734430937982, 0.0668356824234705, 0.9064836004639161],
         "beta_se": [0.193663773048340, 0.195618440860705, 0.192958122396399, 0.197837046598880],
         "sd": 0.710078340513229, "loglik": -766.007354446862,
         "contrasts": [(0.550145892615, 0.193663773048, 0.0125), (0.295973443094, 0.195618440861, 0.2847),
                       (-0.254172449521, 0.192314549129, 0.3831)]},
}


@pytest.mark.parametrize("nagq", [1, 10])
def test_clmm_likert_equals_r(ratings, nagq):
    """clmm(attention ~ v_cond + a_cond + (1 | participant)) by Laplace (nAGQ = 1) and by
    10-node adaptive Gauss-Hermite quadrature: thresholds, coefficients, their SEs, the
    random-intercept SD and logLik equal R's within 1e-4 relative (logLik 1e-9)."""
    ref = ATTENTION[nagq]
    fit = clmm(ratings, "attention", ["v_cond", "a_cond"], "participant", levels=LEVELS, nagq=nagq)
    assert_allclose(fit.theta, ref["theta"], rtol=1e-4)
    assert_allclose(fit.beta, ref["beta"], rtol=1e-4)
    assert_allclose(fit.se(), ref["theta_se"] + ref["beta_se"], rtol=1e-4)
    assert_allclose(fit.sigma, ref["sd"], rtol=1e-4)
    assert_allclose(fit.loglik, ref["loglik"], rtol=1e-9)


@pytest.mark.parametrize("nagq", [1, 10])
def test_clmm_tukey_contrasts_equal_emmeans(ratings, nagq):
    """The Tukey-adjusted EMM contrasts of v_cond (averaged over a_cond) equal emmeans':
    estimate and SE within 1e-4, the p value as R prints it (4 decimals; emmeans' Tukey
    adjustment for pairwise contrasts is the exact studentized range, no Monte-Carlo)."""
    rep = clmm_report(ratings, "attention", ["v_cond", "a_cond"], levels=LEVELS, nagq=nagq,
                      emm_terms=["v_cond"])
    got = rep["emmeans"]["v_cond"]["contrasts"]
    assert [c["contrast"] for c in got] == ["negative - neutral", "negative - positive", "neutral - positive"]
    for c, (est, se, p) in zip(got, ATTENTION[nagq]["contrasts"]):
        assert_allclose([c["estimate"], c["se"]], [est, se], rtol=1e-4)
        assert round(c["p_adj"], 4) == p


def test_clmm_godspeed_aghq_equals_r(medians):
    """clmm(median ~ group + (1 | participant), nAGQ = 10) on the animacy medians (nine ordered
    levels with half points): thresholds, coefficients, SEs, SD, logLik and the Tukey
    contrasts equal R's within 1e-4."""
    x = medians[medians["scale"] == "animacy"]
    rep = clmm_report(x, "median", ["group"], levels={"group": GROUPS},
                      response_levels=sorted(x["median"].unique()), nagq=10)
    # R: clmm(factor(median, levels = sort(unique(median)), ordered = TRUE) ~ group + (1 | participant),
    #         data = animacy, link = "logit", nAGQ = 10, control = ctrl_g)
    assert [t["name"] for t in rep["thresholds"]] == ["1|1.5", "1.5|2", "2|2.5", "2.5|3", "3|3.5",
                                                      "3.5|4", "4|4.5", "4.5|5"]
    assert_allclose([t["estimate"] for t in rep["thresholds"]],
                    [-4.095737401772403, -3.443609660120341, -0.756052314636017, -0.170356113452339,
                     2.790538053391310, 3.596154387054487, 6.313802980894160, 7.012253341354239], rtol=1e-4)
    assert_allclose([t["se"] for t in rep["thresholds"]],
                    [0.821682608458961, 0.770183079276124, 0.653766076013532, 0.646175525212553,
                     0.706355802143062, 0.737467008780222, 0.933536746580273, 1.005076675060468], rtol=1e-4)
    coef = _by_name(rep["coefficients"])
    assert_allclose([coef[n]["estimate"] for n in ("groupgenerated_pre", "groupdesigned_post", "groupgenerated_post")],
                    [0.856103238318110, 2.434920354840572, 2.003868854954898], rtol=1e-4)
    assert_allclose([coef[n]["se"] for n in ("groupgenerated_pre", "groupdesigned_post", "groupgenerated_post")],
                    [0.507635253170136, 0.555124852961478, 0.543031643240469], rtol=1e-4)
    assert_allclose(rep["random_intercept_sd"], 2.69731944605076, rtol=1e-4)
    assert_allclose(rep["loglik"], -185.572454296997, rtol=1e-9)
    # R: summary(emmeans(m, pairwise ~ group, adjust = "tukey"))$contrasts
    got = {c["contrast"]: c for c in rep["emmeans"]["group"]["contrasts"]}
    for name, est, se, p in (("designed_pre - generated_pre", -0.856103238318, 0.507635253170, 0.3308),
                             ("designed_pre - designed_post", -2.434920354841, 0.555124852961, 0.0001),
                             ("generated_pre - designed_post", -1.578817116522, 0.524468260312, 0.0139),
                             ("designed_post - generated_post", 0.431051499886, 0.505246631910, 0.8289)):
        assert_allclose([got[name]["estimate"], got[name]["se"]], [est, se], rtol=1e-4)
        assert round(got[name]["p_adj"], 4) == p


def test_clmm_godspeed_laplace_near_r_default(medians):
    """The Laplace fit of the animacy medians is the exact Laplace optimum; R's clmm cannot
    converge its inner Newton loop tightly on this model (sigma 2.7, nine levels: with gradTol
    < 1e-6 its line search fails), and at gradTol = 1e-6 its logLik is 4.7e-5 below ours. So
    this pins R's converged-as-far-as-it-goes estimates at 2e-4 relative, and our logLik as
    at least R's."""
    x = medians[medians["scale"] == "animacy"]
    fit = clmm(x, "median", ["group"], levels={"group": GROUPS},
               response_levels=sorted(x["median"].unique()), nagq=1)
    # R: clmm(..., nAGQ = 1, control = clmm.control(method = "ucminf", grtol = 1e-12, xtol = 1e-14,
    #         maxeval = 10000, gradTol = 1e-6)): max|gradient| 2.2e-7
    assert_allclose(fit.beta, [0.851762252860847, 2.433074925342274, 1.997102742805751], rtol=2e-4)
    assert_allclose(fit.se()[-3:], [0.507367679125925, 0.555752824873876, 0.542705003606826], rtol=2e-3)
    assert -185.976512656861 <= fit.loglik < -185.976512656861 + 1e-4


def test_clmm_nagq_must_be_positive(ratings):
    """nAGQ = 0 or a non-integer is refused with a message naming nAGQ."""
    with pytest.raises(ValueError, match="nAGQ"):
        clmm(ratings, "attention", ["v_cond"], "participant", levels=LEVELS, nagq=0)
    with pytest.raises(ValueError, match="nAGQ"):
        clmm(ratings, "attention", ["v_cond"], "participant", levels=LEVELS, nagq=2.5)


def test_clmm_one_response_level_not_estimable(ratings):
    """Every answer the same: the report says "not estimable" instead of raising."""
    rep = clmm_report(ratings.assign(attention=4), "attention", ["v_cond", "a_cond"], levels=LEVELS)
    assert rep["error"].startswith("not estimable")
    assert "1 observed level" in rep["error"]


def test_clmm_singular_fit_flagged(ratings):
    """Ten participants with identical answers have no between-participant variance: the SD
    is estimated at ~0, reported as a singular fit, and the coefficients are the fixed-effects
    model's (clm) ones."""
    one = ratings[ratings["participant"] == "S0001"]
    copies = pd.concat([one.assign(participant=f"P{i}") for i in range(10)])
    rep = clmm_report(copies, "attention", ["v_cond", "a_cond"], levels=LEVELS)
    assert rep["random_intercept_sd"] < 1e-4
    assert rep["warning"].startswith("singular fit")
    fixed = clm(copies, "attention", ["v_cond", "a_cond"], levels=LEVELS)
    assert_allclose([c["estimate"] for c in rep["coefficients"]], fixed.beta, rtol=1e-5, atol=1e-6)


# ------------------------------------------------------------------------------- LMM ----
# R: m <- lmerTest::lmer(rating ~ v_cond * a_cond + (1 | participant) + (1 | animation), data = d,
#                        REML = TRUE, control = lmerControl(optimizer = "bobyqa"))
#    coef(summary(m)); as.data.frame(VarCorr(m)); REMLcrit(m)
LMM_ANIM = {
    "estimate": [0.3280836080951947, 0.1626312670348058, 0.1508484706627377, 0.1117528213636528,
                 0.1031111009608874, -0.0636881023092422, -0.0637187571984250, -0.0301772210207694,
                 -0.0130597968827888],
    "se": [0.0237765144161779, 0.0285308820411748, 0.0285980201096194, 0.0286400153332457,
           0.0285695727021865, 0.0403071958369708, 0.0404833754678427, 0.0404133147272155,
           0.0403322485058954],
    "df": [145.758074306861, 160.742292641337, 159.548666049709, 153.305022606402, 159.221969646810,
           159.397726718110, 157.741690789445, 158.697109541746, 162.467198136681],
}
LMM_NAMES = ["(Intercept)", "v_condneutral", "v_condpositive", "a_condmedium", "a_condhigh",
             "v_condneutral:a_condmedium", "v_condpositive:a_condmedium", "v_condneutral:a_condhigh",
             "v_condpositive:a_condhigh"]


def _lmm(ratings, dv):
    return lmm_report(ratings, dv, levels=LEVELS, groups=["participant", "animation"],
                      interaction=("v_cond", "a_cond"))


def test_lmm_crossed_equals_lmer(ratings):
    """rating ~ v_cond * a_cond + (1 | participant) + (1 | animation), REML: fixed effects, SEs,
    Satterthwaite df (lmerTest), the variance components and REMLcrit equal R's within 1e-4."""
    rep = _lmm(ratings, "valence_anim")
    assert [f["name"] for f in rep["fixed_effects"]] == LMM_NAMES
    assert_allclose([f["estimate"] for f in rep["fixed_effects"]], LMM_ANIM["estimate"], rtol=1e-4)
    assert_allclose([f["se"] for f in rep["fixed_effects"]], LMM_ANIM["se"], rtol=1e-4)
    assert_allclose([f["df"] for f in rep["fixed_effects"]], LMM_ANIM["df"], rtol=1e-4)
    var = {c["group"]: c["variance"] for c in rep["variance_components"]}
    assert_allclose([var["participant"], var["animation"], var["Residual"]],
                    [0.00457993290858632, 0.00318902983468759, 0.01413704017505051], rtol=1e-4)
    assert_allclose(rep["remlcrit"], -579.104770847832, rtol=1e-9)
    total = 0.00457993290858632 + 0.00318902983468759 + 0.01413704017505051   # R's components
    assert_allclose(rep["icc"]["participant"], 0.00457993290858632 / total, rtol=1e-4)
    assert_allclose(rep["icc"]["animation"], 0.00318902983468759 / total, rtol=1e-4)
    assert rep["df_method"] == "Satterthwaite" and rep["warning"] is None


def test_lmm_singular_animation_variance(ratings):
    """Without an animation effect lmer's fit is singular (animation variance 0): ours too, with
    the same fixed effects, SEs, df and participant variance, and a warning naming animation."""
    rep = _lmm(ratings, "valence")
    # R: the same call on valence: "boundary (singular) fit"
    assert_allclose([f["estimate"] for f in rep["fixed_effects"]][:3],
                    [0.32683333333331738, 0.11633333333334328, 0.15466666666667669], rtol=1e-6)
    assert_allclose([f["se"] for f in rep["fixed_effects"]][:2], [0.0196945201443205, 0.0215610614583340], rtol=1e-4)
    assert_allclose([f["df"] for f in rep["fixed_effects"]][:2], [123.520310467089, 502.000000408549], rtol=1e-4)
    var = {c["group"]: c["variance"] for c in rep["variance_components"]}
    assert_allclose(var["participant"], 0.00466303314330064, rtol=1e-4)
    assert var["animation"] < 1e-10
    assert "singular" in rep["warning"] and "animation" in rep["warning"]
    assert_allclose(rep["remlcrit"], -668.446946174239, rtol=1e-9)


def test_lmm_constant_rating_not_estimable(ratings):
    """All ratings identical: "not estimable: zero variance", not a traceback."""
    rep = _lmm(ratings.assign(valence=0.5), "valence")
    assert rep["error"] == "not estimable: zero variance (every valence rating is 0.5)"


# ------------------------------------------------------------------- two-way RM ANOVA ----
# R: s <- summary(car::Anova(lm(wide ~ 1), idata = expand.grid(v_cond, a_cond),
#                 idesign = ~ v_cond * a_cond, type = 3), multivariate = FALSE)
#    (what rstatix::anova_test(cell_means, dv, wid = participant, within = c(v_cond, a_cond)) calls)
ANOVA2 = {
    "valence": {"SSn": [0.9874038888888899, 0.5556172222222217, 0.0275122222222223],
                "SSd": [0.882996111111111, 0.740916111111111, 0.611554444444445],
                "F": [32.4290361163035, 21.7472655848728, 1.3046335476627],
                "p": [3.52131287246819e-10, 8.96551417357589e-08, 2.72425334317525e-01],
                "W": [0.676499984947273, 0.838213593895947, 0.603333488086229],
                "mauchly_p": [0.00420483615472231, 0.08452122782995591, 0.12831732671396665],
                "gg": [0.755572337458690, 0.860743416127075, 0.800455148480756],
                "gg_p": [3.20618743148150e-08, 5.55000827754978e-07, 2.77174468844203e-01],
                "hf": [0.788216528754115, 0.909958043943618, 0.911446272401836],
                "ss_subjects": 1.419274166666666, "correction": ["GG", "none", "none"]},
    "arousal": {"SSn": [0.02827555555555532, 0.69257388888888949, 0.00228888888888896],
                "SSd": [1.048485555555555, 1.824137222222222, 0.189116666666666],
                "F": [0.782071919604672, 11.010488976980607, 0.350988513850956],
                "p": [4.62220928327781e-01, 8.84097225175931e-05, 8.42891683026747e-01],
                "W": [0.915716003832129, 0.699711695938334, 0.813149113665574],
                "mauchly_p": [0.29150852564993862, 0.00674322835630594, 0.77283825947688534],
                "gg": [0.922267601047556, 0.769060212936111, 0.918298726555161],
                "gg_p": [0.453206388553614670, 0.000406638284727933, 0.827324537049154429],
                "hf": [0.982050140916173, 0.803725263178180, 1.067997392347702],
                "ss_subjects": 2.081308888888887, "correction": ["none", "GG", "none"]},
}


@pytest.mark.parametrize("dv", ["valence", "arousal"])
def test_anova2_equals_car_rstatix(ratings, dv):
    """The two-way RM ANOVA on participant cell means: SS, F, p, Mauchly W and p, GG and HF
    epsilons and GG p per effect equal car's (rstatix's engine) within 1e-6; ges is rstatix's
    SSn / (SSn + every SSd, the intercept's included); "auto" corrects exactly the effects
    with Mauchly p <= .05."""
    rep = rm_anova2(ratings, dv, levels_a=LEVELS["v_cond"], levels_b=LEVELS["a_cond"])
    ref = ANOVA2[dv]
    eff = rep["effects"]
    assert [e["effect"] for e in eff] == ["v_cond", "a_cond", "v_cond:a_cond"]
    assert rep["n"] == 30 and rep["dropped"] == []
    for key, col in (("SSn", "SSn"), ("SSd", "SSd"), ("F", "F"), ("p", "p"), ("W", "mauchly_W"),
                     ("mauchly_p", "mauchly_p"), ("gg", "gg_epsilon"), ("gg_p", "gg_p"), ("hf", "hf_epsilon")):
        assert_allclose([e[col] for e in eff], ref[key], rtol=1e-6, err_msg=key)
    assert [e["DFn"] for e in eff] == [2, 2, 4] and [e["DFd"] for e in eff] == [58, 58, 116]
    total = ref["ss_subjects"] + sum(ref["SSd"])
    assert_allclose([e["ges"] for e in eff], [s / (s + total) for s in ref["SSn"]], rtol=1e-6)
    # R: rstatix prints ges 0.213, 0.132, 0.007 for valence
    if dv == "valence":
        assert [round(e["ges"], 3) for e in eff] == [0.213, 0.132, 0.007]
    assert [e["correction"] for e in eff] == ref["correction"]
    for e in eff:
        assert e["p_used"] == (e["gg_p"] if e["correction"] == "GG" else e["p"])


def test_anova2_drops_and_names_incomplete_participants(ratings):
    """A participant without a rating in one cell is dropped from the two-way ANOVA and named."""
    gone = ratings[~((ratings["participant"] == "S0003") & (ratings["v_cond"] == "neutral")
                     & (ratings["a_cond"] == "high"))]
    rep = rm_anova2(gone, "valence", levels_a=LEVELS["v_cond"], levels_b=LEVELS["a_cond"])
    assert rep["n"] == 29
    assert [d["participant"] for d in rep["dropped"]] == ["S0003"]
    assert "neutral:high" in rep["dropped"][0]["reason"]


def test_anova2_constant_not_estimable(ratings):
    """All ratings identical: the two-way ANOVA says "not estimable: zero variance"."""
    rep = rm_anova2(ratings.assign(valence=0.3), "valence", levels_a=LEVELS["v_cond"], levels_b=LEVELS["a_cond"])
    assert rep["error"].startswith("not estimable: zero variance")


# ------------------------------------------------------------------------------ TOST ----
def _diff(medians, scale):
    w = medians[medians["scale"] == scale].pivot(index="participant", columns="group", values="median")
    return (w["generated_pre"] - w["designed_pre"]).to_numpy()


def test_tost_equals_t_tests(medians):
    """TOST with bound 0.5 on generated_pre - designed_pre medians equals R's two one-sided
    t-tests, the 90 % CI of t.test(conf.level = 0.9) and the two-sided t.test, within 1e-9."""
    r = tost_paired(_diff(medians, "anthropomorphism"), 0.5)
    # R: t.test(d, mu = -0.5, alternative = "greater"); t.test(d, mu = 0.5, alternative = "less")
    assert_allclose([r["t_lower"], r["p_lower"]], [0.545843572353336, 0.294674063167985], rtol=1e-9)
    assert_allclose([r["t_upper"], r["p_upper"]], [-4.91259215118003, 1.61709026500312e-05], rtol=1e-9)
    # R: t.test(d, conf.level = 0.9)$conf.int
    assert_allclose([r["conf_low"], r["conf_high"]], [-0.7112846083737734, -0.0887153916262267], rtol=1e-9)
    # R: t.test(d)
    dt = r["difference_test"]
    assert_allclose([dt["t"], dt["p"], dt["conf_low"], dt["conf_high"]],
                    [-2.1833742894133459, 0.0372466536342111, -0.7746915317359058, -0.0253084682640942], rtol=1e-9)
    assert r["p_tost"] == r["p_lower"] and not r["equivalent"] and not r["non_inferior"]
    a = tost_paired(_diff(medians, "animacy"), 0.5)
    # R: the same four calls on animacy
    assert_allclose([a["p_lower"], a["p_upper"], a["conf_low"], a["conf_high"]],
                    [6.64870834027383e-06, 0.0458652986603425, 0.00644937588764322, 0.49355062411235673], rtol=1e-9)
    assert a["equivalent"] and a["non_inferior"]


def test_h3_equivalence_by_scale_and_phase(medians):
    """h3_equivalence runs one TOST per scale and phase with the given bound; a wider bound can
    only make equivalence easier; a participant missing a median is dropped and named."""
    res = h3_equivalence(medians, bound=0.5)
    assert [(t["scale"], t["phase"]) for t in res["tests"]] == [
        ("animacy", "pre"), ("animacy", "post"), ("anthropomorphism", "pre"), ("anthropomorphism", "post")]
    assert all(t["bound"] == 0.5 for t in res["tests"])
    wide = h3_equivalence(medians, bound=2.0)
    assert all(t["equivalent"] for t in wide["tests"]) and wide["verdict"] == "equivalent"
    short = medians[~((medians["participant"] == "S0002") & (medians["group"] == "generated_post"))]
    res = h3_equivalence(short, bound=0.5)
    assert {(d["participant"], d["phase"]) for d in res["dropped"]} == {("S0002", "post")}
    assert [t["n"] for t in res["tests"] if t["phase"] == "post"] == [29, 29]


def test_tost_bad_bound_refused():
    """A bound that is not a positive number is refused, naming the bound."""
    with pytest.raises(ValueError, match="equivalence bound"):
        tost_paired(np.array([0.1, 0.2, 0.3]), 0)
