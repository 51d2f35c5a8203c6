"""The report's figures (matplotlib, Agg), drawn from the tidy data and the results dict.

- ``likert_bars``: diverging stacked percentage bars (as R's ``likert`` package): Godspeed items
  and per-participant scale medians per group; Attention and Emotion per v_cond and per a_cond.
- ``anova_boxplot``: each participant's mean per level, box, points, a line per participant, and
  brackets with the Bonferroni-adjusted p of each post hoc pair (or why none were run).
- ``qq_plot``: normal QQ plot per level with the line through the quartiles (as R's ``qqline``)
  and the Shapiro-Wilk result.
- ``probabilities_plot``: an ordinal model's predicted probability of each response per level,
  with 95 % Wald intervals (delta method SEs from the results).
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.colors import LinearSegmentedColormap  # noqa: E402
from scipy import stats  # noqa: E402

from analysis.data import GODSPEED_ITEMS, GROUPS, LIKERT_ITEMS  # noqa: E402
from analysis.tables import apa_p, stars  # noqa: E402

plt.rcParams.update({"font.size": 9, "axes.spines.top": False, "axes.spines.right": False,
                     "axes.titlesize": 10, "figure.dpi": 100})
# Brown-to-teal diverging palette, as R's likert package (BrBG).
DIVERGING = LinearSegmentedColormap.from_list("brbg", ["#a6611a", "#dfc27d", "#e8e8e8", "#80cdc1", "#018571"])
LEVEL_COLOURS = ["#4c72b0", "#dd8452", "#55a868", "#c44e52"]
MIDPOINT = 3.0  # the neutral answer of a 5-point item
LINE_THRESHOLD = 150  # participants above which a boxplot draws a sample of their lines
DPI = 300             # PNG resolution (print); SVG and PDF are written beside it
SCREEN_DPI = 130      # the on-screen size of the HTML report's images: inches x 130 px
ITEM_LABELS = {  # semantic differentials: left word / right word
    "fake_natural": "Fake / Natural", "machinelike_humanlike": "Machinelike / Humanlike",
    "unconscious_conscious": "Unconscious / Conscious", "artificial_lifelike": "Artificial / Lifelike",
    "rigid_elegant": "Moving rigidly / Moving elegantly", "dead_alive": "Dead / Alive",
    "stagnant_lively": "Stagnant / Lively", "mechanical_organic": "Mechanical / Organic",
    "inert_interactive": "Inert / Interactive", "apathetic_responsive": "Apathetic / Responsive",
}
LIKERT_LABELS = {"attention": "“The robot's behaviour draws my attention”",
                 "emotion": "“The robot's expression was emotional”"}
AGREE = ("Strongly disagree", "Disagree", "Neither", "Agree", "Strongly agree")


def _pretty(level: str) -> str:
    return level.replace("_", " ")


def _diverging_rows(ax: plt.Axes, table: pd.DataFrame, legend_labels: list[str] | None = None) -> None:
    """Draw one centred stacked bar per row of ``table`` (rows: labels, columns: response values,
    cells: percentages). Responses below the midpoint go left, above go right, the midpoint is
    split; the share low / high is written at each end."""
    responses = [float(c) for c in table.columns]
    colours = [DIVERGING((r - 1) / 4) for r in responses]
    y = np.arange(len(table))[::-1]
    for yi, (_, row) in zip(y, table.iterrows()):
        pct = row.to_numpy(dtype=float)
        left = -(pct[np.array(responses) < MIDPOINT].sum() + pct[np.array(responses) == MIDPOINT].sum() / 2)
        for r, p, c in zip(responses, pct, colours):
            if p <= 0:
                continue
            ax.barh(yi, p, left=left, color=c, edgecolor="white", linewidth=0.5, height=0.72)
            if p >= 7:
                ax.text(left + p / 2, yi, f"{p:.0f}", ha="center", va="center", fontsize=7,
                        color="white" if abs(r - MIDPOINT) >= 1.5 else "0.15")
            left += p
        low = pct[np.array(responses) < MIDPOINT].sum()
        high = pct[np.array(responses) > MIDPOINT].sum()
        ax.text(-118, yi, f"{low:.0f}%", ha="left", va="center", fontsize=7, color="#a6611a")
        ax.text(118, yi, f"{high:.0f}%", ha="right", va="center", fontsize=7, color="#018571")
    ax.set_yticks(y, [str(i) for i in table.index])
    ax.axvline(0, color="0.4", lw=0.6)
    ax.set_xlim(-118, 118)
    ax.set_xticks([-100, -50, 0, 50, 100], ["100", "50", "0", "50", "100"])
    ax.tick_params(axis="y", length=0)
    ax.spines["left"].set_visible(False)
    if legend_labels is not None:
        handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colours]
        ax.figure.legend(handles, legend_labels, ncol=len(handles), loc="lower center", fontsize=7,
                         frameon=False, handlelength=1, columnspacing=1)


def _percent_table(values: pd.Series, by: pd.Series, order: list[str], responses: list) -> pd.DataFrame:
    counts = pd.crosstab(by, values).reindex(index=order, columns=responses, fill_value=0)
    return counts.div(counts.sum(axis=1).replace(0, np.nan), axis=0).fillna(0) * 100


def godspeed_bars(godspeed: pd.DataFrame, medians: list[dict], scale: str) -> plt.Figure:
    """One panel per item of ``scale`` and one for each participant's scale median; a bar per
    group (designed/generated x pre/post)."""
    g = godspeed[godspeed["scale"] == scale].copy()
    g["group"] = np.where(g["set"] == "designed", "designed", "generated") + \
        np.where(g["part"] == "A", "_pre", "_post")
    items = list(GODSPEED_ITEMS[scale])
    med = pd.DataFrame([m for m in medians if m["scale"] == scale])
    med_levels = sorted(med["median"].unique()) if len(med) else [1, 2, 3, 4, 5]
    panels = len(items) + 1
    fig, axes = plt.subplots(panels, 1, figsize=(7.2, 1.05 * panels + 0.9), sharex=True)
    labels = [_pretty(x) for x in GROUPS]
    for ax, item in zip(axes, items):
        gi = g[g["item"] == item]
        tab = _percent_table(gi["score"], gi["group"], list(GROUPS), [1, 2, 3, 4, 5])
        tab.index = labels
        _diverging_rows(ax, tab)
        ax.set_title(ITEM_LABELS[item], loc="left", fontsize=8.5)
    ax = axes[-1]
    if len(med):
        tab = _percent_table(med["median"], med["group"], list(GROUPS), med_levels)
        tab.index = labels
        _diverging_rows(ax, tab, [f"{v:g}" for v in med_levels])
    ax.set_title(f"{scale.capitalize()}: each participant's median of the {len(items)} items",
                 loc="left", fontsize=8.5, fontweight="bold")
    fig.suptitle(f"Godspeed {scale}: % of responses per group\n(1 = left word, 5 = right word; "
                 "left of 0: below 3, right of 0: above 3)", x=0.01, ha="left", fontsize=9.5)
    # fixed margins: tight_layout would measure every percentage label (slow, same result)
    fig.subplots_adjust(left=0.17, right=0.98, top=1 - 0.75 / fig.get_figheight(),
                        bottom=0.75 / fig.get_figheight(), hspace=0.55)
    return fig


def likert_bars(ratings: pd.DataFrame, item: str) -> plt.Figure:
    """Attention or Emotion: one bar per level of v_cond and of a_cond."""
    fig, axes = plt.subplots(2, 1, figsize=(7.2, 3.4), sharex=True)
    for ax, (factor, levels) in zip(axes, (("v_cond", ("negative", "neutral", "positive")),
                                           ("a_cond", ("low", "medium", "high")))):
        tab = _percent_table(ratings[item], ratings[factor], list(levels), [1, 2, 3, 4, 5])
        tab.index = [f"{factor} = {lv}" for lv in levels]
        _diverging_rows(ax, tab, list(AGREE) if factor == "a_cond" else None)
    fig.suptitle(f"{item.capitalize()}: {LIKERT_LABELS[item]} (% of trials)", x=0.01, ha="left",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def _wide(analysis: dict, means: list[dict]) -> pd.DataFrame:
    """Participants x levels of the means the ANOVA used (its complete cases)."""
    dv, factor = analysis["rating"], analysis["factor"]
    df = pd.DataFrame([m for m in means if m["factor"] == factor])
    wide = df.pivot(index="participant", columns="level", values=dv)
    return wide.reindex(index=analysis["participants"], columns=analysis["levels"])


def anova_label(anova: dict) -> str:
    """F(df1, df2) = F, p (APA), generalised eta squared, as the paper writes them; or why
    the ANOVA is not estimable."""
    if not anova.get("estimable", True):
        return f"ANOVA not estimable: {anova['reason']}"
    df1, df2 = anova["df1_used"], anova["df2_used"]
    dfs = f"{df1:.0f}, {df2:.0f}" if anova["correction"] == "none" else f"{df1:.2f}, {df2:.2f}"
    gg = ", GG-corrected" if anova["correction"] != "none" else ""
    return f"F({dfs}) = {anova['F']:.2f}, {apa_p(anova['p_used'])}, η²G = {anova['ges']:.2f}{gg}"


def bracket_levels(pairs: list[tuple[int, int]]) -> list[int]:
    """The stacking level of each bracket: the short ones lowest, each at the lowest level
    where it overlaps no other (brackets of neighbouring pairs share a level, inset so that
    they do not touch), so no bracket's line runs through the label of one below it."""
    order = sorted(range(len(pairs)), key=lambda k: (pairs[k][1] - pairs[k][0], pairs[k][0]))
    taken: dict[int, list[tuple[float, float]]] = {}
    out = [0] * len(pairs)
    for k in order:
        lo, hi = sorted(pairs[k])
        level = 0
        while any(lo < b and a < hi for a, b in taken.get(level, [])):
            level += 1
        taken.setdefault(level, []).append((lo, hi))
        out[k] = level
    return out


