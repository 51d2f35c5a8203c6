"""What the live dashboard shows: every participant's position, plays, active time and heartbeat,
their data-quality flags, and the robot's state. Plain dicts, so the page and its JSON poll
render the same thing."""
from __future__ import annotations

from datetime import datetime

from django.db.models import Count, Max
from django.utils import timezone

from study import protocol as proto
from study.experimenter import active_time, quality
from study.lab import robot as lab_robot
from study.models import Participant, Study
from study.online import recruitment
from study.participant import plan

# A participant whose page has not been heard from for this long is shown as away (seconds);
# the participant page sends a heartbeat well within it.
AWAY_AFTER_S = 60

# What the dashboard hears from a page: page loads and heartbeats (``last_seen_at``) and the
# page's play reports (the page skips a heartbeat when it has just reported a play).
LAST_PLAY = {"last_play_started": Max("plays__started_at"), "last_play_ended": Max("plays__ended_at")}


def last_heard(participant: Participant, *play_times: datetime | None) -> datetime | None:
    """The latest of the participant's ``last_seen_at`` and the given play times."""
    times = [t for t in (participant.last_seen_at, *play_times) if t is not None]
    return max(times) if times else None


def _seconds(start: datetime | None, end: datetime | None) -> float | None:
    return None if start is None or end is None else round((end - start).total_seconds(), 1)


# What the participant is doing at each kind of step, in the words of the participant's pages.
STEP_WORDS = {
    "consent": "consent", "demographics": "about you", "intro": "introduction", "watch": "watching",
    "godspeed": "questionnaire", "rate": "sliders", "likert": "statements", "debrief": "debrief",
}
PART_NAMES = {"A": "Part A", "practice": "Practice", "B": "Part B", "C": "Part C"}


def describe_step(step: dict, counts: proto.Protocol) -> str:
    """A step as the participant's pages name it: "Part A · series 2 of 2 · questionnaire",
    "Part B · trial 4 of 18 · sliders", "consent"."""
    kind, part = step["kind"], step.get("part")
    words = STEP_WORDS[kind]
    if kind in ("watch", "godspeed"):
        return f"{PART_NAMES[part]} · series {step['position']} of {len(proto.SETS)} · {words}"
    if part == "attention":  # an instructed-response check between two Part B trials
        return f"Part B · attention check {step['position']} · {words}"
    if kind in ("rate", "likert"):
        total = counts.practice_trials if part == "practice" else counts.rating_trials
        return f"{PART_NAMES[part]} · trial {step['position']} of {total} · {words}"
    if kind == "intro":
        return f"{PART_NAMES[part]} · {words}"
    return words


def position(participant: Participant) -> dict:
    """Where the participant is: the step's kind, part and trial position, the step's number out
    of all steps (both counted from 1), and ``label``, the same in the participant's words
    ("finished" once completed, "not started" before Start)."""
    step = participant.current_step or {}
    n_steps = len(participant.steps)
    if participant.status == Participant.Status.COMPLETED:
        label = "finished"
    elif not step:
        label = "not started"
    else:
        counts = proto.Protocol(**participant.plan["protocol"]) if participant.plan else participant.study.protocol
        label = describe_step(step, counts)
    return {
        "kind": "finished" if participant.status == Participant.Status.COMPLETED else step.get("kind", "not started"),
        "part": step.get("part", ""),
        "trial": step.get("position"),
        "step": participant.step + 1 if step else None,
        "steps": n_steps,
        "label": label,
    }


def participant_row(participant: Participant, flags: list[quality.Flag], plays: int,
                    now: datetime | None = None, last_play: tuple[datetime | None, ...] = (),
                    active_s: float | None = None) -> dict:
    """One line of the dashboard; ``last_play``: the times of the participant's latest play
    start and end (``LAST_PLAY``); ``active_s``: their active time (``active_time``), shown as
    ``active_minutes``."""
    now = now or timezone.now()
    seen = last_heard(participant, *last_play)
    return {
        "participant": participant.code,
        "kind": participant.kind,  # participant, preview or bot: the page marks the last two
        "status": participant.status,
        "status_label": participant.get_status_display(),
        "position": position(participant),
        "plays": plays,
        "active_minutes": active_time.minutes(active_s),
        "heartbeat_age_s": _seconds(seen, now),
        "away": participant.status == Participant.Status.STARTED
                and (seen is None or (now - seen).total_seconds() > AWAY_AFTER_S),
        "excluded": participant.excluded,
        "abandoned": participant.abandoned_at is not None,
        "exclusion_reason": participant.exclusion_reason,
        "flags": [f.as_dict() for f in flags],
    }


def start_problem(study: Study) -> str:
    """Why a participant of ``study`` pressing Start now would be refused (the stored library
    cannot satisfy the study's counts), or "" when Start works."""
    try:
        plan.check_pool(plan.Pool.from_database(), study.protocol)
    except plan.PlanError as exc:
        return str(exc)
    return ""


def study_dashboard(study: Study) -> dict:
    """The whole dashboard of ``study``."""
    now = timezone.now()
    participants = list(study.participants.annotate(n_plays=Count("plays"), **LAST_PLAY).order_by("created_at", "id"))
    flags = quality.study_flags(study)
    active = active_time.active_by_participant(study.participants.all())
    rows = [participant_row(p, flags.get(p.id, []), p.n_plays, now, (p.last_play_started, p.last_play_ended),
                            active.get(p.id)) for p in participants]
    # The counts are of people: previews and bots are counted apart (and marked in their rows).
    people = [(p, r) for p, r in zip(participants, rows) if p.kind == Participant.Kind.PARTICIPANT]
    counts = {s.value: 0 for s in Participant.Status}
    for p, _ in people:
        counts[p.status] += 1
    tests = {"previews": sum(p.kind == Participant.Kind.PREVIEW for p in participants),
             "bots": sum(p.kind == Participant.Kind.BOT for p in participants)}
    return {
        "study": study.name,
        "now": now.isoformat(),
        "cannot_start": start_problem(study),
        "status_labels": {s.value: s.label for s in Participant.Status},
        "counts": {**counts, "excluded": sum(p.excluded for p, _ in people), "flagged": sum(bool(r["flags"]) for _, r in people),
                   **tests},
        # Online studies (issue 16): failed attention checks, abandoned open-link participants, the cap.
        "online": {"attention_failed": sum(any(f["code"] == "attention_failed" for f in r["flags"]) for _, r in people),
                   "abandoned": sum(r["abandoned"] for _, r in people),
                   "open_link": recruitment.slots(study) if study.open_link else None},
        "robot": lab_robot.robot_state(study),
        "participants": rows,
    }
