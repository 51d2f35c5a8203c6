"""Does the library move like the paper's? Fidelity measures of a set of animations.

Compared for the generated library (one per ``steps`` variant), the paper's 18 generated
animations and the 36 designed ones (levels by their rated valence and arousal, cut at 1/3 and
2/3), per source:

- distinct animations: a greedy count in library order, where an animation closer than
  ``DISTINCT_DEG`` (1 degree) joint RMS to one already counted is not counted again (animations
  resampled to ``RESAMPLE`` frames over their duration first, so lengths need not match);
- per arousal level: mean joint range (max - min over time, mean over the 15 angular joints,
  rad) and mean speed (|dq/dt| over frames and those joints, rad/s);
- head yaw: 95th percentile of |HeadYaw| over all frames (rad); arm asymmetry: 95th percentile
  over all frames of the Euclidean norm of left minus mirrored right over the five angular arm
  joints (Roll and Yaw mirrored by sign, as the dataset's augmentation does), rad;
- per valence level: mean HeadPitch, mean ShoulderPitch (both arms), eye colour (mean blue minus
  mean yellow = (red + green) / 2 over the 48 LED values, so > 0 is bluish);
- peak joint velocity against Pepper's limits: each animation's largest |dq/dt| / URDF maximum
  velocity (``robot.pepper.MAX_VELOCITY``), and how many animations the robot layer must slow to
  play within ``robot.safety.DEFAULT_VELOCITY_FRACTION`` (70 %) of every limit.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd

from robot.animation import Animation
from robot.pepper import ARM_CHAIN, JOINT_NAMES, LED_COLUMNS, MAX_VELOCITY, MIRROR_SIGN_FLIP_ARM
from robot.safety import DEFAULT_VELOCITY_FRACTION, time_scale

DISTINCT_DEG = 1.0  # joint RMS (degrees) below which two animations count as one
RESAMPLE = 200      # frames each animation is resampled to for the distinct count
ANGULAR = np.array([i for i, n in enumerate(JOINT_NAMES) if not n.endswith("Hand")])  # the 15 angles
_VMAX = np.array([MAX_VELOCITY[n] for n in JOINT_NAMES])
_ARM = [(JOINT_NAMES.index("L" + j), JOINT_NAMES.index("R" + j), -1.0 if j in MIRROR_SIGN_FLIP_ARM else 1.0)
        for j in ARM_CHAIN if j != "Hand"]
_HEAD_PITCH, _HEAD_YAW = JOINT_NAMES.index("HeadPitch"), JOINT_NAMES.index("HeadYaw")
_SHOULDER_PITCH = [JOINT_NAMES.index("LShoulderPitch"), JOINT_NAMES.index("RShoulderPitch")]
_RED = [i for i, c in enumerate(LED_COLUMNS) if c.endswith("R")]
_GREEN = [i for i, c in enumerate(LED_COLUMNS) if c.endswith("G")]
_BLUE = [i for i, c in enumerate(LED_COLUMNS) if c.endswith("B")]

PER_ANIMATION = ("range", "speed", "head_pitch", "shoulder_pitch", "eye_blue_minus_yellow", "peak_velocity_fraction",
                 "time_scale")
UNITS = {"range": "rad", "speed": "rad/s", "head_pitch": "rad", "shoulder_pitch": "rad",
         "eye_blue_minus_yellow": "0-1", "peak_velocity_fraction": "of URDF max", "time_scale": "x",
         "head_yaw_p95": "rad", "arm_asymmetry_p95": "rad"}


@dataclass(frozen=True)
class Group:
    """A named set of animations with their v_cond and a_cond levels."""

    source: str
    animations: list[Animation]
    v_cond: list[str]
    a_cond: list[str]


def arm_asymmetry(joints: np.ndarray) -> np.ndarray:
    """Per frame (n,): norm over the five angular arm joints of left minus mirrored right, rad."""
    diff = np.stack([joints[:, l] - sign * joints[:, r] for l, r, sign in _ARM], axis=1)
    return np.sqrt((diff ** 2).sum(axis=1))


def animation_measures(animation: Animation) -> dict[str, float]:
    """The per-animation measures of the module docstring."""
    q = animation.joints
    steps = np.abs(np.diff(q, axis=0)) * animation.fps if len(q) > 1 else np.zeros((1, q.shape[1]))
    leds = animation.leds
    yellow = (leds[:, _RED].mean() + leds[:, _GREEN].mean()) / 2
    return {
        "range": float(np.ptp(q[:, ANGULAR], axis=0).mean()),
        "speed": float(steps[:, ANGULAR].mean()),
        "head_pitch": float(q[:, _HEAD_PITCH].mean()),
        "shoulder_pitch": float(q[:, _SHOULDER_PITCH].mean()),
        "eye_blue_minus_yellow": float(leds[:, _BLUE].mean() - yellow),
        "peak_velocity_fraction": float((steps / _VMAX).max()),
        "time_scale": time_scale(q, animation.fps, DEFAULT_VELOCITY_FRACTION),
    }


def resampled(animation: Animation, n: int = RESAMPLE) -> np.ndarray:
    """The joints (n, 15 angles) linearly resampled over the animation's duration."""
    q = animation.joints[:, ANGULAR]
    if len(q) == 1:
        return np.repeat(q, n, axis=0)
    t = np.linspace(0.0, 1.0, len(q))
    grid = np.linspace(0.0, 1.0, n)
    return np.stack([np.interp(grid, t, q[:, j]) for j in range(q.shape[1])], axis=1)