def line_sample(ids: list[str], threshold: int = LINE_THRESHOLD, seed: int = 0) -> np.ndarray:
    """Rows whose per-participant line and points a boxplot draws: all of them up to
    ``threshold`` participants, above it a seeded random sample of ``threshold`` (a grey mass of
    2,000 lines shows nothing); sorted row indices."""
    n = len(ids)
    if n <= threshold:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, threshold, replace=False))


def sample_note(n: int, threshold: int = LINE_THRESHOLD) -> str:
    """What the boxplot's lines and points show, for its caption."""
    if n <= threshold:
        return f"lines and points: all {n} participants"
    return (f"lines and points: a random sample of {threshold} of the {n:,} participants (seed 0); "
            f"boxes: all {n:,}")


def anova_boxplot(analysis: dict, means: list[dict], threshold: int = LINE_THRESHOLD) -> plt.Figure:
    """Box and points per level, a line per participant (a sample above ``threshold``
    participants), brackets for the post hoc pairs."""
    wide = _wide(analysis, means)
    levels = analysis["levels"]
    x = wide.to_numpy(dtype=float)
    shown = line_sample(list(wide.index), threshold)
    xs = x[shown]
    fig, ax = plt.subplots(figsize=(4.6, 4.2))
    pos = np.arange(len(levels))
    for row in xs:
        ax.plot(pos, row, color="0.75", lw=0.6, zorder=1)
    ax.boxplot([c[~np.isnan(c)] for c in x.T], positions=pos, widths=0.5, showfliers=False,
               patch_artist=True, zorder=2, medianprops={"color": "black"},
               boxprops={"facecolor": "none", "edgecolor": "0.2"})
    rng = np.random.default_rng(0)  # fixed jitter: the figure is reproducible
    flagged = {(o["participant"], o["level"]): o["is_extreme"] for o in analysis["outliers"]}
    shown_ids = [wide.index[i] for i in shown]
    for j, lv in enumerate(levels):
        jitter = rng.uniform(-0.08, 0.08, len(xs))
        ax.scatter(pos[j] + jitter, xs[:, j], s=16, color=LEVEL_COLOURS[j], alpha=0.85, zorder=3,
                   edgecolor="white", linewidth=0.4)
        for i, pid in enumerate(shown_ids):
            if (pid, lv) in flagged:
                ax.scatter(pos[j] + jitter[i], xs[i, j], s=60, facecolor="none", zorder=4,
                           edgecolor="red" if flagged[pid, lv] else "0.3", linewidth=0.9)
    top = np.nanmax(x) if x.size else 1.0
    bottom = min(0, np.nanmin(x) - 0.05) if x.size else 0
    # bracket spacing in units of the drawn y range (not of the data's spread): a label's
    # height is a fixed share of the axes, so the gap above it must be too
    unit = max(top - bottom, 0.1)
    step, leg, levels_used = 0.09 * unit, 0.02 * unit, 0
    if analysis["posthoc_run"]:
        pairs = [(levels.index(t["group1"]), levels.index(t["group2"])) for t in analysis["posthoc"]]
        stack = bracket_levels(pairs)
        for t, (i, j), level in zip(analysis["posthoc"], pairs, stack):
            h = top + 0.05 * unit + step * level
            a, b = i + 0.04, j - 0.04           # inset: neighbouring brackets do not touch
            ax.plot([a, a, b, b], [h - leg, h, h, h - leg], color="0.2", lw=0.8, gid="bracket")
            ax.text((i + j) / 2, h + 0.005 * unit, f"{apa_p(t['p_adj'])} {stars(t['p_adj']) or 'ns'}",
                    ha="center", va="bottom", fontsize=7.5, gid="bracket-label")
        levels_used = max(stack, default=-1) + 1
        note = "brackets: Bonferroni-adjusted paired t-tests"
    else:
        note = "no post hoc tests: " + analysis["posthoc_reason"].split(":")[0]
    ax.set_ylim(bottom, top + 0.05 * unit + step * levels_used + 0.04 * unit)
    ax.set_xticks(pos, [lv.capitalize() for lv in levels])
    ax.set_xlabel(analysis["factor"])
    ax.set_ylabel(f"{analysis['rating']} (each participant's mean)")
    ax.set_title(f"{analysis['rating'].capitalize()} by {analysis['factor']}\n"
                 f"{anova_label(analysis['anova'])}", fontsize=9)
    ax.text(0.0, -0.16, textwrap.fill(note, 70) + "\ncircles: boxplot outliers (red: extreme)"
            + ("; " + sample_note(len(x), threshold) if len(x) > threshold else ""),
            transform=ax.transAxes, fontsize=7, color="0.35", va="top")
    fig.tight_layout()
    return fig


