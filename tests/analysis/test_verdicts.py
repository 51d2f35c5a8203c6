"""Verdicts of H1, H2 and H3: one of four words, and "not tested" wherever a test did not run."""
from __future__ import annotations

from itertools import product

from analysis.hypotheses import (H3_PAIRS, VERDICTS, contrast_label, h3, lmm_hypothesis, overall_verdict,
                                 vad_hypotheses)

H1_KINDS = ("supported", "contradicted", "unresolved", "not tested")
H3_KINDS = ("no difference detected", "difference detected", "not tested")


def _expected(kinds: tuple[str, ...], good: str, bad: str) -> str:
    """The rule of docs/results-schema.md, case by case."""
    tested = [k for k in kinds if k != "not tested"]
    if not tested:
        return "not tested"
    if kinds.count(good) == len(kinds):
        return "supported"
    if good in kinds:
        return "partly supported"
    if bad in kinds or len(tested) == len(kinds):
        return "not supported"
    return "not tested"          # some untested, the tested ones inconclusive


def test_h1_h2_verdict_of_every_combination():
    """Each of the 64 combinations of three contrast verdicts gives the stated overall verdict,
    always one of the four words, and every word occurs."""
    seen = set()
    for kinds in product(H1_KINDS, repeat=3):
        got = overall_verdict(list(kinds))
        assert got == _expected(kinds, "supported", "contradicted"), kinds
        seen.add(got)
    assert seen == set(VERDICTS)


def test_h3_verdict_of_every_combination():
    """Each of the 81 combinations of the four H3 contrasts (no difference detected is as H3
    predicts) gives the stated verdict; "supported" needs all four tested."""
    seen = set()
    for kinds in product(H3_KINDS, repeat=4):
        got = overall_verdict(list(kinds))
        assert got == _expected(kinds, "no difference detected", "difference detected"), kinds
        seen.add(got)
    assert seen == set(VERDICTS)


def test_anchor_cases():
    """A few cases written out: all as predicted; one untested; the post hoc tests skipped."""
    assert overall_verdict(["supported"] * 3) == "supported"
    assert overall_verdict(["supported", "supported", "not tested"]) == "partly supported"
    assert overall_verdict(["not tested"] * 3) == "not tested"
    assert overall_verdict(["unresolved"] * 3) == "not supported"
    assert overall_verdict(["unresolved", "not tested", "not tested"]) == "not tested"
    assert overall_verdict(["contradicted", "not tested", "not tested"]) == "not supported"


def _analysis(run: bool, reason: str = "normality violated at positive (p = .01): no post hoc tests") -> dict:
    tests = [{"group1": a, "group2": b, "t": -4.0, "df": 19, "p": 0.001, "p_adj": 0.003, "estimate": -0.1,
              "d_z": 0.9} for a, b in (("negative", "neutral"), ("negative", "positive"), ("neutral", "positive"),
                                       ("low", "medium"), ("low", "high"), ("medium", "high"))]
    return {"posthoc_run": run, "posthoc_reason": reason, "posthoc": tests if run else []}


def test_skipped_post_hoc_tests_read_not_tested():
    """When the normality rule skipped the post hoc tests (real effects or not), H1 and H2 read
    "not tested" with the reason, not "not supported"."""
    analyses = {"valence~v_cond": _analysis(False), "arousal~a_cond": _analysis(True)}
    hyp = vad_hypotheses(analyses)
    assert hyp["H1"]["verdict"] == "not tested"
    assert "normality violated" in hyp["H1"]["statement"]
    assert hyp["H2"]["verdict"] == "supported"


def test_h3_statement_names_every_untested_contrast():
    """A scale whose group model did not run gives two "not tested" contrasts, each named
    (never "None"), and H3 is not "supported" on the other scale alone."""
    contrasts = [{"level1": a, "level2": b, "contrast": f"{a} - {b}", "z": 0.3, "p_adj": 0.9}
                 for a, b in (("designed_pre", "generated_pre"), ("designed_post", "generated_post"))]
    res = h3({"anthropomorphism": {"group": {"error": "not estimable: no medians"}},
              "animacy": {"group": {"contrasts": contrasts}}})
    assert res["verdict"] == "partly supported"
    assert "None" not in res["statement"]
    for pair in H3_PAIRS:
        assert f"anthropomorphism {contrast_label(pair)}: not tested (not estimable: no medians)" in res["statement"]


def test_lmm_hypothesis_without_a_model_is_not_tested():
    """An LMM that could not be fitted leaves H1 "not tested", with the model's error as reason."""
    res = lmm_hypothesis("H1", {"formula": "valence ~ v_cond * a_cond", "error": "not estimable: zero variance"})
    assert res["verdict"] == "not tested"
    assert all(c["reason"] == "not estimable: zero variance" for c in res["contrasts"])
