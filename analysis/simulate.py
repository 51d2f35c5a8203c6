"""Synthetic studies in the export format, with the paper's effects by default.

``simulate_study(n, seed, config)`` returns a ``StudyData`` of ``n`` participants who went through
the whole protocol (Parts A, B, C); ``write_simulated_study`` writes it as an export directory.
Every table carries ``simulated = true``. ``simulate_ratings`` is the fast path the power analysis
uses (Part B only, no timestamps).

The generative model (Part B sliders), per rating, participant p, trial t in cell (v, a)::

    y = mu + alpha_v + beta_a + u_p + b_pv + c_pa + e_pt,   clipped to [0, 1], 100 steps

with ``mu + alpha_v`` and ``mu + beta_a`` the paper's level means (Table "Summary statistics"),
``u`` a participant intercept, ``b`` and ``c`` participant-by-level deviations (one SD per level)
and ``e`` trial noise. The SDs are fitted (least squares, ``fit_components``) so that each
participant's mean per level has the paper's SD, and the paired differences between levels have
the SDs implied by the paper's paired t statistics (sd_diff = |mean diff| * sqrt(20) / |t|);
pairs the paper did not test get ``default_level_correlation``. The model shares one covariance
between the levels of a factor while the paper's rounded figures imply a different correlation
for each pair, so the fit is a compromise: paired t statistics within about 10 % of the paper's
(they set the power), level SDs within 0.04. Attention and Emotion are
cumulative-logit draws with the paper's log-odds effects; Godspeed items are ordinal cuts of a
latent normal with participant and participant-by-group variation (item correlation sets alpha).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize, stats

from analysis.data import (A_LEVELS, GODSPEED_ITEMS, GROUPS, LIKERT_ITEMS, RATINGS, SCALES,
                           V_LEVELS, StudyData)

FACTORS = {"v_cond": V_LEVELS, "a_cond": A_LEVELS}
TRIALS_PER_CELL = 2  # Part B: 18 trials, 2 per v_cond x a_cond cell
N_TRIALS = TRIALS_PER_CELL * len(V_LEVELS) * len(A_LEVELS)
PAPER_N = 20
DIFF_WEIGHT = 10.0  # weight of the paired-difference targets against the level SDs in the fit
TRIAL_SD_PENALTY = 1.0  # how strongly the fitted trial SD stays near config.trial_sd

# Paper, Table "Summary statistics": rating -> factor -> (means per level, SDs per level) of each
# participant's mean rating within a level.
PAPER_SUMMARY = {
    "valence": {"v_cond": ((0.46, 0.54, 0.57), (0.12, 0.09, 0.12)),
                "a_cond": ((0.47, 0.54, 0.55), (0.10, 0.11, 0.13))},
    "arousal": {"v_cond": ((0.55, 0.55, 0.58), (0.12, 0.12, 0.11)),
                "a_cond": ((0.50, 0.55, 0.63), (0.12, 0.12, 0.14))},
    "dominance": {"v_cond": ((0.40, 0.46, 0.52), (0.12, 0.10, 0.13)),
                  "a_cond": ((0.42, 0.44, 0.52), (0.11, 0.09, 0.12))},
}
# Paper, Table "Post hoc tests for valence, arousal and dominance": paired t(19) per level pair
# (level indices into V_LEVELS / A_LEVELS).
PAPER_PAIRED_T = {
    "valence": {"v_cond": {(0, 1): -3.65, (0, 2): -4.47, (1, 2): -1.63}},
    "arousal": {"a_cond": {(0, 1): -2.27, (0, 2): -3.62, (1, 2): -2.88}},
    "dominance": {"v_cond": {(0, 1): -2.06, (0, 2): -4.69, (1, 2): -3.46},
                  "a_cond": {(0, 1): -0.89, (0, 2): -4.37, (1, 2): -5.24}},
}
# Paper, Tables "Ordered logistic regression" and "Post hoc tests for Attention and Emotion":
# log-odds shifts per level (reference: negative, low), read off the Tukey contrasts.
PAPER_LIKERT_EFFECTS = {
    "attention": {"v_cond": (0.0, -0.48, -0.11), "a_cond": (0.0, 0.29, 0.95)},
    "emotion": {"v_cond": (0.0, -0.74, -0.36), "a_cond": (0.0, 0.19, 0.63)},
}
# Paper, Table "Ordered logistic regression results for Anthropomorphism and Animacy".
PAPER_GODSPEED_GROUP = {
    "anthropomorphism": {"designed_pre": 0.0, "generated_pre": -0.20, "designed_post": 0.57,
                         "generated_post": 0.46},
    "animacy": {"designed_pre": 0.0, "generated_pre": 0.38, "designed_post": 1.15,
                "generated_post": 0.81},
}
PAPER_GODSPEED_MALE = {"anthropomorphism": -0.86, "animacy": -0.45}


@dataclass
class SimulationConfig:
    """What a simulated study looks like. Defaults: the paper's reported figures; where the paper
    reports nothing (thresholds, trial noise) the value is an assumption, marked as such."""

    summary: dict = field(default_factory=lambda: PAPER_SUMMARY)
    paired_t: dict = field(default_factory=lambda: PAPER_PAIRED_T)
    paper_n: int = PAPER_N
    default_level_correlation: float = 0.6   # assumed: pairs the paper did not test
    trial_sd: float = 0.10                   # assumed: trial-to-trial slider noise
    slider_steps: int = 100                  # the sliders' resolution in [0, 1]
    likert_effects: dict = field(default_factory=lambda: PAPER_LIKERT_EFFECTS)
    # assumed: response distribution at the reference levels (negative, low), categories 1..5
    likert_baseline: dict = field(default_factory=lambda: {
        "attention": (0.05, 0.17, 0.23, 0.40, 0.15), "emotion": (0.06, 0.20, 0.26, 0.36, 0.12)})
    likert_participant_sd: float = 0.8       # assumed: participant intercept, log-odds
    godspeed_group: dict = field(default_factory=lambda: PAPER_GODSPEED_GROUP)
    godspeed_male: dict = field(default_factory=lambda: PAPER_GODSPEED_MALE)
    # assumed: an item's distribution for designed_pre (categories 1..5)
    godspeed_baseline: tuple = (0.08, 0.25, 0.37, 0.24, 0.06)
    godspeed_participant_var: float = 0.40   # share of latent variance: the participant
    godspeed_group_var: float = 0.20         # ... the participant in a group (rest: the item)
    sex_probs: dict = field(default_factory=lambda: {"F": 0.45, "M": 0.55, "O": 0.0, "N": 0.0})  # 9 F, 11 M
    age: tuple = (26.4, 5.36, 21, 44)         # paper: mean, SD, min, max
    experience: tuple = (6.35, 1.81, 3, 9)    # paper: mean, SD, min, max (0-10 scale)
    protocol_version: str = "simulated-1"
    start: str = "2026-03-02T09:00:00Z"


@dataclass(frozen=True)
class Components:
    """Fitted SDs of one rating's random effects (see the module docstring)."""

    participant: float
    by_v: tuple[float, float, float]
    by_a: tuple[float, float, float]
    trial: float


