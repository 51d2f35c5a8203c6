"""The anonymised animation bodies the participant's page fetches are encoded once, when a stimulus
is stored (study.stimuli.served): a server worker reads a body from the database, never encodes
it while participants wait, and serves it with the position's id and no provenance."""
from __future__ import annotations

import json

import pytest
from django.db import connection
from django.test.utils import CaptureQueriesContext

from study.models import ServedAnimation, Stimulus
from study.stimuli import served
from study.stimuli.importer import save_stimuli
from tests.study.factories import make_animation

pytestmark = pytest.mark.django_db


@pytest.fixture(autouse=True)
def empty_worker_memory():
    """Each test starts as a fresh worker, with no body in memory."""
    served._body.cache_clear()
    yield
    served._body.cache_clear()


def no_encoding(monkeypatch) -> None:
    def encode(text):
        raise AssertionError("a body was encoded while serving")

    monkeypatch.setattr(served, "encode", encode)


def test_imported_stimuli_are_served_without_encoding(monkeypatch):
    """save_stimuli stores each stimulus' body with it; a worker then serves it from the database."""
    save_stimuli([(make_animation("Happy_4", n_frames=7, seed=1), "designed", {"source": "Happy_4"})], progress=False)
    stimulus = Stimulus.objects.defer("animation_json").get(animation="Happy_4")
    assert ServedAnimation.objects.get(stimulus=stimulus).sha256 == stimulus.sha256
    no_encoding(monkeypatch)
    data = json.loads(served.anonymised_json(stimulus, 2))
    assert data["id"] == "animation-3" and data["meta"] == {}
    assert data["frames"] == json.loads(Stimulus.objects.get(pk=stimulus.pk).animation_json)["frames"]


def test_a_worker_reads_a_body_once_then_serves_it_from_memory(stimuli):
    stimulus = Stimulus.objects.defer("animation_json").first()
    first = served.anonymised_json(stimulus, 0)
    with CaptureQueriesContext(connection) as queries:
        again = served.anonymised_json(stimulus, 0)
    assert again == first and not queries.captured_queries


def test_a_stimulus_stored_otherwise_is_encoded_once_and_stored(stimuli, monkeypatch):
    """A stimulus stored without its body (not by the importer: here the factories' body is
    deleted): the first fetch encodes and stores the body, and another worker then reads it
    without encoding."""
    stimulus = Stimulus.objects.defer("animation_json").first()
    ServedAnimation.objects.filter(stimulus=stimulus).delete()
    served._body.cache_clear()
    first = served.anonymised_json(stimulus, 0)
    assert ServedAnimation.objects.filter(stimulus=stimulus, sha256=stimulus.sha256).exists()
    served._body.cache_clear()  # another worker
    no_encoding(monkeypatch)
    assert served.anonymised_json(stimulus, 0) == first


def test_a_stimulus_re_imported_with_other_frames_is_served_afresh(monkeypatch):
    """Frames replaced before anyone was shown them: the stored body and the served one follow."""
    save_stimuli([(make_animation("Sad_1", n_frames=5, seed=1), "designed", {"source": "Sad_1"})], progress=False)
    old = Stimulus.objects.defer("animation_json").get(animation="Sad_1")
    served.anonymised_json(old, 0)
    assert save_stimuli([(make_animation("Sad_1", n_frames=9, seed=2), "designed", {"source": "Sad_1"})],
                        progress=False).replaced == 1
    new = Stimulus.objects.defer("animation_json").get(animation="Sad_1")
    no_encoding(monkeypatch)
    assert len(json.loads(served.anonymised_json(new, 0))["frames"]) == 9


@pytest.mark.django_db(transaction=True)
def test_the_migration_encodes_the_stimuli_already_stored():
    """A database with stimuli from before the bodies were stored gets every body on migrate,
    made as study.stimuli.served.encode makes it but for the robot's frame times (``times``, added
    since: a body stored then plays at its frame rate, as it did)."""
    from django.db.migrations.executor import MigrationExecutor

    before, after = [("study", "0002_set_order_counts")], [("study", "0003_served_animations")]
    executor = MigrationExecutor(connection)
    executor.migrate(before)
    try:
        OldStimulus = executor.loader.project_state(before).apps.get_model("study", "Stimulus")
        fields = {f.name: getattr(Stimulus.from_animation(make_animation("Old_1", seed=4), "designed"), f.name)
                  for f in OldStimulus._meta.concrete_fields if f.name not in ("id", "imported_at")}
        old = OldStimulus.objects.create(**fields)
        executor = MigrationExecutor(connection)
        executor.migrate(after)
        row = ServedAnimation.objects.get(stimulus_id=old.pk)
        expected = json.loads(served.encode(old.animation_json))
        del expected["times"]
        assert row.sha256 == old.sha256 and json.loads(row.body) == expected
    finally:
        executor = MigrationExecutor(connection)
        executor.migrate(executor.loader.graph.leaf_nodes())
