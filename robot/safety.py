"""Make an animation safe to send to a Pepper: the safety layer every robot applies.

- NaN or infinite values are refused (:class:`UnsafeAnimationError` names the frame and column).
- Joints are clamped to the NAOqi limits, LEDs to [0, 1]; each clamped column is reported.
- No joint moves faster than ``velocity_fraction`` (default 70 %) of its maximum velocity
  (``robot.pepper.MAX_VELOCITY``, from the URDF). Where frames would exceed that, the animation
  is slowed there only (``slow_down="segments"``, the default): a local time warp
  (:func:`local_warp`) stretches each segment that is too fast just enough, and eases the
  playback rate into and out of it over ``RAMP_SEGMENTS`` segments on each side with a cosine
  ramp, so the speed changes smoothly and the rest of the animation keeps its designed timing.
  The warning (in the play report) names each slowed stretch (frames and seconds), its fastest
  joint and the seconds it adds. ``slow_down="animation"`` instead time-scales the whole
  animation by one factor, just enough for its fastest joint. Joints and LEDs stay together.
- The virtual Pepper plays the same timeline: the page's animation JSON carries the warped
  frame times (``study.stimuli.served``, from :func:`play_times`), so a browser study and a lab
  study show a stimulus at the same speed.
- The robot ramps from its current posture to the first frame: the first key is placed at
  ``ramp`` seconds, long enough that no joint exceeds ``ramp_speed_fraction`` of its maximum
  velocity and at least ``min_ramp`` seconds; NAOqi's interpolation makes the ramp smooth.
- KneePitch: ``knee="animation"`` (the default) plays the animation's KneePitch (clamped like
  every joint); ``knee="standinit"`` holds it at StandInit throughout. The knee carries Pepper's
  whole upper body, so a lab that prefers not to move it can choose ``standinit``; the recorded
  animations only move it a few hundredths of a radian.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from robot.animation import Animation
from robot.pepper import JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS, MAX_VELOCITY, STAND_INIT

KNEE_MODES = ("animation", "standinit")
SLOW_DOWN_MODES = ("segments", "animation")
RAMP_SEGMENTS = 5  # segments (0.2 s at 25 fps) over which the playback rate eases into and out of a slowed stretch
DEFAULT_VELOCITY_FRACTION = 0.7  # of the URDF maximum: headroom for NAOqi's interpolation and tracking
CLAMP_NOISE_RAD = 1e-6  # a clamp by less is float32 rounding, not reported (the report shows 1e-4 rad)
_LOWER = np.array([JOINT_LIMITS[n][0] for n in JOINT_NAMES])
_UPPER = np.array([JOINT_LIMITS[n][1] for n in JOINT_NAMES])
_VMAX = np.array([MAX_VELOCITY[n] for n in JOINT_NAMES])  # rad/s (hands: fraction/s)


class UnsafeAnimationError(ValueError):
    """An animation the robot must not play (NaN, infinite values, bad settings)."""


@dataclass(frozen=True)
class SafetySettings:
    """How the safety layer treats an animation (see the module docstring)."""

    knee: str = "animation"
    velocity_fraction: float = DEFAULT_VELOCITY_FRACTION  # of the URDF maximum velocity, within the animation
    slow_down: str = "segments"        # "segments": a local time warp where too fast; "animation": one scale for all
    ramp_speed_fraction: float = 0.25  # of the maximum velocity, for the ramp to frame 0
    min_ramp: float = 0.5              # seconds

    def __post_init__(self) -> None:
        if self.knee not in KNEE_MODES:
            raise UnsafeAnimationError(f"knee must be one of {KNEE_MODES}, got {self.knee!r}")
        if self.slow_down not in SLOW_DOWN_MODES:
            raise UnsafeAnimationError(f"slow_down must be one of {SLOW_DOWN_MODES}, got {self.slow_down!r}")
        for name in ("velocity_fraction", "ramp_speed_fraction"):
            if not 0 < getattr(self, name) <= 1:
                raise UnsafeAnimationError(f"{name} must be in (0, 1], got {getattr(self, name)!r}")
        if not self.min_ramp > 0:
            raise UnsafeAnimationError(f"min_ramp must be positive, got {self.min_ramp!r}")


@dataclass
class SafeTimeline:
    """An animation as the robot will play it: ``joints`` (n, 17) radians within the limits,
    ``leds`` (n, 48) in [0, 1], ``times`` (n,) seconds from the start of the play, strictly
    increasing, ``times[0] == ramp``."""

    animation_id: str
    joints: np.ndarray
    leds: np.ndarray
    times: np.ndarray
    ramp: float
    warnings: list[str] = field(default_factory=list)

    @property
    def duration(self) -> float:
        """Seconds from the start of the play to the last key."""
        return float(self.times[-1])

    def posture_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Joints (17,) and LEDs (48,) at ``t`` seconds, linearly interpolated between keys
        (before the first key: the first frame)."""
        joints = np.array([np.interp(t, self.times, self.joints[:, j]) for j in range(len(JOINT_NAMES))])
        leds = np.array([np.interp(t, self.times, self.leds[:, k]) for k in range(len(LED_COLUMNS))])
        return joints, leds


