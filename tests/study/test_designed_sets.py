"""The repaired designed stimuli come in beside the recorded ones: studies started before keep
what they showed, byte for byte; new versions show the repaired set; every repair is listed in
the export (stimuli.csv's repairs column and the codebook)."""
from __future__ import annotations

import csv
import io
import json
import zipfile

import pytest
from django.db import connection
from django.test import Client

from generator.designed import designed_animations
from study.models import LibraryVersion, Participant, ServedAnimation, Stimulus
from study.participant.plan import create_participants, start_participant
from study.stimuli.importer import import_designed, library_imported, save_stimuli
from tests.study.conftest import SMALL
from tests.study.factories import create_stimuli, create_study, make_animation
from tests.study.factories import test_library as library_version

pytestmark = pytest.mark.django_db


def recorded_state(rebl_dir):
    """A database as migration 0008 leaves one from before: the 36 designed stimuli as recorded
    (glitch_repair false) and a version that says so; a study on it with a started participant."""
    save_stimuli([(a, "designed", {"source": a.id}) for a in designed_animations(rebl_dir, repair=False)], progress=False)
    Stimulus.objects.filter(kind="designed").update(glitch_repair=False)
    old = LibraryVersion.objects.create(checkpoint="cd" * 32, sampling={"steps": "radius", "decode": "float32",
                                                                          "designed": "recorded"})
    create_stimuli(n_frames=4, n_designed=0, library=old)
    study = create_study(name="before", counts=SMALL, library=old)
    participant = start_participant(create_participants(study, 1)[0])
    return old, study, participant


def shown(participant: Participant) -> dict:
    """The frames, hashes and served bodies of the stimuli in a participant's plan."""
    pks = set(participant.presentations.values_list("stimulus_id", flat=True))
    pks |= set(participant.trials.exclude(stimulus=None).values_list("stimulus_id", flat=True))
    return {s.pk: (s.animation, s.sha256, s.animation_json,
                   ServedAnimation.objects.filter(stimulus=s).values_list("body", flat=True).first())
            for s in Stimulus.objects.filter(pk__in=pks)}


def test_importing_the_repaired_set_changes_nothing_a_started_study_shows(rebl_dir):
    """With the recorded set in use, importing the repaired designed set stores 36 new rows beside
    it; the started participant's stimuli and served bodies stay byte-identical, their study still
    draws the recorded set, and Joy_1 exists in both sets with other frames."""
    old, study, participant = recorded_state(rebl_dir)
    before = shown(participant)
    assert Stimulus.objects.filter(pk__in=before, kind="designed").exists()  # designed ones were shown
    report = import_designed(rebl_dir, progress=False)
    assert report.created == 36 and report.replaced == 0
    assert shown(Participant.objects.get(pk=participant.pk)) == before
    designed = Stimulus.of_library(study.library).filter(kind="designed")
    assert designed.count() == 36 and not designed.filter(glitch_repair=True).exists()
    joy = Stimulus.objects.filter(animation="Joy_1").order_by("glitch_repair")
    assert [s.glitch_repair for s in joy] == [False, True] and joy[0].sha256 != joy[1].sha256
    # A second participant of the started study still gets the recorded set.
    later = start_participant(create_participants(study, 1)[0])
    assert not Stimulus.objects.filter(presentations__participant=later, kind="designed", glitch_repair=True).exists()
    assert import_designed(rebl_dir, progress=False).unchanged == 36  # again: nothing changes


