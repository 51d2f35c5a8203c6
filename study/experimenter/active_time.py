"""Time on task as active time: summed from the timestamps the steps themselves store, with
idle gaps left out.

A participant's record holds the moments they acted: Start (``started_at``), consent, each
trial shown, each play's start and end, each rating and answer, the end (``completed_at``).
Between two consecutive moments the participant was busy with the page, unless the gap is
longer than ``IDLE_GAP_S``: then they were away (a tab left open, a coffee), and the gap counts
for nothing. "Time since Start" would count a participant who left after 30 s as busy for as
long as the dashboard has been open.

Shown in one unit everywhere (dashboard, participant page, export): minutes, to one decimal.
"""
from __future__ import annotations

from collections import defaultdict
from datetime import datetime

from django.core.cache import cache

from study.models import GodspeedAnswer, Participant, Play, Trial

# Longest gap between two stored moments that still counts as working on the study (seconds):
# the longest step without a stored moment inside is reading the consent or an intro, or
# answering a questionnaire, a few minutes at most.
IDLE_GAP_S = 300.0


def active_seconds(times: list[datetime | None], idle_gap_s: float = IDLE_GAP_S) -> float | None:
    """The sum of the gaps between consecutive ``times`` (None ignored) that are at most
    ``idle_gap_s``; None when there is no time at all."""
    moments = sorted(t for t in times if t is not None)
    if not moments:
        return None
    gaps = ((b - a).total_seconds() for a, b in zip(moments, moments[1:]))
    return sum(g for g in gaps if g <= idle_gap_s)


def minutes(seconds: float | None) -> float | None:
    """Seconds as the minutes every page and the export show (one decimal)."""
    return None if seconds is None else round(seconds / 60, 1)


def moments_by_participant(ids: list[int]) -> dict[int, list[datetime]]:
    """Every stored moment of each participant in ``ids``, in four queries whatever their number."""
    moments: dict[int, list[datetime]] = defaultdict(list)
    # order_by(): the models' default orderings would join the participant and study tables only to sort.
    for pid, *times in Participant.objects.filter(pk__in=ids).order_by().values_list("pk", "started_at", "consented_at",
                                                                          "completed_at"):
        moments[pid] += times
    for pid, *times in Trial.objects.filter(participant_id__in=ids).order_by().values_list("participant_id", "shown_at",
                                                                                 "rated_at", "answered_at"):
        moments[pid] += times
    for pid, *times in Play.objects.filter(participant_id__in=ids).order_by().values_list("participant_id", "started_at",
                                                                                "ended_at"):
        moments[pid] += times
    for pid, answered in (GodspeedAnswer.objects.filter(trial__participant_id__in=ids).order_by()
                          .values_list("trial__participant_id", "answered_at").distinct()):
        moments[pid].append(answered)
    return moments


def _cache_key(code: str, completed_at: datetime) -> str:
    return f"active-time/{IDLE_GAP_S:g}/{code}/{completed_at.isoformat()}"


def active_by_participant(participants) -> dict[int, float | None]:
    """Active seconds of every participant of the queryset ``participants`` (None before Start).

    A finished participant's moments never change (answers are final), so their figure is kept
    in Django's cache, keyed by code and completion time: the dashboard's poll then reads only
    the moments of those still at work (bench/dashboard_poll.py)."""
    rows = list(participants.order_by().values_list("id", "code", "completed_at"))
    keys = {pid: _cache_key(code, done) for pid, code, done in rows if done is not None}
    cached = cache.get_many(list(keys.values()))
    known = {pid: cached[key] for pid, key in keys.items() if key in cached}
    todo = [pid for pid, _, _ in rows if pid not in known]
    moments = moments_by_participant(todo) if todo else {}
    fresh = {pid: active_seconds(moments.get(pid, [])) for pid in todo}
    cache.set_many({keys[pid]: seconds for pid, seconds in fresh.items() if pid in keys}, timeout=None)
    return {pid: known[pid] if pid in known else fresh[pid] for pid, _, _ in rows}
