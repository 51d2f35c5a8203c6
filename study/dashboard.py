"""What the live dashboard shows: every participant's position, plays, time spent and heartbeat,
their data-quality flags, and the robot's state. Plain dicts, so the page and its JSON poll
render the same thing."""
from __future__ import annotations

from datetime import datetime

from django.db.models import Count, Max
from django.utils import timezone

from study import lab_robot, quality, recruitment
from study.models import Participant, Study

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


def position(participant: Participant) -> dict:
    """Where the participant is: the step's kind, part and trial position (1-based), and the
    step's index out of all steps."""
    step = participant.current_step or {}
    return {
        "kind": step.get("kind", "done" if participant.status == Participant.Status.COMPLETED else "not started"),
        "part": step.get("part", ""),
        "trial": step.get("position"),
        "step": participant.step,
        "steps": len(participant.steps),
    }


def participant_row(participant: Participant, flags: list[quality.Flag], plays: int,
                    now: datetime | None = None, last_play: tuple[datetime | None, ...] = ()) -> dict:
    """One line of the dashboard; ``last_play``: the times of the participant's latest play
    start and end (``LAST_PLAY``)."""
    now = now or timezone.now()
    end = participant.completed_at or (now if participant.started_at else None)
    seen = last_heard(participant, *last_play)
    return {
        "participant": participant.code,
        "status": participant.status,
        "position": position(participant),
        "plays": plays,
        "time_spent_s": _seconds(participant.started_at, end),
        "heartbeat_age_s": _seconds(seen, now),
        "away": participant.status == Participant.Status.STARTED
                and (seen is None or (now - seen).total_seconds() > AWAY_AFTER_S),
        "excluded": participant.excluded,
        "abandoned": participant.abandoned_at is not None,
        "exclusion_reason": participant.exclusion_reason,
        "flags": [f.as_dict() for f in flags],
    }


def study_dashboard(study: Study) -> dict:
    """The whole dashboard of ``study``."""
    now = timezone.now()
    participants = list(study.participants.annotate(n_plays=Count("plays"), **LAST_PLAY).order_by("created_at", "id"))
    flags = quality.study_flags(study)
    rows = [participant_row(p, flags.get(p.id, []), p.n_plays, now, (p.last_play_started, p.last_play_ended))
            for p in participants]
    counts = {s.value: 0 for s in Participant.Status}
    for p in participants:
        counts[p.status] += 1
    return {
        "study": study.name,
        "now": now.isoformat(),
        "counts": {**counts, "excluded": sum(p.excluded for p in participants), "flagged": sum(bool(r["flags"]) for r in rows)},
        # Online studies (issue 16): failed attention checks, abandoned open-link participants, the cap.
        "online": {"attention_failed": sum(any(f["code"] == "attention_failed" for f in r["flags"]) for r in rows),
                   "abandoned": sum(r["abandoned"] for r in rows),
                   "open_link": recruitment.slots(study) if study.open_link else None},
        "robot": lab_robot.robot_state(study),
        "participants": rows,
    }
