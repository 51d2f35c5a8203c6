"""The Django admin: stimuli, studies and participants are there; answers, trials, plays and
stimuli cannot be edited; a study's seed is frozen once a participant started; exclusions can."""
from __future__ import annotations

import pytest
from django.contrib.auth import get_user_model
from django.test import Client

from study.models import GodspeedAnswer, Participant, Play, Stimulus, Study, Trial
from study.participant.plan import create_participants
from tests.study.experimenter_helpers import answered_participant
from tests.study.factories import create_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def admin_client_():
    user = get_user_model().objects.create_superuser("root", "root@example.org", None)
    client = Client()
    client.force_login(user)
    return client


@pytest.fixture
def participant():
    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    return answered_participant(create_study("s1", owner_name="alice"))


def test_admin_lists_stimuli_studies_participants_and_answers(admin_client_, participant):
    """Each model has its admin list, and the participant's page shows their trials."""
    for model in ["stimulus", "study", "participant", "trial", "godspeedanswer", "presentation", "play"]:
        assert admin_client_.get(f"/admin/study/{model}/").status_code == 200, model
    page = admin_client_.get(f"/admin/study/participant/{participant.pk}/change/")
    assert page.status_code == 200 and b"Trials" in page.content


@pytest.mark.parametrize("model", [Trial, GodspeedAnswer, Play, Stimulus])
def test_answers_trials_plays_and_stimuli_cannot_be_edited_added_or_deleted(admin_client_, participant, model):
    """The change form of an answer is view-only: a POST is refused and changes nothing; there is
    no add and no delete."""
    obj = model.objects.first()
    name = model._meta.model_name
    before = {f.attname: getattr(obj, f.attname) for f in model._meta.concrete_fields}
    view = admin_client_.get(f"/admin/study/{name}/{obj.pk}/change/")
    assert view.status_code == 200 and b'name="_save"' not in view.content
    field = {"trial": "valence", "godspeedanswer": "score", "play": "completed", "stimulus": "sha256"}[name]
    assert admin_client_.post(f"/admin/study/{name}/{obj.pk}/change/", {field: "1"}).status_code == 403
    assert admin_client_.get(f"/admin/study/{name}/add/").status_code == 403
    assert admin_client_.post(f"/admin/study/{name}/{obj.pk}/delete/", {"post": "yes"}).status_code == 403
    obj.refresh_from_db()
    assert {f.attname: getattr(obj, f.attname) for f in model._meta.concrete_fields} == before


def test_participant_exclusion_is_editable_but_answers_and_demographics_are_not(admin_client_, participant):
    """Through the admin an experimenter can exclude a participant with a reason; posted changes
    to age or status are ignored; a started participant cannot be deleted."""
    url = f"/admin/study/participant/{participant.pk}/change/"
    response = admin_client_.post(url, {"excluded": "on", "exclusion_reason": "fell asleep", "age": "99",
                                        "status": "new", "trials-TOTAL_FORMS": "0", "trials-INITIAL_FORMS": "0"})
    assert response.status_code == 302, response.content.decode()[:3000]
    participant.refresh_from_db()
    assert participant.excluded and participant.exclusion_reason == "fell asleep"
    assert participant.age == 30 and participant.status == Participant.Status.COMPLETED
    assert admin_client_.post(f"/admin/study/participant/{participant.pk}/delete/", {"post": "yes"}).status_code == 403
    fresh = create_participants(participant.study, 1)[0]
    assert admin_client_.post(f"/admin/study/participant/{fresh.pk}/delete/", {"post": "yes"}).status_code == 302
    assert not Participant.objects.filter(pk=fresh.pk).exists()


def test_study_seed_and_counts_are_frozen_once_a_participant_started(admin_client_, participant):
    """Plans are drawn from the seed and counts: once someone started, the admin shows them
    read-only and ignores a posted change, while the robot address stays editable."""
    study = participant.study
    url = f"/admin/study/study/{study.pk}/change/"
    page = admin_client_.get(url).content.decode()
    assert 'name="seed"' not in page and 'name="robot_address"' in page
    response = admin_client_.post(url, {"name": study.name, "owner": study.owner_id, "robot_address": "tcp://10.0.0.7:9559",
                                        "seed": "5", "counts": '{"trials_per_cell": 1}'})
    assert response.status_code == 302, response.content.decode()[:3000]
    study.refresh_from_db()
    assert study.robot_address == "tcp://10.0.0.7:9559" and study.seed == 1234 and study.counts == {}
    assert admin_client_.post(f"/admin/study/study/{study.pk}/delete/", {"post": "yes"}).status_code == 403
    empty = Study.objects.create(name="empty", owner=study.owner)
    assert 'name="seed"' in admin_client_.get(f"/admin/study/study/{empty.pk}/change/").content.decode()
