"""Speed of the analysis: the report of 20 participants, the statistics of 2,000, the power run,
and ``analyze`` of 2,000 participants with the mixed models.

    python bench/analysis_speed.py [--reps 500] [--jobs 2] [--no-power] [--mixedlm-participants 40]

Targets (this 2-core machine): report for 20 participants < 10 s; statistics for 2,000 simulated
participants < 60 s; ``power --participants 10,20,40,80 --reps 500`` < 5 minutes; ``analyze`` of
2,000 participants, mixed models included, < 60 s. Prints each figure with its target, and the
load average, since the machine may be shared. The mixed models are also timed alone, against
the paper's procedure in the same process, and the crossed LMM against statsmodels' ``MixedLM``
(crossed intercepts as variance components of one group) on a small study, same data.
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.anova2 import rm_anova2  # noqa: E402
from analysis.clmm import clmm_report  # noqa: E402
from analysis.data import GROUPS  # noqa: E402
from analysis.godspeed import run_godspeed, with_groups  # noqa: E402
from analysis.godspeed_items import item_models  # noqa: E402
from analysis.likert import run_likert  # noqa: E402
from analysis.lmm_contrasts import lmm_report  # noqa: E402
from analysis.lmm_fallback import lmm_by_rule  # noqa: E402
from analysis.mixed import LEVELS  # noqa: E402
from analysis.pipeline import run_analysis, run_vad  # noqa: E402
from analysis.power import run_power, unresolved_statement  # noqa: E402
from analysis.report import DEMO_STUDY, analyze  # noqa: E402
from analysis.simulate import simulate_study  # noqa: E402


def cpu() -> float:
    """CPU seconds of this process and its finished worker processes."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def line(label: str, seconds: float, cpu_seconds: float, target: float) -> None:
    verdict = "ok" if seconds < target else "OVER TARGET"
    print(f"{label:<56} {seconds:7.1f} s wall, {cpu_seconds:7.1f} s CPU   (target < {target:g} s: "
          f"{verdict}; load average now {os.getloadavg()[0]:.1f})", flush=True)


def mixed_models(big, args) -> None:
    """analyze of 2,000 participants (mixed models included), the mixed models alone against the
    paper's procedure, and the crossed LMM against statsmodels' MixedLM."""
    with tempfile.TemporaryDirectory() as tmp:
        t, c = time.perf_counter(), cpu()
        analyze(big, Path(tmp) / "big", jobs=args.jobs, progress=False)
        line("analyze of 2,000 participants (mixed models, report, figures)", time.perf_counter() - t,
             cpu() - c, 60)
    t, c = time.perf_counter(), cpu()
    run_vad(big.ratings)
    g = run_godspeed(big.godspeed, big.participants, ci="profile")
    run_likert(big.ratings, ci="profile")
    paper = time.perf_counter() - t
    t = time.perf_counter()
    parts = {}
    for label, fn in (("CLMMs (2 Likert crossed, 2 Godspeed medians)", lambda: [
            clmm_report(big.ratings, item, ["v_cond", "a_cond"], ["participant", "animation"], levels=LEVELS)
            for item in ("attention", "emotion")]
            + [clmm_report(m, "median", ["group"], levels={"group": list(GROUPS)},
                           response_levels=sorted(m["median"].unique()), nagq=10)
               for m in (pd.DataFrame(g["medians"]).query("scale == @s") for s in ("anthropomorphism", "animacy"))]),
                      ("CLMMs of the Godspeed items (2 scales, crossed)", lambda: item_models(big.godspeed)),
                      ("LMMs (3 sliders, random slopes by the fallback rule)", lambda: [
            lmm_by_rule(big.ratings.assign(participant=big.ratings["participant"].astype(str)), dv,
                        levels=LEVELS, groups=["participant", "animation"], interaction=("v_cond", "a_cond"))
            for dv in ("valence", "arousal", "dominance")]),
                      ("two-way RM ANOVAs (3 sliders)", lambda: [
            rm_anova2(big.ratings, dv, levels_a=LEVELS["v_cond"], levels_b=LEVELS["a_cond"])
            for dv in ("valence", "arousal", "dominance")])):
        t0 = time.perf_counter()
        fn()
        parts[label] = time.perf_counter() - t0
    mixed = time.perf_counter() - t
    print(f"  the paper's statistics of 2,000 participants: {paper:.1f} s; the mixed models: {mixed:.1f} s "
          f"({mixed / paper:.2f}x the paper's)", flush=True)
    for label, sec in parts.items():
        print(f"    {label:<48} {sec:6.1f} s", flush=True)
    crossed_models(big)
    if args.mixedlm_participants:
        mixedlm_comparison(args.mixedlm_participants)


