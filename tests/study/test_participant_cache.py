"""A started participant's plan, trials and series are read once per server process
(study.participant.cache); what changes is still read on every request."""
from __future__ import annotations

import pytest
from django.db import connection
from django.test import Client
from django.test.utils import CaptureQueriesContext

from study.models import Participant, Trial
from study.participant import cache as participant_cache
from study.participant.plan import create_participants, start_participant
from study.participant.steps import trial_of
from tests.study.helpers import answers_for, run_to, url

pytestmark = pytest.mark.django_db


def queries(fn) -> list[str]:
    with CaptureQueriesContext(connection) as captured:
        fn()
    return [q["sql"] for q in captured.captured_queries]


def test_animation_and_play_requests_read_only_the_participant_once_cached(participant):
    """After the first request of a started participant, an animation request makes one query
    (the participant's step) and a play start two (that, and the new play): the trial, its
    stimulus and the series come from the cache."""
    client = Client()
    run_to(client, participant, "watch")
    participant.refresh_from_db()
    trial = trial_of(participant, participant.current_step)
    animation = f"/p/{participant.code}/trial/{trial.pk}/animation/1.json"
    assert client.get(animation).status_code == 200  # encodes the body and fills the cache

    fetched = queries(lambda: client.get(animation))
    assert len(fetched) == 1 and "study_participant" in fetched[0]
    body = {"event": "start", "trial": trial.pk, "index": 1}
    started = queries(lambda: client.post(f"/p/{participant.code}/play/", body, content_type="application/json"))
    assert len(started) == 2 and started[1].startswith("INSERT INTO") and "study_play" in started[1]


def test_plan_is_not_read_from_the_row_on_every_request(participant):
    """The participant's query leaves out the plan (read once per process, at the first request)."""
    client = Client()
    client.get(url(participant))
    second = queries(lambda: client.get(url(participant)))
    participant_query = next(q for q in second if 'FROM "study_participant"' in q)
    assert '"study_participant"."plan"' not in participant_query


def test_a_cached_trial_reads_its_answers_from_the_database(participant):
    """The cached trial's answers and timestamps are deferred: an answer stored after the trial was
    cached is what the trial reads."""
    step = next(s for s in participant.steps if s["kind"] == "rate")
    trial_of(participant, step)  # cached
    Trial.objects.filter(participant=participant, part=step["part"], position=step["position"]).update(valence=0.25)
    assert trial_of(participant, step).valence == 0.25


def test_a_rating_writes_only_its_own_fields_of_the_cached_trial(participant):
    """A rating submit stores the sliders and leaves the other fields as the database has them
    (here a shown_at changed after the trial was cached)."""
    client = Client()
    run_to(client, participant, "rate", "B")
    data = answers_for(participant)
    shown = Trial.objects.get(pk=data["trial"]).shown_at
    Trial.objects.filter(pk=data["trial"]).update(answered_at=shown)  # written meanwhile by another request
    assert client.post(url(participant), data).status_code == 302
    rated = Trial.objects.get(pk=data["trial"])
    assert rated.valence == 0.42 and rated.rated_at is not None and rated.answered_at == shown


def test_a_new_row_with_a_reused_key_is_not_served_the_cached_trials(study):
    """The cache key holds the start time with the primary key: a participant deleted and another
    created with the same key (as SQLite may) gets its own trials."""
    first = start_participant(create_participants(study, 1)[0])
    step = next(s for s in first.steps if s["kind"] == "rate")
    cached = trial_of(first, step).pk
    pk = first.pk
    first.delete()
    second = start_participant(Participant.objects.create(pk=pk, study=study))
    step = next(s for s in second.steps if s["kind"] == "rate")
    assert trial_of(second, step).pk != cached
    assert trial_of(second, step).pk == Trial.objects.get(participant=second, part=step["part"], position=step["position"]).pk


def test_a_participant_before_start_has_no_cached_part(study):
    """A new link has no plan and no trials to cache."""
    participant = create_participants(study, 1)[0]
    assert participant_cache.fixed(participant) is None
    with pytest.raises(Trial.DoesNotExist, match="has not started"):
        participant_cache.trial(participant, "B", "", 1)
