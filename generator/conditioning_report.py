"""Does the conditioning do what the paper claims? Motion and eye-LED measures per level.

For every animation: amplitude (per-joint standard deviation over time, averaged over the 17
joints, rad), mean angular speed (|dq/dt| averaged over frames and joints, rad/s), jerk (|d3q/dt3|
likewise, rad/s^3, finite differences at 25 fps), eye-LED hue (circular mean over the 16 LEDs and
all frames, weighted by saturation x value, degrees) and brightness (mean HSV value, 0-1).
They are averaged per a_cond level (radius) and per v_cond level (label c) of the generated
library, of the paper's own 18 generated animations (levels from their file names), and of the
36 designed animations (levels by their rated valence and arousal, cut at 1/3 and 2/3). Also the
reconstruction error of each designed animation through the CVAE (encoder mean, then decoder).

Speed and the paper's time base: its 15/20/25 steps per segment keep the latent distance per frame
the same at every radius, so larger tori last longer rather than move faster. ``speed_by_radius``
therefore also decodes the same 72 longitudes at one time base (20 steps per segment, 380 frames
for every radius), where the speed of the decoded motion can be compared across radii.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from matplotlib.colors import rgb_to_hsv

from generator.decode import Generator
from generator.designed import designed_animations
from generator.fidelity import FidelityReport, Group, fidelity as fidelity_report, figure as fidelity_figure
from generator.fidelity import markdown as fidelity_markdown
from generator.interpolate import bspline_path, n_frames_for, steps_for_radius
from generator.library import A_LEVELS, V_LEVELS, LibraryItem, build_library
from generator.normalise import to_model_input
from generator.repair import RULE, repairs_of
from generator.torus import AXES, N_LONGITUDES, POINTS_PER_CIRCLE, longitude_points
from robot.animation import Animation
from robot.pepper import LED_COLUMNS

MEASURES: tuple[str, ...] = ("amplitude", "speed", "jerk", "led_hue", "led_brightness")
UNITS = {"amplitude": "rad", "speed": "rad/s", "jerk": "rad/s^3", "led_hue": "deg", "led_brightness": "0-1"}
PAPER_DIR = Path("generated_animations")
_PAPER_NAME = re.compile(r"^(negative|neutral|positive)_(low|medium|high)_(LD[123])_(\d+)\.csv$")
SOURCES = ("library", "paper", "designed")
EQUAL_STEPS = 20  # steps per segment of the equal-duration comparison (the medium radius's)


def measures(animation: Animation) -> dict[str, float]:
    """The five measures of one animation (see the module docstring)."""
    q, dt = animation.joints, 1.0 / animation.fps
    rgb = animation.leds.reshape(-1, len(LED_COLUMNS) // 3, 3)  # (frames, 16 LEDs, RGB)
    hsv = rgb_to_hsv(np.clip(rgb, 0.0, 1.0)).reshape(-1, 3)
    weight = hsv[:, 1] * hsv[:, 2]  # grey or dark LEDs say nothing about hue
    angle = 2 * np.pi * hsv[:, 0]
    hue = (np.degrees(np.arctan2((weight * np.sin(angle)).sum(), (weight * np.cos(angle)).sum())) % 360.0
           if weight.sum() > 1e-9 else np.nan)
    return {
        "amplitude": float(q.std(axis=0).mean()),
        "speed": float(np.abs(np.diff(q, axis=0)).mean() / dt) if len(q) > 1 else 0.0,
        "jerk": float(np.abs(np.diff(q, n=3, axis=0)).mean() / dt**3) if len(q) > 3 else 0.0,
        "led_hue": float(hue),
        "led_brightness": float(hsv[:, 2].mean()),
    }


def _level(value: float, names: tuple[str, str, str]) -> str:
    """A rating in [0, 1] cut at 1/3 and 2/3 into three named levels."""
    return names[0] if value < 1 / 3 else names[1] if value < 2 / 3 else names[2]


def paper_animations(data_dir: str | Path) -> list[Animation]:
    """The paper's 18 generated animations, with v_cond, a_cond and axis from their file names."""
    folder = Path(data_dir) / PAPER_DIR
    out = []
    for path in sorted(folder.glob("*.csv")):
        match = _PAPER_NAME.match(path.name)
        if match:
            v, a, axis, number = match.groups()
            anim = Animation.from_csv(path, id=path.stem)
            anim.meta = {"v_cond": v, "a_cond": a, "axis": axis, "number": int(number)}
            out.append(anim)
    if not out:
        raise FileNotFoundError(f"{folder}: no generated animations named like negative_low_LD1_141.csv")
    return out