def qq_plot(analysis: dict, means: list[dict]) -> plt.Figure:
    """Normal QQ plot per level, the line through the quartiles, Shapiro-Wilk W and p."""
    wide = _wide(analysis, means)
    levels = analysis["levels"]
    fig, axes = plt.subplots(1, len(levels), figsize=(7.5, 2.7), sharey=True)
    shapiro = {r["level"]: r for r in analysis["normality"]}
    for j, (ax, lv) in enumerate(zip(np.atleast_1d(axes), levels)):
        values = wide[lv].dropna().to_numpy(dtype=float)
        (theo, ordered), _ = stats.probplot(values, dist="norm")
        ax.scatter(theo, ordered, s=14, color=LEVEL_COLOURS[j])
        q = np.quantile(values, [0.25, 0.75])
        z = stats.norm.ppf([0.25, 0.75])
        slope = (q[1] - q[0]) / (z[1] - z[0])
        xs = np.array([theo.min(), theo.max()])
        ax.plot(xs, q[0] + slope * (xs - z[0]), color="0.3", lw=0.9)
        s = shapiro.get(lv, {})
        txt = (f"Shapiro-Wilk W = {s['W']:.3f}, {apa_p(s['p'])}" if s.get("W") is not None
               else s.get("note", ""))
        ax.set_title(f"{lv}\n{txt}", fontsize=8, color="black" if s.get("normal", True) else "#b2182b")
        ax.set_xlabel("theoretical quantile")
    np.atleast_1d(axes)[0].set_ylabel(f"{analysis['rating']} (participant mean)")
    fig.suptitle(f"Normal QQ plots: {analysis['rating']} by {analysis['factor']}", x=0.01,
                 ha="left", fontsize=10)
    fig.tight_layout()
    return fig


