"""Where a participant is in the study, as the participant's pages show it: the step's position
in the plan, counted from 1, and a label in the protocol's words ("Part B, trial 4 of 18")."""
from __future__ import annotations

from dataclasses import dataclass

from study import protocol
from study.wording.texts import Wording


@dataclass(frozen=True)
class Progress:
    position: int  # the current step, 1 = the first (consent); total = the debrief
    total: int  # the plan's steps
    label: str  # "Part B, trial 4 of 18"

    @property
    def finished(self) -> bool:
        return self.position == self.total


def step_label(step: dict, counts: protocol.Protocol, wording: Wording | None = None) -> str:
    """The progress line of ``step`` (a dict of ``Protocol.steps``) under ``counts``, in the active
    language with ``wording``'s overrides (default: the protocol's wording)."""
    wording = wording or Wording()
    kind, part = step["kind"], step.get("part")
    if kind == "intro":
        return wording[f"intro.{part}.title"]
    if kind in ("watch", "godspeed"):
        total = len(protocol.SETS)
    elif kind in ("rate", "likert"):
        kind, total = part, counts.practice_trials if part == "practice" else counts.rating_trials
    else:
        total = 0
    return wording.format(f"progress.{kind}", part=part, position=step.get("position"), total=total)


def progress_of(plan: dict, index: int, wording: Wording | None = None) -> Progress:
    """The progress of a participant at step ``index`` (0-based, ``Participant.step``) of ``plan``."""
    steps = plan["steps"]
    if not 0 <= index < len(steps):
        raise ValueError(f"step {index} is outside the plan's {len(steps)} steps")
    return Progress(index + 1, len(steps), step_label(steps[index], protocol.Protocol(**plan["protocol"]), wording))
