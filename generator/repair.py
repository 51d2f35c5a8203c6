"""Recording glitches of the designed animations, found and repaired by one deterministic rule.

A few of the 36 recorded REBL-Pepper animations jump by 0.2-0.5 rad in one frame between much
slower frames, faster than the joint can move at all (its URDF velocity limit,
``robot.pepper.MAX_VELOCITY``): the recording missed time there. Played as recorded, the
robot's safety layer must slow that moment a lot; in the browser the virtual Pepper would show a
jump no Pepper can make.

The rule (``RULE``): a segment (frame ``s`` to ``s + 1``) in which some joint moves faster than
its own URDF maximum, while that joint's neighbouring segments (``s - 1`` and ``s + 1``) stay
within it, is a single-frame spike. Its frame is replaced, all 17 joints together, by the linear
interpolation of its two neighbours: the frame after the jump (``s + 1``, from ``s`` and
``s + 2``), or for an out-and-back spike (the joint goes and comes back) the frame in between.
A jump in the last segment repairs frame ``s`` instead. The eye LEDs are left as recorded. One
pass, in frame order; a frame is repaired at most once. The dataset's files are never changed:
the repair is applied when the designed stimuli are built (``generator.designed``), and every
repair is listed in the animation's ``meta["repairs"]`` (``library_report``, the study export's
codebook).

Hand-written: the rule is specific to this dataset's glitches, and no library has it.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from robot.animation import Animation
from robot.pepper import JOINT_NAMES, MAX_VELOCITY

RULE = ("single-frame spike beyond the joint's URDF velocity limit (neighbouring segments within it): "
        "the frame is interpolated from its two neighbours, all joints, LEDs kept (generator/repair.py)")
RULE_VERSION = 1
_VMAX = np.array([MAX_VELOCITY[n] for n in JOINT_NAMES])


@dataclass(frozen=True)
class Repair:
    """One repaired frame: ``joint`` moved at ``speed`` rad/s (``fraction`` of its URDF maximum)
    in segment ``segment`` (frame ``segment`` to ``segment + 1``); ``frame`` was interpolated."""

    animation: str
    frame: int
    segment: int
    joint: str
    speed: float
    fraction: float

    def as_dict(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in asdict(self).items()}

    def describe(self) -> str:
        return (f"{self.animation}: frame {self.frame} interpolated from its neighbours ({self.joint} moved at "
                f"{self.speed:.2f} rad/s in frames {self.segment}-{self.segment + 1}, {self.fraction:.0%} of its "
                f"URDF maximum)")


def find_spikes(joints: np.ndarray, fps: float, animation_id: str = "") -> list[Repair]:
    """The repairs the rule makes to ``joints`` (n, 17) at ``fps``, in frame order."""
    n = len(joints)
    if n < 3:
        return []
    velocity = np.diff(joints, axis=0) * fps           # (n - 1, 17) rad/s
    over = np.abs(velocity) > _VMAX                     # beyond the joint's own limit
    repairs: list[Repair] = []
    done: set[int] = set()
    for s in range(n - 1):
        joints_over = np.flatnonzero(over[s])
        if not len(joints_over):
            continue
        j = int(joints_over[np.argmax(np.abs(velocity[s, joints_over]) / _VMAX[joints_over])])
        before = s > 0 and over[s - 1, j]
        after = s < n - 2 and over[s + 1, j]
        back = after and np.sign(velocity[s + 1, j]) == -np.sign(velocity[s, j])
        if before or (after and not back):
            continue  # not a single-frame spike: a fast movement (left to the safety layer)
        frame = s + 1 if s + 1 < n - 1 else s
        if frame in done or frame == 0:
            continue
        done.add(frame)
        speed = float(abs(velocity[s, j]))
        repairs.append(Repair(animation_id, frame, s, JOINT_NAMES[j], speed, speed / float(_VMAX[j])))
    return repairs


def repaired(animation: Animation) -> Animation:
    """``animation`` with the rule's repairs applied (a copy; the same object when none apply),
    each listed in ``meta["repairs"]`` with ``meta["repair_rule"]``."""
    repairs = find_spikes(animation.joints, animation.fps, animation.id)
    if not repairs:
        return animation
    joints = animation.joints.copy()
    for r in repairs:  # each frame from the recorded neighbours, so the order does not matter
        joints[r.frame] = 0.5 * (animation.joints[r.frame - 1] + animation.joints[r.frame + 1])
    meta = {**animation.meta, "repairs": [r.as_dict() for r in repairs], "repair_rule": RULE_VERSION}
    return Animation(animation.id, joints, animation.leds.copy(), animation.fps, meta)


def repairs_of(animation: Animation) -> list[dict]:
    """The repairs listed in ``animation.meta`` (empty for an unrepaired one)."""
    return list(animation.meta.get("repairs") or [])