def per_animation(library: list[LibraryItem], paper: list[Animation], designed: list[Animation]) -> pd.DataFrame:
    """One row per animation: source, id, v_cond, a_cond and the five measures."""
    rows = []
    for item in library:
        rows.append({"source": "library", "animation": item.animation.id, "v_cond": item.row["v_cond"],
                     "a_cond": item.row["a_cond"], **measures(item.animation)})
    for anim in paper:
        rows.append({"source": "paper", "animation": anim.id, "v_cond": anim.meta["v_cond"],
                     "a_cond": anim.meta["a_cond"], **measures(anim)})
    for anim in designed:
        rows.append({"source": "designed", "animation": anim.id,
                     "v_cond": _level(anim.meta["valence"], tuple(V_LEVELS)),
                     "a_cond": _level(anim.meta["arousal"], tuple(A_LEVELS)), **measures(anim)})
    return pd.DataFrame(rows)


def level_table(animations: pd.DataFrame) -> pd.DataFrame:
    """Mean of each measure per (source, factor, level), with n; tidy, one row per group."""
    parts = []
    for factor, levels in (("a_cond", tuple(A_LEVELS)), ("v_cond", tuple(V_LEVELS))):
        grouped = animations.groupby(["source", factor])[list(MEASURES)]
        table = grouped.mean().join(grouped.size().rename("n")).reset_index().rename(columns={factor: "level"})
        table.insert(1, "factor", factor)
        table["order"] = table["level"].map({lv: i for i, lv in enumerate(levels)})
        table["source_order"] = table["source"].map({s: i for i, s in enumerate(SOURCES)})
        parts.append(table)
    out = pd.concat(parts).sort_values(["factor", "source_order", "order"]).drop(columns=["order", "source_order"])
    return out[["source", "factor", "level", "n", *MEASURES]].reset_index(drop=True)


def reconstruction_errors(gen: Generator, designed: list[Animation]) -> pd.DataFrame:
    """Per designed animation: MSE of the 65 normalised features, joint MAE (deg), LED MAE,
    reconstructing each frame from its encoder mean and its valence label."""
    rows = []
    gen.model.eval()
    for anim in designed:
        x = to_model_input(anim.joints, anim.leds, np.full(anim.n_frames, anim.meta["valence"]), gen.scaler)
        with torch.no_grad():
            xt = torch.from_numpy(x.astype(np.float32))
            mu, _ = gen.model.encode(xt)
            y = gen.model.decode(mu, xt[:, -1:]).numpy().astype(np.float64)
        n_j = anim.joints.shape[1]
        joints = gen.scaler.denormalise(y[:, :n_j])
        rows.append({"animation": anim.id, "n_frames": anim.n_frames,
                     "mse_normalised": float(((y[:, :-1] - x[:, :-1]) ** 2).mean()),
                     "joint_mae_deg": float(np.degrees(np.abs(joints - anim.joints)).mean()),
                     "led_mae": float(np.abs(y[:, n_j:-1] - anim.leds).mean())})
    return pd.DataFrame(rows)


def speed_by_radius(gen: Generator, animations: pd.DataFrame) -> pd.DataFrame:
    """Per radius: frames, mean amplitude and speed of the 216 library animations (the paper's steps,
    from ``animations``), and of the same longitudes and labels decoded at ``EQUAL_STEPS`` steps per
    segment (decoded here where the paper's steps differ)."""
    rows = []
    library = animations[animations.source == "library"]
    for a_cond, radius in A_LEVELS.items():
        steps = steps_for_radius(radius)
        mine = library[library.a_cond == a_cond]
        row = {"a_cond": a_cond, "radius": radius, "frames_paper": n_frames_for(POINTS_PER_CIRCLE, steps),
               "amplitude_paper": float(mine.amplitude.mean()), "speed_paper": float(mine.speed.mean()),
               "frames_equal": n_frames_for(POINTS_PER_CIRCLE, EQUAL_STEPS)}
        if steps == EQUAL_STEPS:
            row["amplitude_equal"], row["speed_equal"] = row["amplitude_paper"], row["speed_paper"]
        else:
            points = [longitude_points(radius, axis, k) for axis in AXES for k in range(N_LONGITUDES)]
            paths = [bspline_path(p, EQUAL_STEPS) for p in points] * len(V_LEVELS)
            cs = [c for c in V_LEVELS.values() for _ in points]
            m = [measures(a) for a in gen.decode_paths(paths, cs, [str(i) for i in range(len(paths))])]
            row["amplitude_equal"] = float(np.mean([x["amplitude"] for x in m]))
            row["speed_equal"] = float(np.mean([x["speed"] for x in m]))
        rows.append(row)
    return pd.DataFrame(rows)