def _targets(config: SimulationConfig, rating: str) -> tuple[dict, dict]:
    """Target variances of level means and of paired differences between levels."""
    level_var = {f: np.square(config.summary[rating][f][1]) for f in FACTORS}
    diff_var = {}
    for f in FACTORS:
        means, sds = map(np.asarray, config.summary[rating][f])
        ts = config.paired_t.get(rating, {}).get(f, {})
        for i, j in ((0, 1), (0, 2), (1, 2)):
            if (i, j) in ts:
                sd = abs(means[j] - means[i]) * math.sqrt(config.paper_n) / abs(ts[(i, j)])
                diff_var[f, i, j] = sd ** 2
            else:
                r = config.default_level_correlation
                diff_var[f, i, j] = sds[i] ** 2 + sds[j] ** 2 - 2 * r * sds[i] * sds[j]
    return level_var, diff_var


def fit_components(config: SimulationConfig, rating: str) -> Components:
    """The random-effect SDs that best give the paper's level SDs and paired-difference SDs.

    Least squares on log variances; the trial SD is fitted too, held near ``config.trial_sd`` by
    a weak penalty (the paper's rounded figures alone cannot separate it from the rest)."""
    level_var, diff_var = _targets(config, rating)
    per_level = TRIALS_PER_CELL * len(A_LEVELS)  # trials behind one participant's level mean

    def model(theta: np.ndarray) -> np.ndarray:
        s2 = np.exp(2 * theta)  # variances: [u, bv x3, ca x3, trial]
        u2, bv, ca, e2 = s2[0], s2[1:4], s2[4:7], s2[7]
        out = [u2 + bv + ca.sum() / 9 + e2 / per_level, u2 + ca + bv.sum() / 9 + e2 / per_level]
        diffs = [(bv if f == "v_cond" else ca)[[i]] + (bv if f == "v_cond" else ca)[[j]]
                 + 2 * e2 / per_level for (f, i, j) in diff_var]
        return np.concatenate(out + diffs)

    target = np.concatenate([level_var["v_cond"], level_var["a_cond"], list(diff_var.values())])
    # Paired differences weigh more: they set the paired t statistics, hence the power.
    weight = np.concatenate([np.ones(6), np.full(len(diff_var), DIFF_WEIGHT)])

    def residuals(theta: np.ndarray) -> np.ndarray:
        prior = TRIAL_SD_PENALTY * (theta[7] - np.log(config.trial_sd))
        return np.append(weight * np.log(model(theta) / target), prior)

    start = np.append(np.full(7, np.log(0.05)), np.log(config.trial_sd))
    fit = optimize.least_squares(residuals, start, bounds=(np.log(1e-4), np.log(1.0)))
    sd = np.exp(fit.x)
    return Components(float(sd[0]), tuple(map(float, sd[1:4])), tuple(map(float, sd[4:7])),
                      float(sd[7]))