def test_a_new_version_shows_the_repaired_set_with_the_repairs_in_its_export(rebl_dir):
    """A version with the current settings draws the repaired designed set; its study's export
    lists each repair in stimuli.csv (repairs column, designed rows only) and in codebook.md."""
    recorded_state(rebl_dir)
    import_designed(rebl_dir, progress=False)
    new = library_version("ef" * 32)
    assert new.sampling_settings["designed"] == "repaired"
    create_stimuli(n_frames=4, n_designed=0, library=new)
    study = create_study(name="after", counts=SMALL, library=new)
    start_participant(create_participants(study, 1)[0])
    designed = Stimulus.of_library(new).filter(kind="designed")
    assert designed.count() == 36 and not designed.filter(glitch_repair=False).exists()

    from study.export.archive import study_zip_bytes

    with zipfile.ZipFile(io.BytesIO(study_zip_bytes(study))) as zf:
        rows = list(csv.DictReader(io.StringIO(zf.read("stimuli.csv").decode())))
        codebook = zf.read("codebook.md").decode()
    repairs = {r["animation"]: r["repairs"] for r in rows if r["repairs"]}
    expected = {a.id for a in designed_animations(rebl_dir) if a.meta.get("repairs")}
    assert set(repairs) == expected and "Joy_1" in expected
    assert repairs["Joy_1"].startswith("frame 10 (LElbowYaw")
    assert all(r["kind"] == "designed" for r in rows if r["repairs"])
    assert "Repaired recording glitches" in codebook and "- Joy_1: frame 10" in codebook
    joy = Stimulus.of_library(new).get(animation="Joy_1")
    assert json.loads(joy.animation_json)["meta"]["repairs"][0]["frame"] == 10


# Outside a test transaction: on SQLite a schema editor cannot run inside one once a statement has
# written (each migration unapplied is recorded), so migrating back over more than one migration
# (0009_input_bounds came after this one) needs the transaction of each migration only.
@pytest.mark.django_db(transaction=True)
def test_the_migration_marks_what_was_stored_as_recorded_and_float32():
    """Migration 0008: the designed stimuli stored before become the recorded set, the versions
    say "designed": "recorded" and "decode": "float32" in their sampling (with the key to match),
    so the same checkpoint's next import is a new version; no frames or labels change."""
    from django.db.migrations.executor import MigrationExecutor

    before, after = [("study", "0007_online_studies")], [("study", "0008_designed_repairs")]
    executor = MigrationExecutor(connection)
    executor.migrate(before)
    try:
        apps = executor.loader.project_state(before).apps
        OldStimulus, OldVersion = apps.get_model("study", "Stimulus"), apps.get_model("study", "LibraryVersion")
        version = OldVersion.objects.create(checkpoint="12" * 32, sampling={"steps": "radius"}, label="CVAE old",
                                            key=f"{'12' * 32}/" + '{"steps":"radius"}')
        row = Stimulus.from_animation(make_animation("Happy_4", seed=3), "designed", source="Happy_4")
        fields = [f.name for f in OldStimulus._meta.concrete_fields if f.name not in ("id", "imported_at", "library")]
        stored = OldStimulus.objects.create(**{f: getattr(row, f) for f in fields})
        if connection.vendor == "postgresql":  # deferred foreign-key checks must run before ALTER TABLE
            with connection.cursor() as cursor:
                cursor.execute("SET CONSTRAINTS ALL IMMEDIATE")
        executor = MigrationExecutor(connection)
        executor.migrate(after)
        new = executor.loader.project_state(after).apps
        NewStimulus, NewVersion = new.get_model("study", "Stimulus"), new.get_model("study", "LibraryVersion")
        s = NewStimulus.objects.get(pk=stored.pk)
        assert s.glitch_repair is False and s.sha256 == row.sha256 and s.animation_json == row.animation_json
        v = NewVersion.objects.get(pk=version.pk)
        assert v.sampling == {"steps": "radius", "decode": "float32", "designed": "recorded"} and v.label == "CVAE old"
        from generator.library_key import library_key

        assert v.key == library_key(v.checkpoint, v.sampling) != library_key(v.checkpoint, {"steps": "radius"})
    finally:
        executor = MigrationExecutor(connection)
        executor.migrate(executor.loader.graph.leaf_nodes())


def test_library_imported_does_not_take_an_old_version_for_the_current_one(tmp_path):
    """quickstart's check: a version of the same checkpoint stored with the old settings (float32
    decode, recorded designed set) is not the current import, so the current one gets imported."""
    from generator.checkpoint_file import file_sha256

    ckpt = tmp_path / "c.pt"
    ckpt.write_bytes(b"a checkpoint")
    LibraryVersion.objects.create(checkpoint=file_sha256(ckpt),
                                  sampling={"steps": "radius", "decode": "float32", "designed": "recorded"})
    assert library_imported(ckpt) is None
    current = LibraryVersion.objects.create(checkpoint=file_sha256(ckpt), sampling={"steps": "radius"})
    assert library_imported(ckpt) == current
