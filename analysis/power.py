"""Power of the paper's Part B analysis to support each contrast of H1 and H2, by simulation.

For each number of participants N and each replicate, a study is simulated with the paper's
effects (``analysis.simulate``) and analysed exactly as the paper's rule does it
(``analysis.pipeline.run_vad``: repeated-measures ANOVA, Shapiro-Wilk gate, Bonferroni paired
t-tests). A contrast is *supported* when its adjusted p < .05 in the predicted direction; the
power is the share of replicates that support it (with a Wilson 95 % interval). Replicates run
on every core (``multiprocessing``), each seeded from (seed, N, replicate), so the result does
not depend on the number of jobs.
"""
from __future__ import annotations

import json
import math
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
from scipy import stats

from analysis.aggregate import FACTORS as FACTOR_LEVELS
from analysis.data import RATINGS
from analysis.hypotheses import H1, H2
from analysis.pipeline import run_vad
from analysis.posthoc import paired_t_matrix
from analysis.simulate import PAPER_N, SimulationConfig, fit_components, simulate_ratings
from analysis.tables import Table
from generator.progress import progress_bar

SCHEMA_VERSION = "power/1"
TARGET_POWER = 0.8
# Contrasts the paper's 20 participants left unresolved (Bonferroni p > .05).
PAPER_UNRESOLVED = (("H1", "neutral", "positive"), ("H2", "low", "medium"))
CONTRASTS = [(name, dv, factor, lo, hi) for name, (dv, factor, pairs) in (("H1", H1), ("H2", H2))
             for lo, hi in pairs]

_worker: dict = {}


def _init(config: SimulationConfig) -> None:
    _worker["config"] = config
    _worker["components"] = {r: fit_components(config, r) for r in RATINGS}


def _replicate(task: tuple[int, int, int]) -> tuple[int, list[str]]:
    """One simulated study of ``n`` participants, analysed: the verdict of each contrast."""
    seed, n, rep = task
    rng = np.random.default_rng(np.random.SeedSequence([seed, n, rep]))
    ratings = simulate_ratings(n, rng, _worker["config"], _worker["components"], likert=False)
    hyp = run_vad(ratings)["hypotheses"]
    verdicts = [c["verdict"] for name in ("H1", "H2") for c in hyp[name]["contrasts"]]
    # The same contrasts by the Bonferroni paired t-test alone (no ANOVA or normality gate).
    pcode = ratings["participant"].factorize()[0]
    for name, dv, factor, lo, hi in CONTRASTS:
        levels = list(FACTOR_LEVELS[factor])
        cell = pcode * len(levels) + ratings[factor].map({lv: i for i, lv in enumerate(levels)}).to_numpy()
        size = (pcode.max() + 1) * len(levels)
        wide = (np.bincount(cell, ratings[dv].to_numpy(), size) / np.bincount(cell, minlength=size))
        tests = {(r["group1"], r["group2"]): r
                 for r in paired_t_matrix(wide.reshape(-1, len(levels)), levels, with_dz=False)}
        t = tests[(lo, hi)]
        verdicts.append("supported" if t["p_adj"] < 0.05 and t["estimate"] < 0 else "not")
    return n, verdicts


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval for a proportion k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    if k in (0, n):  # the closed-form limits, exactly 0 or 1 at the boundary
        edge = 1 / (1 + z * z / n)
        return (0.0, 1 - edge) if k == 0 else (edge, 1.0)
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def analytic_n(dz: float, alpha: float, power: float = TARGET_POWER) -> int:
    """Smallest n for a two-sided paired t-test of standardised effect ``dz`` at ``alpha`` to
    reach ``power`` (noncentral t; the ANOVA and normality gates are ignored)."""
    for n in range(3, 100000):
        crit = stats.t.ppf(1 - alpha / 2, n - 1)
        nc = dz * math.sqrt(n)
        achieved = stats.nct.sf(crit, n - 1, nc) + stats.nct.cdf(-crit, n - 1, nc)
        if achieved >= power:
            return n
    raise ValueError(f"effect size {dz} too small for n < 100000")


def _interpolated_n(ns: list[int], power: list[float], target: float = TARGET_POWER) -> float | None:
    """N where the simulated power curve crosses ``target`` (linear in log N between grid
    points); None when it never does within the grid."""
    for (n0, p0), (n1, p1) in zip(zip(ns, power), zip(ns[1:], power[1:])):
        if p0 >= target:
            return float(n0)
        if p1 >= target:
            f = (target - p0) / (p1 - p0)
            return float(math.exp(math.log(n0) + f * (math.log(n1) - math.log(n0))))
    return float(ns[0]) if power and power[0] >= target else None