def distinct_count(animations: Iterable[Animation], tolerance_deg: float = DISTINCT_DEG) -> int:
    """Animations counted once each, in order, skipping one within ``tolerance_deg`` joint RMS
    (over resampled frames and the 15 angular joints) of one already counted."""
    kept: list[np.ndarray] = []
    tol = np.radians(tolerance_deg)
    for animation in animations:
        q = resampled(animation)
        if not any(np.sqrt(((q - k) ** 2).mean()) < tol for k in kept):
            kept.append(q)
    return len(kept)


def per_animation(groups: list[Group]) -> pd.DataFrame:
    """One row per animation: source, animation, v_cond, a_cond and the per-animation measures."""
    rows = [{"source": g.source, "animation": a.id, "v_cond": v, "a_cond": ar, **animation_measures(a)}
            for g in groups for a, v, ar in zip(g.animations, g.v_cond, g.a_cond)]
    return pd.DataFrame(rows)


def summary(groups: list[Group], animations: pd.DataFrame) -> pd.DataFrame:
    """One row per source: n, distinct, mean range, head-yaw and arm-asymmetry p95, peak velocity
    (largest and mean fraction of the URDF limit) and the animations needing time-scaling."""
    rows = []
    for g in groups:
        mine = animations[animations.source == g.source]
        frames = np.concatenate([a.joints for a in g.animations])
        rows.append({"source": g.source, "n": len(g.animations), "distinct": distinct_count(g.animations),
                     "range": float(mine["range"].mean()), "speed": float(mine["speed"].mean()),
                     "head_yaw_p95": float(np.percentile(np.abs(frames[:, _HEAD_YAW]), 95)),
                     "arm_asymmetry_p95": float(np.percentile(arm_asymmetry(frames), 95)),
                     "peak_velocity_fraction_max": float(mine["peak_velocity_fraction"].max()),
                     "peak_velocity_fraction_mean": float(mine["peak_velocity_fraction"].mean()),
                     "needs_time_scaling": int((mine["time_scale"] > 1.0).sum()),
                     "time_scale_max": float(mine["time_scale"].max())})
    return pd.DataFrame(rows)


def level_means(animations: pd.DataFrame) -> pd.DataFrame:
    """Tidy: source, factor, level, n, and the mean of each per-animation measure."""
    from generator.library import A_LEVELS, V_LEVELS

    parts = []
    for factor, levels in (("a_cond", tuple(A_LEVELS)), ("v_cond", tuple(V_LEVELS))):
        grouped = animations.groupby(["source", factor], sort=False)[list(PER_ANIMATION)]
        table = grouped.mean().join(grouped.size().rename("n")).reset_index().rename(columns={factor: "level"})
        table.insert(1, "factor", factor)
        table["order"] = table["level"].map({lv: i for i, lv in enumerate(levels)})
        parts.append(table)
    sources = list(dict.fromkeys(animations.source))
    out = pd.concat(parts)
    out["source_order"] = out["source"].map({s: i for i, s in enumerate(sources)})
    out = out.sort_values(["factor", "source_order", "order"]).drop(columns=["order", "source_order"])
    return out[["source", "factor", "level", "n", *PER_ANIMATION]].reset_index(drop=True)


@dataclass
class FidelityReport:
    """``animations`` (per animation), ``levels`` (per source and level), ``summary`` (per source)."""

    animations: pd.DataFrame
    levels: pd.DataFrame
    summary: pd.DataFrame

    def row(self, source: str) -> pd.Series:
        return self.summary.set_index("source").loc[source]

    def level(self, source: str, factor: str, level: str, measure: str) -> float:
        t = self.levels
        return float(t[(t.source == source) & (t.factor == factor) & (t.level == level)][measure].iloc[0])


