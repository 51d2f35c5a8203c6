"""The participant of a code with its study, read by one SELECT written out once
(study.participant.query), is the row the ORM reads, value for value, on SQLite and PostgreSQL."""
from __future__ import annotations

from datetime import timedelta

import pytest
from django.db import connection
from django.test.utils import CaptureQueriesContext
from django.utils import timezone

from study.models import Participant, Study
from study.participant.query import participant_by_code

pytestmark = pytest.mark.django_db


def test_every_field_but_the_plan_reads_as_the_orm_reads_it(participant):
    """Dates (aware), booleans, numbers, text and the study's JSON counts convert as Django's own
    converters do; the plan is left deferred."""
    Participant.objects.filter(pk=participant.pk).update(
        excluded=True, exclusion_reason="left early", age=41, sex="X", robot_experience=7,
        consented_at=timezone.now() - timedelta(minutes=3), completed_at=timezone.now())
    Study.objects.filter(pk=participant.study_id).update(robot_address="tcp://10.0.0.7:9559", counts={"practice_trials": 2})
    expected = Participant.objects.select_related("study").get(code=participant.code)
    got = participant_by_code(participant.code)
    for field in Participant._meta.concrete_fields:
        if field.attname != "plan":
            assert getattr(got, field.attname) == getattr(expected, field.attname), field.attname
    for field in Study._meta.concrete_fields:
        assert getattr(got.study, field.attname) == getattr(expected.study, field.attname), field.attname
    assert got.excluded is True and timezone.is_aware(got.completed_at) and got.study.counts == {"practice_trials": 2}
    assert got.get_deferred_fields() == {"plan"}
    assert got.plan == expected.plan  # read on demand, as a deferred field


def test_one_query_and_the_study_comes_with_it(participant):
    """One SELECT for the participant and its study; using the study reads nothing more."""
    name = Study.objects.get(pk=participant.study_id).name
    with CaptureQueriesContext(connection) as queries:
        got = participant_by_code(participant.code)
        assert got.study.name == name and got.study.uses_server_robot is False
    assert len(queries.captured_queries) == 1


def test_an_unknown_code_is_none(study):
    assert participant_by_code("no-such-code") is None