def _level_effects(config: SimulationConfig, rating: str) -> tuple[float, np.ndarray, np.ndarray]:
    """Grand mean and level effects so that both factors' marginal means are the paper's."""
    v_means = np.asarray(config.summary[rating]["v_cond"][0])
    a_means = np.asarray(config.summary[rating]["a_cond"][0])
    grand = (v_means.mean() + a_means.mean()) / 2
    return grand, v_means - grand, a_means - grand


def _design(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Each participant's 18 trials in random order: (n, 18) v and a level indices."""
    cells = np.repeat(np.arange(len(V_LEVELS) * len(A_LEVELS)), TRIALS_PER_CELL)
    order = rng.permuted(np.tile(cells, (n, 1)), axis=1)
    return order // len(A_LEVELS), order % len(A_LEVELS)


def _ordinal(latent: np.ndarray, cum_probs: np.ndarray, rng: np.random.Generator,
             noise: str = "logistic") -> np.ndarray:
    """Categories 1..5 from a latent score: thresholds are the quantiles of ``cum_probs``."""
    if noise == "logistic":
        cuts = np.log(cum_probs / (1 - cum_probs))
        eps = rng.logistic(size=latent.shape)
    else:
        cuts = stats.norm.ppf(cum_probs)
        eps = 0.0
    return 1 + (latent[..., None] + (eps[..., None] if noise == "logistic" else 0) > cuts).sum(-1)


def simulate_ratings(n: int, rng: np.random.Generator, config: SimulationConfig,
                     components: dict[str, Components] | None = None,
                     likert: bool = True) -> pd.DataFrame:
    """Part B only: one row per trial with participant, trial, v_cond, a_cond, the ratings and
    (``likert=True``) the two Likert items. The fast path for power runs."""
    components = components or {r: fit_components(config, r) for r in RATINGS}
    v_idx, a_idx = _design(n, rng)
    frame = {"participant": np.repeat([f"S{i + 1:04d}" for i in range(n)], N_TRIALS),
             "trial": np.tile(np.arange(1, N_TRIALS + 1), n),
             "v_cond": np.asarray(V_LEVELS)[v_idx].ravel(),
             "a_cond": np.asarray(A_LEVELS)[a_idx].ravel()}
    rows = np.arange(n)[:, None]
    for rating in RATINGS:
        c = components[rating]
        grand, v_eff, a_eff = _level_effects(config, rating)
        u = rng.normal(0, c.participant, (n, 1))
        b = rng.normal(0, 1, (n, 3)) * np.asarray(c.by_v)
        d = rng.normal(0, 1, (n, 3)) * np.asarray(c.by_a)
        y = (grand + v_eff[v_idx] + a_eff[a_idx] + u + b[rows, v_idx] + d[rows, a_idx]
             + rng.normal(0, c.trial, (n, N_TRIALS)))
        steps = config.slider_steps
        frame[rating] = (np.round(np.clip(y, 0, 1) * steps) / steps).ravel()
    if likert:
        for item in LIKERT_ITEMS:
            eff = config.likert_effects[item]
            latent = (np.asarray(eff["v_cond"])[v_idx] + np.asarray(eff["a_cond"])[a_idx]
                      + rng.normal(0, config.likert_participant_sd, (n, 1)))
            cum = np.cumsum(config.likert_baseline[item])[:-1]
            frame[item] = _ordinal(latent, cum, rng).ravel()
    return pd.DataFrame(frame)


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def simulated_stimuli() -> pd.DataFrame:
    """A stimulus table shaped like the real one: 36 designed and the 216-animation library."""
    rows = [{"animation": f"designed_{k:02d}", "kind": "designed", "source": f"simulated_{k:02d}",
             "n_frames": 100 + 7 * k, "fps": 25} for k in range(1, 37)]
    frames = {3: 285, 4: 380, 5: 475}  # frames per sampling radius
    for v, c in zip(V_LEVELS, (0.0, 0.5, 1.0)):
        for a, radius in zip(A_LEVELS, (3, 4, 5)):
            for axis in ("LD1", "LD2", "LD3"):
                for lon in range(8):
                    rows.append({"animation": f"gen_{v}_{a}_{axis}_{lon}", "kind": "generated",
                                 "v_cond": v, "a_cond": a, "c": c, "radius": float(radius),
                                 "axis": axis, "longitude": lon, "n_frames": frames[radius],
                                 "fps": 25, "checkpoint": _sha("simulated checkpoint")})
    df = pd.DataFrame(rows)
    df["sha256"] = [_sha(f"simulated {a}") for a in df["animation"]]
    df["longitude"] = df["longitude"].astype("Int64")
    return df


def _truncated(rng: np.random.Generator, spec: tuple, n: int) -> np.ndarray:
    mean, sd, lo, hi = spec
    return np.clip(np.round(rng.normal(mean, sd, n)), lo, hi).astype(int)


def simulate_study(n: int, seed: int, config: SimulationConfig | None = None) -> StudyData:
    """A whole simulated study of ``n`` participants, reproducible from ``seed``."""
    if n < 1:
        raise ValueError(f"n must be at least 1 participant, got {n}")
    config = config or SimulationConfig()
    rng = np.random.default_rng(seed)
    start = pd.Timestamp(config.start)
    pids = [f"S{i + 1:04d}" for i in range(n)]
    sex_levels = list(config.sex_probs)
    sex_p = np.asarray([config.sex_probs[s] for s in sex_levels], dtype=float)
    began = [start + pd.Timedelta(minutes=50 * i) for i in range(n)]
    participants = pd.DataFrame({
        "participant": pids, "sex": rng.choice(sex_levels, n, p=sex_p / sex_p.sum()),
        "age": _truncated(rng, config.age, n), "robot_experience": _truncated(rng, config.experience, n),
        "started_at": began, "completed_at": [t + pd.Timedelta(minutes=42) for t in began],
        "completed": True, "protocol_version": config.protocol_version})

    stimuli = simulated_stimuli()
    ratings = simulate_ratings(n, rng, config)
    ratings["participant"] = np.repeat(pids, N_TRIALS)
    presentations, godspeed = [], []
    designed = stimuli.loc[stimuli["kind"] == "designed", "animation"].to_numpy()
    generated = stimuli.loc[stimuli["kind"] == "generated", "animation"].to_numpy()
    # Part B: 2 of the 24 library animations of each cell, never repeated for a participant.
    per_cell = len(generated) // (len(V_LEVELS) * len(A_LEVELS))  # library order is by cell
    cell = (np.asarray([V_LEVELS.index(v) for v in ratings["v_cond"]]) * len(A_LEVELS)
            + np.asarray([A_LEVELS.index(a) for a in ratings["a_cond"]])).reshape(n, N_TRIALS)
    animations = np.empty((n, N_TRIALS), dtype=object)
    for i, pid in enumerate(pids):
        d = rng.permutation(designed)[:18]                 # A and C: different designed ones
        seen = np.zeros(cell.max() + 1, dtype=int)
        picks = rng.permuted(np.tile(np.arange(per_cell), (cell.max() + 1, 1)), axis=1)
        for t, k in enumerate(cell[i]):
            animations[i, t] = generated[k * per_cell + picks[k, seen[k]]]
            seen[k] += 1
        rest = rng.permutation(np.setdiff1d(generated, animations[i]))
        sets = {("A", "designed"): d[:9], ("C", "designed"): d[9:],
                ("A", "generated"): rest[:9], ("C", "generated"): rest[9:18]}
        presentations += [(pid, "practice", None, k, a) for k, a in enumerate(rest[18:21], start=1)]
        for (part, s), anims in sets.items():
            presentations += [(pid, part, s, k, a) for k, a in enumerate(anims, start=1)]
        presentations += [(pid, "B", "generated", k, a) for k, a in enumerate(animations[i], start=1)]
        godspeed += _godspeed_answers(pid, participants.at[i, "sex"], began[i], rng, config)
    animations = animations.ravel()
    ratings["animation"] = animations
    t0 = pd.DatetimeIndex(np.repeat(pd.DatetimeIndex(began), N_TRIALS)) + pd.Timedelta(minutes=12)
    shown = t0 + pd.to_timedelta((ratings["trial"].to_numpy() - 1) * 70, unit="s")
    ratings["plays_rating"] = 1 + rng.binomial(1, 0.25, len(ratings))
    ratings["plays_likert"] = rng.binomial(1, 0.15, len(ratings))
    ratings["shown_at"] = shown
    ratings["rated_at"] = shown + pd.to_timedelta(rng.integers(20, 40, len(ratings)), unit="s")
    ratings["answered_at"] = ratings["rated_at"] + pd.to_timedelta(rng.integers(5, 15, len(ratings)), unit="s")
    ratings["protocol_version"] = config.protocol_version
    presentations = pd.DataFrame(presentations, columns=["participant", "part", "set", "position", "animation"])
    presentations["protocol_version"] = config.protocol_version
    godspeed = pd.DataFrame(godspeed, columns=["participant", "part", "set", "scale", "item", "score", "answered_at"])
    godspeed["protocol_version"] = config.protocol_version
    tables = [participants, ratings, godspeed, stimuli, presentations]
    for df in tables:
        df["simulated"] = True
    return StudyData(participants=participants, ratings=ratings, godspeed=godspeed,
                     stimuli=stimuli, presentations=presentations, simulated=True,
                     protocol_version=config.protocol_version,
                     notes=[f"simulated study: {n} participants, seed {seed}"])


def _godspeed_answers(pid: str, sex: str, began: pd.Timestamp, rng: np.random.Generator,
                      config: SimulationConfig) -> list[tuple]:
    """Parts A and C: every item of both scales for both sets. Log-odds effects are put on the
    latent normal scale by dividing by the logistic SD (pi / sqrt(3))."""
    rows = []
    cum = np.cumsum(config.godspeed_baseline)[:-1]
    item_var = 1 - config.godspeed_participant_var - config.godspeed_group_var
    for scale in SCALES:
        u = rng.normal(0, math.sqrt(config.godspeed_participant_var))
        male = config.godspeed_male[scale] if sex == "M" else 0.0
        for group in GROUPS:
            s, phase = group.split("_")
            part = "A" if phase == "pre" else "C"
            shift = (config.godspeed_group[scale][group] + male) / (math.pi / math.sqrt(3))
            w = rng.normal(0, math.sqrt(config.godspeed_group_var))
            items = GODSPEED_ITEMS[scale]
            latent = shift + u + w + rng.normal(0, math.sqrt(item_var), len(items))
            scores = _ordinal(latent, cum, rng, noise="none")
            when = began + pd.Timedelta(minutes=4 if part == "A" else 36)
            when += pd.Timedelta(minutes=2 if s == "generated" else 0)
            rows += [(pid, part, s, scale, item, int(sc), when) for item, sc in zip(items, scores)]
    return rows


def write_simulated_study(n: int, seed: int, out: str | Path,
                          config: SimulationConfig | None = None) -> Path:
    """Simulate a study and write it as an export directory (``analysis.io`` format)."""
    from analysis.io import write_study_dir
    return write_study_dir(simulate_study(n, seed, config), out)