def _probabilities_panel(ax: plt.Axes, model: dict, title: str) -> None:
    """One model's predicted probability of each response per level, with 95 % intervals."""
    probs = pd.DataFrame(model["probabilities"])
    responses = model["response_levels"]
    levels = model["levels"]
    width = 0.8 / max(len(levels), 1)
    xs = np.arange(len(responses))
    for k, lv in enumerate(levels):
        p = probs[probs["level"] == lv].set_index("response").reindex(responses)
        off = (k - (len(levels) - 1) / 2) * width * 0.9
        err = 1.959963984540054 * p["se"].to_numpy(dtype=float)
        lo = np.clip(p["prob"] - err, 0, 1)
        hi = np.clip(p["prob"] + err, 0, 1)
        ax.errorbar(xs + off, p["prob"], yerr=[p["prob"] - lo, hi - p["prob"]], fmt="o-",
                    ms=4, lw=0.8, capsize=2, alpha=0.9, color=LEVEL_COLOURS[k % len(LEVEL_COLOURS)],
                    label=_pretty(lv))
    ax.set_xticks(xs, responses)
    ax.set_xlabel("response")
    ax.set_ylim(0, None)
    ax.grid(axis="y", alpha=0.25)
    ax.legend(frameon=False, fontsize=7.5, title=model["formula"].split("~")[1].strip(),
              title_fontsize=7.5)
    ax.set_title(f"{title}\n{model['formula']}", fontsize=9, loc="left")