def crossed_models(big) -> None:
    """Each crossed CLMM at 2,000 participants, against the one-factor model (participant
    intercept alone, Laplace) of the same data in the same process."""
    items = with_groups(big.godspeed)
    fits = [("attention", big.ratings, "attention", ["v_cond", "a_cond"], "animation", LEVELS, [1, 2, 3, 4, 5])]
    for scale in ("anthropomorphism", "animacy"):
        rows = items[items["scale"] == scale]
        fits.append((f"{scale} items", rows, "score", ["group"], "item", {"group": list(GROUPS)},
                     sorted(rows["score"].unique())))
    for label, df, response, terms, second, levels, rl in fits:
        t0, c0 = time.perf_counter(), cpu()
        crossed = clmm_report(df, response, terms, ["participant", second], levels=levels, response_levels=rl)
        t_crossed, c_crossed = time.perf_counter() - t0, cpu() - c0
        t0 = time.perf_counter()
        clmm_report(df, response, terms, "participant", levels=levels, response_levels=rl)
        t_one = time.perf_counter() - t0
        print(f"    crossed CLMM {label} + (1 | {second}), {len(df)} rows: {t_crossed:.1f} s wall "
              f"({c_crossed:.1f} s CPU, {crossed['iterations']} BFGS iterations); participant intercept "
              f"alone {t_one:.1f} s ({t_crossed / t_one:.2f}x); load average now {os.getloadavg()[0]:.1f}",
              flush=True)


def mixedlm_comparison(n: int) -> None:
    """The crossed LMM of valence on n simulated participants: analysis.lmm against statsmodels'
    MixedLM (crossed intercepts as variance components of one group), same data."""
    small = simulate_study(n, seed=2).ratings
    # categories in the paper's order, so that patsy's treatment coding has lme4's columns
    small = small.assign(one=1, **{f: pd.Categorical(small[f], categories=LEVELS[f]) for f in LEVELS})
    t0 = time.perf_counter()
    ours = lmm_report(small, "valence", levels=LEVELS, groups=["participant", "animation"],
                      interaction=("v_cond", "a_cond"))
    t_ours = time.perf_counter() - t0
    import statsmodels.formula.api as smf
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")    # its convergence warnings: reported below
        sm = smf.mixedlm("valence ~ v_cond * a_cond", small, groups="one", re_formula="0",
                         vc_formula={"participant": "0 + C(participant)", "animation": "0 + C(animation)"}
                         ).fit(reml=True)
    t_sm = time.perf_counter() - t0
    diff = float(np.max(np.abs(np.asarray(sm.fe_params) - [f["estimate"] for f in ours["fixed_effects"]])))
    var = {c["group"]: c["variance"] for c in ours["variance_components"]}
    print(f"  crossed LMM, {n} participants ({len(small)} trials): analysis.lmm {t_ours:.2f} s (with "
          f"Satterthwaite df), statsmodels MixedLM {t_sm:.2f} s ({t_sm / t_ours:.0f}x; converged: "
          f"{sm.converged}); max |fixed-effect difference| {diff:.2g}; variances (participant, "
          f"animation, residual): ours {var['participant']:.5g}, {var['animation']:.3g}, {var['Residual']:.5g}; "
          f"MixedLM {sm.vcomp[1]:.5g}, {sm.vcomp[0]:.3g}, {sm.scale:.5g}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=500, help="power replicates per N (default 500)")
    parser.add_argument("--jobs", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--no-power", action="store_true", help="skip the power run")
    parser.add_argument("--mixedlm-participants", type=int, default=40,
                        help="participants of the LMM comparison with statsmodels MixedLM (default 40; 0 skips)")
    args = parser.parse_args()
    print(f"load average at start: {', '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"({os.cpu_count()} cores)", flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        t, c = time.perf_counter(), cpu()
        paths = analyze(DEMO_STUDY, Path(tmp) / "report", jobs=args.jobs, progress=True)
        n_fig = len(list(paths["figures"].glob("*.png")))
        line(f"report of 20 participants (statistics, {n_fig} figures)", time.perf_counter() - t, cpu() - c, 10)

    t = time.perf_counter()
    big = simulate_study(2000, seed=1)
    print(f"(simulating 2,000 participants took {time.perf_counter() - t:.1f} s; not part of the target)")
    t, c = time.perf_counter(), cpu()
    run_analysis(big)
    line("statistics of 2,000 simulated participants", time.perf_counter() - t, cpu() - c, 60)

    mixed_models(big, args)

    if not args.no_power:
        t, c = time.perf_counter(), cpu()
        result = run_power([10, 20, 40, 80], args.reps, jobs=args.jobs)
        line(f"power: N = 10, 20, 40, 80 x {args.reps} studies", time.perf_counter() - t, cpu() - c, 300)
        print(unresolved_statement(result))
    print(f"load average at end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