def _refuse_non_finite(values: np.ndarray, columns: tuple[str, ...], animation_id: str) -> None:
    bad = np.argwhere(~np.isfinite(values))
    if len(bad):
        frame, col = bad[0]
        raise UnsafeAnimationError(
            f"animation {animation_id!r}: frame {frame}, column {columns[col]}: "
            f"{values[frame, col]!r} is not a finite number ({len(bad)} such values); refusing to play")


def make_safe(animation: Animation, current: Mapping[str, float] | None = None,
              settings: SafetySettings = SafetySettings()) -> SafeTimeline:
    """The :class:`SafeTimeline` for ``animation`` starting from posture ``current``
    (joint -> radians; StandInit when not given)."""
    aid = animation.id
    _refuse_non_finite(animation.joints, JOINT_NAMES, aid)
    _refuse_non_finite(animation.leds, LED_COLUMNS, aid)
    warnings: list[str] = []

    joints = np.clip(animation.joints, _LOWER, _UPPER)
    excess = np.abs(joints - animation.joints)
    # Every value is clamped, but only clamps beyond float32 rounding are reported: the dataset
    # stores angles recorded at a limit as float32, up to 4e-8 rad past the float64 limit.
    for j in np.flatnonzero((excess > CLAMP_NOISE_RAD).any(axis=0)):
        warnings.append(f"{JOINT_NAMES[j]} clamped to its limits in {(excess[:, j] > CLAMP_NOISE_RAD).sum()} frames "
                        f"(by up to {excess[:, j].max():.4f} rad)")
    if settings.knee == "standinit":
        joints[:, JOINT_NAMES.index("KneePitch")] = STAND_INIT["KneePitch"]
    leds = np.clip(animation.leds, 0.0, 1.0)
    if (leds != animation.leds).any():
        warnings.append(f"eye LEDs clamped to [0, 1] in {(leds != animation.leds).any(axis=1).sum()} frames")

    dt = _segment_durations(joints, animation.fps, settings, warnings)
    start = np.array([(current or STAND_INIT).get(n, STAND_INIT[n]) for n in JOINT_NAMES], dtype=float)
    ramp = max(settings.min_ramp, float((np.abs(joints[0] - start) / (_VMAX * settings.ramp_speed_fraction)).max()))
    times = ramp + np.concatenate([[0.0], np.cumsum(dt)])
    return SafeTimeline(aid, joints, leds, times, ramp, warnings)


def time_scale(joints: np.ndarray, fps: float, velocity_fraction: float = DEFAULT_VELOCITY_FRACTION) -> float:
    """The factor (>= 1) by which an animation of ``joints`` (n, 17) at ``fps`` must be slowed as a
    whole so that no joint exceeds ``velocity_fraction`` of its URDF maximum velocity (1: none)."""
    if len(joints) < 2:
        return 1.0
    peak = (np.abs(np.diff(joints, axis=0)) * fps / (_VMAX * velocity_fraction)).max()
    return max(1.0, float(peak))


@dataclass(frozen=True)
class SlowedStretch:
    """Consecutive segments ``first``..``last`` (frame ``first`` to frame ``last + 1``) that the
    local time warp lengthens: ``peak`` is the largest factor, ``added`` the seconds it adds, and
    the fastest joint there moved at ``speed`` rad/s, ``fraction`` of its URDF maximum."""

    first: int
    last: int
    peak: float
    added: float
    joint: str
    speed: float
    fraction: float

    def describe(self, fps: float, velocity_fraction: float) -> str:
        # Enough digits that a barely-too-fast stretch does not read "x1.00, adding 0.000 s".
        peak = f"{self.peak:.2f}" if self.peak >= 1.01 else f"{self.peak:.4f}"
        added = f"{self.added:.3f} s" if self.added >= 5e-4 else f"{self.added * 1000:.2f} ms"
        return (f"slowed frames {self.first}-{self.last + 1} ({self.first / fps:.2f}-{(self.last + 1) / fps:.2f} s "
                f"of the animation) by up to x{peak}, adding {added}: {self.joint} moved at "
                f"{self.speed:.2f} rad/s there, {self.fraction:.0%} of its URDF maximum (the limit is "
                f"{velocity_fraction:.0%})")


