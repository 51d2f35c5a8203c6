"""The participant's progress (study/participant/progress.py): positions from 1, the protocol's words."""
from __future__ import annotations

import pytest

from study import protocol
from study.participant.progress import progress_of

PAPER = protocol.Protocol()
ORDER = {"A": ["designed", "generated"], "C": ["generated", "designed"]}


def plan_of(counts: protocol.Protocol) -> dict:
    return {"protocol": counts.as_dict(), "steps": counts.steps(ORDER)}


def index_of(plan: dict, kind: str, part: str | None = None, position: int | None = None) -> int:
    return next(i for i, s in enumerate(plan["steps"])
                if s["kind"] == kind and part in (None, s.get("part")) and position in (None, s.get("position")))


def test_the_first_step_is_1_and_the_debrief_is_the_last():
    """Consent is step 1 of the plan's steps and the debrief is step N of N (finished)."""
    plan = plan_of(PAPER)
    n = len(plan["steps"])
    first, last = progress_of(plan, 0), progress_of(plan, n - 1)
    assert (first.position, first.total, first.label, first.finished) == (1, n, "Information and consent", False)
    assert (last.position, last.total, last.label, last.finished) == (n, n, "Finished", True)


def test_labels_under_the_papers_counts():
    """Under the paper's counts a Part B trial reads "Part B, trial 4 of 18", a practice trial
    "Part B: practice, trial 2 of 3" and a Godspeed series "Part C, series 2 of 2"."""
    plan = plan_of(PAPER)
    assert progress_of(plan, index_of(plan, "rate", "B", 4)).label == "Part B, trial 4 of 18"
    assert progress_of(plan, index_of(plan, "likert", "B", 18)).label == "Part B, trial 18 of 18"
    assert progress_of(plan, index_of(plan, "rate", "practice", 2)).label == "Part B: practice, trial 2 of 3"
    assert progress_of(plan, index_of(plan, "godspeed", "C", 2)).label == "Part C, series 2 of 2"
    assert progress_of(plan, index_of(plan, "intro", "B")).label == "Part B"


def test_labels_follow_the_plans_own_counts():
    """A study's counts (stored with the plan) give the totals: 2 per cell is 18 trials, 1 is 9."""
    plan = plan_of(protocol.Protocol(trials_per_cell=1, practice_trials=1))
    assert progress_of(plan, index_of(plan, "rate", "B", 9)).label == "Part B, trial 9 of 9"
    assert progress_of(plan, index_of(plan, "rate", "practice", 1)).label == "Part B: practice, trial 1 of 1"


@pytest.mark.parametrize("index", [-1, 57])
def test_a_step_outside_the_plan_is_refused(index):
    """A step index outside the plan raises ValueError naming the index and the plan's length."""
    with pytest.raises(ValueError, match=rf"step {index} is outside the plan's 57 steps"):
        progress_of(plan_of(PAPER), index)