REPAIR_COLUMNS = ("animation", "frame", "segment", "joint", "speed", "fraction")


def repair_table(designed: list) -> pd.DataFrame:
    """Every glitch repair of the designed animations (``meta["repairs"]``), in their order."""
    rows = [r for a in designed for r in repairs_of(a)]
    return pd.DataFrame(rows, columns=list(REPAIR_COLUMNS))


def repairs_markdown(repairs: pd.DataFrame) -> list[str]:
    """The repairs as a Markdown section (the rule, then one row per repaired frame)."""
    lines = ["", f"## Repaired recording glitches of the designed animations ({len(repairs)})", "",
             f"Rule: {RULE}. The dataset's files are unchanged.", ""]
    if not len(repairs):
        return lines + ["None of the designed animations has such a glitch.", ""]
    lines += ["| animation | frame interpolated | segment (frames) | joint | speed (rad/s) | of its URDF maximum |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {r.animation} | {r.frame} | {r.segment}-{r.segment + 1} | {r.joint} | {r.speed:.2f} | {r.fraction:.0%} |"
              for r in repairs.itertuples(index=False)]
    return lines + [""]


@dataclass
class ConditioningReport:
    """The report's tables and where they were written."""

    animations: pd.DataFrame
    levels: pd.DataFrame
    reconstruction: pd.DataFrame
    speeds: pd.DataFrame
    checkpoint_sha256: str
    fidelity: FidelityReport | None = None
    files: list[Path] = field(default_factory=list)
    # The designed animations' glitch repairs (generator.repair), one row per repaired frame.
    repairs: pd.DataFrame = field(default_factory=lambda: pd.DataFrame(columns=REPAIR_COLUMNS))

    def monotone_in_radius(self, measure: str, source: str = "library") -> bool:
        """Whether ``measure`` grows strictly from low to medium to high arousal in ``source``."""
        t = self.levels[(self.levels.source == source) & (self.levels.factor == "a_cond")].set_index("level")
        values = [t.loc[level, measure] for level in A_LEVELS]
        return bool(np.all(np.diff(values) > 0))

    def speed_grows_at_equal_duration(self) -> bool:
        """Whether the decoded speed grows from radius 3 to 4 to 5 on one time base."""
        return bool(np.all(np.diff(self.speeds["speed_equal"].to_numpy()) > 0))


def build_report(checkpoint: str | Path | None, data_dir: str | Path) -> ConditioningReport:
    """Measure the library of ``checkpoint`` (default: the committed one) against the dataset in
    ``data_dir``; the fidelity section covers both ``steps`` variants of the library."""
    gen = Generator.from_checkpoint(checkpoint)
    designed = designed_animations(data_dir)
    paper = paper_animations(data_dir)
    library = build_library(generator=gen)
    animations = per_animation(library, paper, designed)
    groups = [library_group("library", library), library_group("library_constant", build_library(steps="constant", generator=gen)),
              Group("paper", paper, [a.meta["v_cond"] for a in paper], [a.meta["a_cond"] for a in paper]),
              Group("designed", designed, [_level(a.meta["valence"], tuple(V_LEVELS)) for a in designed],
                    [_level(a.meta["arousal"], tuple(A_LEVELS)) for a in designed])]
    return ConditioningReport(animations, level_table(animations), reconstruction_errors(gen, designed),
                              speed_by_radius(gen, animations), gen.checkpoint_sha256, fidelity_report(groups),
                              repairs=repair_table(designed))


def library_group(source: str, items: list[LibraryItem]) -> Group:
    """A library as a fidelity :class:`~generator.fidelity.Group`."""
    return Group(source, [i.animation for i in items], [i.row["v_cond"] for i in items], [i.row["a_cond"] for i in items])