def run_power(participants: list[int], reps: int, *, seed: int = 0, jobs: int | None = None,
              config: SimulationConfig | None = None, progress: bool = True) -> dict:
    """Simulated power for each contrast of H1 and H2 at each N (see the module docstring)."""
    if reps < 1:
        raise ValueError(f"reps must be at least 1, got {reps}")
    if not participants or min(participants) < 3:
        raise ValueError(f"participants must be numbers >= 3 (the ANOVA needs 3), got {participants}")
    config = config or SimulationConfig()
    ns = sorted(set(int(n) for n in participants))
    jobs = jobs or mp.cpu_count()
    tasks = [(seed, n, r) for n in ns for r in range(reps)]
    counts = {n: [dict() for _ in range(2 * len(CONTRASTS))] for n in ns}
    started = time.perf_counter()
    bar = progress_bar(total=len(tasks), desc="power: simulated studies", unit="study", disable=not progress)
    if jobs == 1:
        _init(config)
        results = map(_replicate, tasks)
        pool = None
    else:
        pool = mp.get_context("fork").Pool(jobs, initializer=_init, initargs=(config,))
        results = pool.imap_unordered(_replicate, tasks, chunksize=max(1, min(25, reps // 4)))
    try:
        for n, verdicts in results:
            for c, v in zip(counts[n], verdicts):
                c[v] = c.get(v, 0) + 1
            bar.update()
    finally:
        bar.close()
        if pool is not None:
            pool.close()
            pool.join()
    elapsed = time.perf_counter() - started
    return _summarise(ns, reps, seed, jobs, config, counts, elapsed)


def _summarise(ns, reps, seed, jobs, config, counts, elapsed) -> dict:
    alpha_pair = 0.05 / 3  # Bonferroni over the three pairs
    contrasts = []
    for j, (name, dv, factor, lo, hi) in enumerate(CONTRASTS):
        levels = {"v_cond": ("negative", "neutral", "positive"), "a_cond": ("low", "medium", "high")}[factor]
        i0, i1 = levels.index(lo), levels.index(hi)
        paper_t = config.paired_t.get(dv, {}).get(factor, {}).get((i0, i1))
        dz = abs(paper_t) / math.sqrt(config.paper_n) if paper_t is not None else None
        power = [counts[n][j].get("supported", 0) / reps for n in ns]
        t_only = [counts[n][j + len(CONTRASTS)].get("supported", 0) / reps for n in ns]
        contrasts.append({
            "hypothesis": name, "dv": dv, "factor": factor, "lower": lo, "higher": hi,
            "paper_t": paper_t, "paper_dz": dz,
            "paper_unresolved": (name, lo, hi) in PAPER_UNRESOLVED,
            "power": {str(n): p for n, p in zip(ns, power)},
            "power_ci": {str(n): list(wilson(counts[n][j].get("supported", 0), reps)) for n in ns},
            "verdicts": {str(n): dict(sorted(counts[n][j].items())) for n in ns},
            "power_t_test_only": {str(n): p for n, p in zip(ns, t_only)},
            "n_for_80_simulated": _interpolated_n(ns, power),
            "n_for_80_paired_t": analytic_n(dz, alpha_pair) if dz else None,
        })
    return {"schema_version": SCHEMA_VERSION, "simulated": True, "participants": ns, "reps": reps,
            "seed": seed, "jobs": jobs, "elapsed_s": elapsed, "target_power": TARGET_POWER,
            "paper_n": PAPER_N, "contrasts": contrasts,
            "rule": "supported = the paper's rule runs the post hoc test (significant ANOVA, "
                    "Shapiro-Wilk not violated) and the Bonferroni-adjusted paired t-test is "
                    "significant (p < .05) in the predicted direction"}


def unresolved_statement(result: dict) -> str:
    """How many participants the paper's unresolved contrasts need, in one paragraph."""
    parts = []
    ns = result["participants"]
    for c in result["contrasts"]:
        if not c["paper_unresolved"]:
            continue
        label = f"{c['dv']} {c['lower']} < {c['higher']} ({c['hypothesis']})"
        sim = c["n_for_80_simulated"]
        grid = ", ".join(f"{p:.2f} at N = {n}" for n, p in c["power"].items())
        if sim is None:
            sim_txt = f"80 % power is not reached within N = {ns[-1]}"
        elif c["power"][str(ns[0])] >= TARGET_POWER:
            sim_txt = f"80 % power is reached already at the smallest N simulated ({ns[0]})"
        else:
            sim_txt = f"about {math.ceil(sim)} participants reach 80 % power in simulation"
        t_only = ", ".join(f"{p:.2f}" for p in c["power_t_test_only"].values())
        skipped = c["verdicts"][str(ns[-1])].get("not tested", 0) / result["reps"]
        parts.append(f"{label}: power {grid}; {sim_txt}. The Bonferroni t-test alone, without "
                     f"the ANOVA and Shapiro-Wilk gates, has power {t_only} at the same N, and "
                     f"needs {c['n_for_80_paired_t']} participants by the noncentral t "
                     f"(paper's d_z = {c['paper_dz']:.3f}, alpha = .05/3). At N = {ns[-1]} the "
                     f"rule skipped this post hoc test in {skipped:.0%} of the studies "
                     f"(normality rejected at some level), which caps its power below "
                     f"{1 - skipped:.2f}")
    return ("Under the paper's effect sizes, with the paper's decision rule: " + ". ".join(parts)
            + f". ({result['reps']} simulated studies per N, seed {result['seed']}.)")


def power_table(result: dict) -> Table:
    ns = result["participants"]
    rows, raw = [], []
    for c in result["contrasts"]:
        label = f"{c['lower']} < {c['higher']}"
        rows.append([c["hypothesis"], c["dv"], c["factor"], label]
                    + [f"{c['power'][str(n)]:.2f}" for n in ns]
                    + [str(math.ceil(c["n_for_80_simulated"])) if c["n_for_80_simulated"] else f"> {ns[-1]}",
                       str(c["n_for_80_paired_t"] or "—")])
        raw.append({"hypothesis": c["hypothesis"], "dv": c["dv"], "factor": c["factor"],
                    "lower": c["lower"], "higher": c["higher"], "paper_t": c["paper_t"],
                    **{f"power_n{n}": c["power"][str(n)] for n in ns},
                    **{f"ci_low_n{n}": c["power_ci"][str(n)][0] for n in ns},
                    **{f"ci_high_n{n}": c["power_ci"][str(n)][1] for n in ns},
                    "n_for_80_simulated": c["n_for_80_simulated"],
                    "n_for_80_paired_t": c["n_for_80_paired_t"]})
    return Table("power", "Simulated power to support each contrast of H1 and H2",
                 ["Hyp.", "DV", "IV", "Contrast"] + [f"N = {n}" for n in ns] + ["N for 80 % (sim.)", "N for 80 % (t-test)"],
                 rows, raw, note=f"{result['reps']} simulated studies per N with the paper's effect "
                 f"sizes; {result['rule']}.")


def power_figure(result: dict, path: Path) -> Path:
    """Power curves with Wilson intervals, one line per contrast."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ns = result["participants"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.4), sharey=True)
    for ax, name in zip(axes, ("H1", "H2")):
        for c in (c for c in result["contrasts"] if c["hypothesis"] == name):
            p = [c["power"][str(n)] for n in ns]
            lo = [c["power_ci"][str(n)][0] for n in ns]
            hi = [c["power_ci"][str(n)][1] for n in ns]
            style = "-" if not c["paper_unresolved"] else "--"
            line, = ax.plot(ns, p, style, marker="o", label=f"{c['lower']} < {c['higher']}"
                            + (" (unresolved at N = 20)" if c["paper_unresolved"] else ""))
            ax.fill_between(ns, lo, hi, color=line.get_color(), alpha=0.15, linewidth=0)
        ax.axhline(TARGET_POWER, color="0.5", lw=0.8, ls=":")
        ax.axvline(PAPER_N, color="0.7", lw=0.8)
        ax.text(PAPER_N, 0.02, " the paper's N", fontsize=7, color="0.45")
        ax.set_xscale("log")
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.minorticks_off()
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("participants (N)")
        ax.set_title(f"{name}: {'valence by v_cond' if name == 'H1' else 'arousal by a_cond'}")
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.17), frameon=False)
        ax.grid(alpha=0.25)
    axes[0].set_ylabel("power (share of studies supporting)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


def write_power(result: dict, out: str | Path) -> list[Path]:
    """power.json, power.csv, power.tex, power.md and power.png in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table = power_table(result)
    files = {"power.json": json.dumps(result, indent=2) + "\n", "power.csv": table.to_csv(),
             "power.tex": table.to_latex(),
             "power.md": "# Power of the Part B analysis (simulated data)\n\n"
                         + unresolved_statement(result) + "\n\n" + table.to_markdown()
                         + "\n![power](power.png)\n"}
    written = []
    for name, text in files.items():
        (out / name).write_text(text, encoding="utf-8")
        written.append(out / name)
    written.append(power_figure(result, out / "power.png"))
    return written