def probabilities_plot(panels: list[tuple[dict, str]], title: str) -> plt.Figure:
    """Predicted probabilities of ordinal models side by side (panels A, B, ... as the paper)."""
    fig, axes = plt.subplots(1, len(panels), figsize=(4.4 * len(panels), 3.5), sharey=True)
    for k, (ax, (model, label)) in enumerate(zip(np.atleast_1d(axes), panels)):
        _probabilities_panel(ax, model, f"{chr(65 + k)}) {label}")
    np.atleast_1d(axes)[0].set_ylabel("predicted probability")
    fig.suptitle(title + " (ordered logit; bars: 95 % CI)", x=0.01, ha="left", fontsize=10)
    fig.tight_layout()
    return fig


FORMATS = ("png", "svg", "pdf")


def save(fig: plt.Figure, path: Path, dpi: int = DPI) -> Path:
    """Write ``fig`` as a ``dpi`` PNG at ``path`` and as SVG and PDF beside it (same stem)."""
    path = Path(path)
    for fmt in FORMATS:
        fig.savefig(path.with_suffix(f".{fmt}"), dpi=dpi, metadata=_METADATA[fmt])
    plt.close(fig)
    return path


# no creation dates in the files: the same analysis writes the same bytes
_METADATA = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}


def _render(task: tuple) -> tuple[str, Path]:
    name, fn, args, path = task
    return name, save(fn(*args), path)


def figure_tasks(data, results: dict, out: Path) -> list[tuple]:
    """What ``all_figures`` draws: (name, function, arguments, path), in report order."""
    out = Path(out)
    tasks = []
    vad = results["vad"]
    for key, analysis in vad["analyses"].items():
        if not analysis["participants"]:       # not estimable: no complete participant to draw
            continue
        name = key.replace("~", "_by_")
        tasks.append((f"box_{name}", anova_boxplot, (analysis, vad["means"]), out / f"box_{name}.png"))
        tasks.append((f"qq_{name}", qq_plot, (analysis, vad["means"]), out / f"qq_{name}.png"))
    gs = results.get("godspeed")
    if gs:
        for scale in [s for s in GODSPEED_ITEMS if any(m["scale"] == s for m in gs["medians"])]:
            tasks.append((f"bars_godspeed_{scale}", godspeed_bars, (data.godspeed, gs["medians"], scale),
                          out / f"bars_godspeed_{scale}.png"))
        for kind, what in (("group", "designed vs generated, pre and post"), ("phase", "pretest vs posttest"),
                           ("sex", "female vs male participants")):
            panels = [(gs["models"][scale][kind], scale.capitalize()) for scale in GODSPEED_ITEMS
                      if gs["models"].get(scale, {}).get(kind, {}).get("probabilities")]
            if panels:
                tasks.append((f"prob_godspeed_{kind}", probabilities_plot,
                              (panels, f"Godspeed scores, {what}"), out / f"prob_godspeed_{kind}.png"))
    lk = results.get("likert")
    if lk:
        for item in LIKERT_ITEMS:
            tasks.append((f"bars_{item}", likert_bars, (data.ratings, item), out / f"bars_{item}.png"))
            panels = [(m, f"by {factor}") for factor, m in lk.get(item, {}).items() if m.get("probabilities")]
            if panels:
                tasks.append((f"prob_{item}", probabilities_plot,
                              (panels, f"{item.capitalize()}: {LIKERT_LABELS[item]}"), out / f"prob_{item}.png"))
    return tasks


def all_figures(data, results: dict, out: Path, jobs: int = 1, progress: bool = False) -> dict[str, Path]:
    """Every figure of the report as PNG in ``out`` (``jobs`` processes); {name: path} in
    report order."""
    from tqdm import tqdm
    Path(out).mkdir(parents=True, exist_ok=True)
    tasks = figure_tasks(data, results, out)
    bar = dict(total=len(tasks), desc="figures", unit="fig", disable=not progress)
    if jobs > 1:
        import multiprocessing as mp
        # the slow many-panel bar charts first, so that no worker is left with one at the end
        ordered = sorted(tasks, key=lambda t: not t[0].startswith("bars_"))
        with mp.get_context("fork").Pool(jobs) as pool:
            done = dict(tqdm(pool.imap_unordered(_render, ordered), **bar))
    else:
        done = dict(tqdm(map(_render, tasks), **bar))
    return {t[0]: done[t[0]] for t in tasks}