def local_warp(joints: np.ndarray, fps: float,
               velocity_fraction: float = DEFAULT_VELOCITY_FRACTION) -> tuple[np.ndarray, list[SlowedStretch]]:
    """Seconds of each of the ``n - 1`` segments of ``joints`` (n, 17) at ``fps`` after the local
    time warp, and the stretches it slowed.

    A segment whose fastest joint needs ``r`` times its nominal 1 / fps to stay within
    ``velocity_fraction`` of its URDF maximum gets factor ``r``; segment ``s`` at ``d``
    segments from it gets ``1 + (r - 1) * w(d)``, with the cosine ramp
    ``w(d) = (1 + cos(pi * d / (RAMP_SEGMENTS + 1))) / 2`` up to ``RAMP_SEGMENTS``; the
    largest such factor wins. Every factor is at least ``r`` where needed and the rate changes
    gradually, so the warp only ever slows (never faster than as designed). Hand-written: no
    library warps a keyframe timeline to a per-segment speed bound.
    """
    nominal = 1.0 / fps
    n_seg = max(len(joints) - 1, 0)
    if n_seg == 0:
        return np.zeros(0), []
    vmax = _VMAX * velocity_fraction
    steps = np.abs(np.diff(joints, axis=0))                 # (n - 1, 17) radians per segment
    need = np.maximum(1.0, (steps / vmax).max(axis=1) / nominal)  # factor each segment needs alone
    factor = np.ones(n_seg)
    ramp = 0.5 * (1 + np.cos(np.pi * np.arange(RAMP_SEGMENTS + 1) / (RAMP_SEGMENTS + 1)))  # w(0) = 1
    for k in np.flatnonzero(need > 1.0):
        lo, hi = max(0, k - RAMP_SEGMENTS), min(n_seg, k + RAMP_SEGMENTS + 1)
        factor[lo:hi] = np.maximum(factor[lo:hi], 1 + (need[k] - 1) * ramp[np.abs(np.arange(lo, hi) - k)])
    dt = nominal * factor
    stretches = []
    slowed = factor > 1.0
    edges = np.flatnonzero(np.diff(np.concatenate([[False], slowed, [False]]).astype(int)))
    for first, stop in zip(edges[::2], edges[1::2]):
        worst = first + int(np.argmax(need[first:stop]))
        j = int(np.argmax(steps[worst] / vmax))
        speed = float(steps[worst, j] * fps)
        stretches.append(SlowedStretch(int(first), int(stop - 1), float(factor[first:stop].max()),
                                       float((dt[first:stop] - nominal).sum()), JOINT_NAMES[j], speed,
                                       speed / float(_VMAX[j])))
    return dt, stretches


def play_times(animation: Animation, settings: "SafetySettings | None" = None) -> np.ndarray:
    """Seconds of each frame from frame 0 as the robot plays ``animation`` (its safe timeline
    without the ramp in): what the virtual Pepper follows, so both play the same timeline."""
    safe = make_safe(animation, settings=settings or SafetySettings())
    return safe.times - safe.ramp


def _segment_durations(joints: np.ndarray, fps: float, settings: SafetySettings, warnings: list[str]) -> np.ndarray:
    """Seconds of each of the ``n - 1`` segments: 1 / fps, slowed as ``settings.slow_down`` says
    where a joint would exceed ``velocity_fraction`` of its maximum velocity; appends the warnings."""
    if settings.slow_down == "segments":
        dt, stretches = local_warp(joints, fps, settings.velocity_fraction)
        warnings += [s.describe(fps, settings.velocity_fraction) for s in stretches]
        return dt
    nominal = np.full(max(len(joints) - 1, 0), 1.0 / fps)
    scale = time_scale(joints, fps, settings.velocity_fraction)
    if scale <= 1.0:
        return nominal
    vmax = _VMAX * settings.velocity_fraction
    steps = np.abs(np.diff(joints, axis=0))
    worst = int(np.argmax((steps / vmax).max(axis=1)))
    wj = int(np.argmax(steps[worst] / vmax))
    dt = nominal * scale
    warnings.append(f"slowed the whole animation by x{_factor(scale)} ({_seconds(nominal.sum(), dt.sum())}; "
                    f"fastest: {JOINT_NAMES[wj]} at {steps[worst, wj] * fps:.2f} rad/s in frames {worst}-{worst + 1}, "
                    f"{settings.velocity_fraction:.0%} of its URDF maximum is {vmax[wj]:.2f} rad/s)")
    return dt


def _factor(scale: float) -> str:
    """``scale`` (> 1) with the decimals it takes not to read as 1.000 (1.0002, 2.135)."""
    decimals = 3
    while round(scale, decimals) == 1.0 and decimals < 8:
        decimals += 1
    return f"{scale:.{decimals}f}"


def _seconds(before: float, after: float) -> str:
    """``before -> after`` in seconds, with the added time in ms when it would not show."""
    text = f"{before:.2f} s -> {after:.2f} s"
    return text if round(after - before, 2) else f"{text}, +{(after - before) * 1000:.1f} ms"
