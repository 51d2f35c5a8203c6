"""What a started participant's requests read that never changes, cached per server process.

Start draws the plan and creates the participant's presentations and trials in one transaction,
and nothing changes them afterwards; the animations they show cannot change either once
presented (``study.stimuli`` refuses). Every page, answer, animation and play request used to
read them again: the plan's JSON, a trial (with its stimulus joined), the series' presentations,
the stimulus at an index. Under load that ORM work was most of the server's time
(bench/load_study.py, issue 6's load target), so each worker reads them once per participant
and keeps them (the last ``MAX_PARTICIPANTS`` served: ~55 kB each with the paper's counts, so
~55 MB per worker at most). What does change (the participant's step and
status, the trials' answers, the plays) is still read from the database on every request.

The key is the participant's primary key with its ``started_at``, which Start sets once:
a row deleted and its key reused (SQLite in tests) is not mistaken for the one cached.

Behind the worker's own LRU sits the shared cache (``CACHES["default"]``: Redis with several app
servers, issue 21; the file cache on one machine): a worker that has not served the participant
yet (another server's, a restarted one's, the one a load balancer moves the participant to when
a server dies) takes the unchanging part from there instead of the database, for
``SHARED_SECONDS``. It can be shared because it never changes.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from datetime import datetime
from functools import lru_cache

from django.core.cache import cache as shared_cache

from study.models import Participant, Presentation, Stimulus, Trial

logger = logging.getLogger("study.participant.cache")
MAX_PARTICIPANTS = 1024  # several times the participants a study runs at once
SHARED_SECONDS = 24 * 3600  # a participant's session lasts an hour or two (abandoned after 120 min by default)


def _in_model_order(model, names: set[str]) -> tuple[str, ...]:
    # Model.from_db takes the values of the fields it is given in the model's field order.
    return tuple(f.attname for f in model._meta.concrete_fields if f.attname in names)


# The trial fields that never change after Start, read into a cached Trial; any other field is
# deferred (read from the database if used) and ``save()`` writes only the fields set.
TRIAL_FIELDS = _in_model_order(Trial, {"id", "participant_id", "kind", "part", "set", "position", "stimulus_id"})
# What a play needs of a stimulus (its frames load only if a robot plays it).
STIMULUS_FIELDS = _in_model_order(Stimulus, {"id", "animation", "kind", "sha256", "n_frames", "fps"})


@dataclass(frozen=True)
class Fixed:
    """A started participant's unchanging part: read-only, shared by the worker's threads."""

    plan: dict
    trials: dict[tuple[str, str, int], tuple]  # (part, set, position) -> TRIAL_FIELDS values
    series: dict[tuple[str, str], tuple[int, ...]]  # (part, set) -> stimulus ids in position order
    stimuli: dict[int, tuple]  # id -> STIMULUS_FIELDS values


@lru_cache(maxsize=MAX_PARTICIPANTS)
def _fixed(participant_pk: int, started_at: datetime) -> Fixed:
    key = f"study:participant-fixed:{participant_pk}:{started_at.isoformat()}"
    try:
        found = shared_cache.get(key)
    except Exception:  # the shared cache is a speed-up only: a Redis outage must not stop a participant
        logger.warning("participant cache: the shared cache did not answer; reading participant %s from the database",
                       participant_pk, exc_info=True)
        return _read(participant_pk)
    if isinstance(found, Fixed):
        return found
    found = _read(participant_pk)
    try:
        shared_cache.set(key, found, SHARED_SECONDS)
    except Exception:
        logger.warning("participant cache: could not store participant %s in the shared cache", participant_pk,
                       exc_info=True)
    return found


def _read(participant_pk: int) -> Fixed:
    """The unchanging part from the database (four queries)."""
    plan = Participant.objects.values_list("plan", flat=True).get(pk=participant_pk)
    trials = {}
    for values in Trial.objects.filter(participant=participant_pk).order_by().values_list(*TRIAL_FIELDS):
        t = dict(zip(TRIAL_FIELDS, values))
        trials[(t["part"], t["set"], t["position"])] = values
    series: dict[tuple[str, str], list[int]] = {}
    for part, set_, stimulus in (Presentation.objects.filter(participant=participant_pk).order_by("position")
                                 .values_list("part", "set", "stimulus_id")):
        series.setdefault((part, set_), []).append(stimulus)
    at = TRIAL_FIELDS.index("stimulus_id")
    used = {t[at] for t in trials.values() if t[at] is not None} | {s for ids in series.values() for s in ids}
    stimuli = {s[0]: s for s in Stimulus.objects.filter(pk__in=used).order_by().values_list(*STIMULUS_FIELDS)}
    return Fixed(plan, trials, {k: tuple(v) for k, v in series.items()}, stimuli)


def fixed(participant: Participant) -> Fixed | None:
    """The participant's unchanging part, None before Start (there is none yet)."""
    if participant.status == Participant.Status.NEW or participant.started_at is None:
        return None
    return _fixed(participant.pk, participant.started_at)


def stimulus(values: tuple) -> Stimulus:
    """A Stimulus of cached values, as if read with ``only(*STIMULUS_FIELDS)``."""
    return Stimulus.from_db(Stimulus.objects.db, STIMULUS_FIELDS, values)


def trial(participant: Participant, part: str, set_: str, position: int) -> Trial:
    """The participant's trial at (part, set, position) with its stimulus, from the cache."""
    f = fixed(participant)
    if f is None:
        raise Trial.DoesNotExist(f"participant {participant.code} has not started")
    try:
        values = f.trials[(part, set_, position)]
    except KeyError:
        raise Trial.DoesNotExist(f"participant {participant.code} has no trial {part}/{set_}/{position}") from None
    t = Trial.from_db(Trial.objects.db, TRIAL_FIELDS, values)
    if t.stimulus_id is not None:
        t.stimulus = stimulus(f.stimuli[t.stimulus_id])
    # The animations the trial plays (study.models.Trial.stimulus_at and n_stimuli read these).
    t.series_cache = [stimulus(f.stimuli[s]) for s in f.series.get((part, set_), ())] if t.kind == Trial.Kind.GODSPEED else None
    return t