def fidelity(groups: list[Group]) -> FidelityReport:
    """The fidelity tables of ``groups`` (see the module docstring)."""
    animations = per_animation(groups)
    return FidelityReport(animations, level_means(animations), summary(groups, animations))


def markdown(report: FidelityReport) -> str:
    """The fidelity section of report.md."""
    s = report.summary
    lines = ["## Fidelity: the library against the designed animations and the paper's 18", "",
             f"Distinct: animations closer than {DISTINCT_DEG:g} degree joint RMS count once. Peak velocity: "
             f"largest |dq/dt| over the URDF maximum; slowed: animations the robot layer time-scales to stay "
             f"within {DEFAULT_VELOCITY_FRACTION:.0%} of every joint's limit.", "",
             "| source | n | distinct | mean range (rad) | mean speed (rad/s) | head yaw p95 (rad) | "
             "arm asymmetry p95 (rad) | peak velocity (max / mean, of URDF max) | slowed (largest factor) |",
             "|" + "---|" * 9]
    for r in s.itertuples(index=False):
        lines.append(f"| {r.source} | {r.n} | {r.distinct} | {r.range:.3f} | {r.speed:.3f} | {r.head_yaw_p95:.3f} | "
                     f"{r.arm_asymmetry_p95:.3f} | {r.peak_velocity_fraction_max:.2f} / {r.peak_velocity_fraction_mean:.2f} "
                     f"| {r.needs_time_scaling} (x{r.time_scale_max:.2f}) |")
    for factor, measures, title in (("a_cond", ("range", "speed", "peak_velocity_fraction"), "per arousal level"),
                                    ("v_cond", ("head_pitch", "shoulder_pitch", "eye_blue_minus_yellow"),
                                     "per valence level")):
        t = report.levels[report.levels.factor == factor]
        lines += ["", f"Means {title}:", "", "| source | level | n | " +
                  " | ".join(f"{m} ({UNITS[m]})" for m in measures) + " |", "|" + "---|" * (3 + len(measures))]
        for r in t.itertuples(index=False):
            lines.append(f"| {r.source} | {r.level} | {r.n} | " +
                         " | ".join(f"{getattr(r, m):+.3f}" if factor == "v_cond" else f"{getattr(r, m):.3f}"
                                    for m in measures) + " |")
    return "\n".join(lines + [""])


def figure(report: FidelityReport, stem: Path) -> list[Path]:
    """Small multiples, one panel per measure, the sources side by side; ``stem``.png and .svg."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from generator.library import A_LEVELS, V_LEVELS

    sources = list(report.summary.source)
    panels = [("a_cond", "range"), ("a_cond", "speed"), ("a_cond", "peak_velocity_fraction"),
              ("v_cond", "head_pitch"), ("v_cond", "shoulder_pitch"), ("v_cond", "eye_blue_minus_yellow"),
              (None, "distinct"), (None, "head_yaw_p95"), (None, "arm_asymmetry_p95")]
    fig, axes = plt.subplots(3, 3, figsize=(13, 10), constrained_layout=True)
    width = 0.8 / len(sources)
    for ax, (factor, measure) in zip(axes.flat, panels):
        if factor is None:
            values = report.summary.set_index("source").loc[sources, measure]
            ax.bar(range(len(sources)), values, color=[f"C{i}" for i in range(len(sources))])
            ax.set_xticks(range(len(sources)), sources, rotation=20, fontsize=8)
            ax.set_title(f"{measure} ({UNITS.get(measure, 'count')})", fontsize=10)
            continue
        levels = tuple(A_LEVELS) if factor == "a_cond" else tuple(V_LEVELS)
        t = report.levels[report.levels.factor == factor]
        for k, source in enumerate(sources):
            s = t[t.source == source].set_index("level").reindex(levels)
            ax.bar(np.arange(3) + (k - (len(sources) - 1) / 2) * width, s[measure], width=width, label=source,
                   color=f"C{k}")
        if measure == "peak_velocity_fraction":
            ax.axhline(DEFAULT_VELOCITY_FRACTION, color="k", lw=0.8, ls="--")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xticks(range(3), levels)
        ax.set_title(f"{measure} ({UNITS[measure]}) by {factor}", fontsize=10)
    axes[0, 0].legend(fontsize=8)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    fig.savefig(paths[0], dpi=100)
    fig.savefig(paths[1])
    plt.close(fig)
    return paths