def markdown(report: ConditioningReport) -> str:
    """The level table and the reconstruction summary as Markdown."""
    head = ["source", "factor", "level", "n", *(f"{m} ({UNITS[m]})" for m in MEASURES)]
    lines = ["# Conditioning report", "", f"Checkpoint SHA-256: `{report.checkpoint_sha256}`", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in report.levels.itertuples(index=False):
        lines.append(f"| {r.source} | {r.factor} | {r.level} | {r.n} | " +
                     " | ".join(f"{getattr(r, m):.4g}" for m in MEASURES) + " |")
    rec, sp = report.reconstruction, report.speeds
    yes = {True: "yes", False: "no"}
    lines += ["", f"Amplitude grows with the radius (library): {yes[report.monotone_in_radius('amplitude')]}; "
              f"mean speed, at the paper's 15/20/25 steps: {yes[report.monotone_in_radius('speed')]}; "
              f"at one time base ({EQUAL_STEPS} steps per segment): {yes[report.speed_grows_at_equal_duration()]}.",
              "", "| a_cond | radius | frames (paper) | amplitude (rad) | speed (rad/s) | "
              f"frames ({EQUAL_STEPS} steps) | amplitude (rad) | speed (rad/s) |", "|" + "---|" * 8]
    for r in sp.itertuples(index=False):
        lines.append(f"| {r.a_cond} | {r.radius:g} | {r.frames_paper} | {r.amplitude_paper:.4g} | {r.speed_paper:.4g} "
                     f"| {r.frames_equal} | {r.amplitude_equal:.4g} | {r.speed_equal:.4g} |")
    lines += ["",
              f"Reconstruction of the {len(rec)} designed animations through the CVAE: "
              f"MSE (normalised) {rec.mse_normalised.mean():.4g}, joint MAE {rec.joint_mae_deg.mean():.3g} deg, "
              f"LED MAE {rec.led_mae.mean():.3g} (means over animations; worst joint MAE "
              f"{rec.joint_mae_deg.max():.3g} deg, {rec.loc[rec.joint_mae_deg.idxmax(), 'animation']}).", ""]
    lines += repairs_markdown(report.repairs)
    if report.fidelity is not None:
        lines += [fidelity_markdown(report.fidelity)]
    return "\n".join(lines)


def figure(report: ConditioningReport, path: Path) -> Path:
    """Bars of each measure per level, library / paper / designed side by side (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(MEASURES), figsize=(4 * len(MEASURES), 7), constrained_layout=True)
    for row, (factor, levels) in enumerate((("a_cond", tuple(A_LEVELS)), ("v_cond", tuple(V_LEVELS)))):
        t = report.levels[report.levels.factor == factor]
        for col, measure in enumerate(MEASURES):
            ax = axes[row, col]
            for k, source in enumerate(SOURCES):
                s = t[t.source == source].set_index("level").reindex(levels)
                ax.bar(np.arange(3) + (k - 1) * 0.27, s[measure], width=0.27, label=source)
            ax.set_xticks(range(3), levels)
            ax.set_title(f"{measure} ({UNITS[measure]}) by {factor}", fontsize=10)
    axes[0, 0].legend(fontsize=8)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_report(report: ConditioningReport, out_dir: str | Path) -> list[Path]:
    """Write ``conditioning.csv``, ``animations.csv``, ``reconstruction.csv``, ``speed_by_radius.csv``,
    ``report.md``, ``repairs.csv`` (the designed animations' glitch repairs) and ``conditioning.png`` to ``out_dir``; with the fidelity section also
    ``fidelity_summary.csv``, ``fidelity_levels.csv``, ``fidelity_animations.csv`` and
    ``fidelity.png`` / ``fidelity.svg``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "conditioning.csv", out / "animations.csv", out / "reconstruction.csv",
             out / "speed_by_radius.csv", out / "report.md", out / "repairs.csv"]
    report.repairs.to_csv(files[5], index=False)
    report.levels.to_csv(files[0], index=False)
    report.animations.to_csv(files[1], index=False)
    report.reconstruction.to_csv(files[2], index=False)
    report.speeds.to_csv(files[3], index=False)
    files[4].write_text(markdown(report), encoding="utf-8")
    files.append(figure(report, out / "conditioning.png"))
    if report.fidelity is not None:
        fid = [out / "fidelity_summary.csv", out / "fidelity_levels.csv", out / "fidelity_animations.csv"]
        report.fidelity.summary.to_csv(fid[0], index=False)
        report.fidelity.levels.to_csv(fid[1], index=False)
        report.fidelity.animations.to_csv(fid[2], index=False)
        files += fid + fidelity_figure(report.fidelity, out / "fidelity")
    report.files = files
    return files


def library_report(checkpoint: str | Path | None, data_dir: str | Path, out_dir: str | Path) -> ConditioningReport:
    """Build the report and write it: what ``python manage.py library_report`` runs."""
    report = build_report(checkpoint, data_dir)
    write_report(report, out_dir)
    return report
