"""Library versions: a study's stimuli never change under it.

Each generated library is imported as a version keyed by the checkpoint's SHA-256 and the
sampling settings; a new study gets the newest version (with the paper's sampling), an existing
study keeps its own, and a started participant's plan, stimuli and served bodies stay
byte-identical when another version is imported.
"""
from __future__ import annotations

import csv
import io
import json
from types import SimpleNamespace

import pytest
from django.core.cache import cache as shared_cache
from django.core.management import CommandError, call_command
from django.db import connection
from django.test import Client

from study import protocol
from study.models import LibraryVersion, Participant, Presentation, ServedAnimation, Stimulus, Study
from study.participant import cache as participant_cache
from study.participant.plan import create_participants, rebuild_plan, start_participant
from study.participant.steps import trial_of
from study.stimuli import served
from generator.checkpoint_file import file_sha256
from study.stimuli.importer import StimulusError, import_generated
from tests.study.conftest import SMALL
from tests.study.factories import AXES, LONGITUDES, create_stimuli, create_study, make_animation
from tests.study.helpers import run_to

pytestmark = pytest.mark.django_db


@pytest.fixture(autouse=True)
def fresh_worker():
    """Each test (and each 'after the import' below) starts as a fresh server worker, with the
    shared cache (participant_cache's second tier) empty too."""
    served._body.cache_clear()
    participant_cache._fixed.cache_clear()
    shared_cache.clear()
    yield
    served._body.cache_clear()
    participant_cache._fixed.cache_clear()
    shared_cache.clear()


def tiny_library(checkpoint, steps: str = "radius") -> list:
    """What build_library returns (items with ``.animation`` and ``.row``), 4 frames each, frames
    depending on the checkpoint file's bytes and the steps."""
    sha = file_sha256(checkpoint)
    items, k = [], int(sha[:6], 16) + (7 if steps == "constant" else 0)
    for v_cond, c in protocol.V_CONDS.items():
        for a_cond, radius in protocol.A_CONDS.items():
            for axis in AXES:
                for longitude in LONGITUDES:
                    k += 1
                    animation = make_animation(f"gen_{v_cond}_{a_cond}_{axis}_{longitude}", n_frames=4, seed=k)
                    items.append(SimpleNamespace(animation=animation, row={
                        "v_cond": v_cond, "a_cond": a_cond, "c": c, "radius": radius, "axis": axis,
                        "longitude": longitude, "checkpoint": sha}))
    return items


@pytest.fixture
def fake_library(monkeypatch):
    """generator.library.build_library returning tiny_library; records each call's steps."""
    import generator.library

    calls = []

    def build_library(checkpoint=None, *, steps="radius"):
        calls.append(steps)
        return tiny_library(checkpoint, steps)

    monkeypatch.setattr(generator.library, "build_library", build_library)
    return calls


@pytest.fixture
def checkpoints(tmp_path):
    """Two checkpoint files with different bytes (the fake library decodes neither)."""
    a, b = tmp_path / "a.pt", tmp_path / "b.pt"
    a.write_bytes(b"checkpoint A")
    b.write_bytes(b"checkpoint B")
    return a, b


@pytest.fixture
def designed(db):
    return create_stimuli(n_frames=3, n_designed=6, longitudes=[])


def snapshot(participant: Participant) -> dict:
    """Everything of a started participant that an import could touch, as bytes and ids."""
    participant = Participant.objects.get(pk=participant.pk)
    rows = list(Presentation.objects.filter(participant=participant).order_by("id")
                .values_list("part", "set", "position", "stimulus_id"))
    shown = {pk for *_, pk in rows} | set(participant.trials.exclude(stimulus=None).values_list("stimulus_id", flat=True))
    stimuli = {s.pk: (s.animation, s.library_id, s.sha256, s.animation_json.encode())
               for s in Stimulus.objects.filter(pk__in=shown)}
    bodies = {pk: body.encode() for pk, body in ServedAnimation.objects.filter(stimulus__in=shown).values_list("stimulus", "body")}
    return {"plan": json.dumps(participant.plan, sort_keys=True).encode(), "presentations": rows,
            "trials": list(participant.trials.order_by("id").values_list("id", "part", "set", "position", "stimulus_id")),
            "stimuli": stimuli, "bodies": bodies}


def served_series(client: Client, participant: Participant) -> list[bytes]:
    """The bodies /p/CODE/trial/<id>/animation/<n>.json serves for the current watch step."""
    participant.refresh_from_db()
    trial = trial_of(participant, participant.current_step)
    return [client.get(f"/p/{participant.code}/trial/{trial.pk}/animation/{i}.json").content
            for i in range(trial.n_stimuli())]


def test_a_started_participants_plan_stimuli_and_served_bodies_are_byte_identical_after_an_import(
        designed, fake_library, checkpoints):
    """Importing another checkpoint's library while a participant is part-way through changes
    neither their plan, nor the stimuli and bodies stored for them, nor the bytes the server
    serves them; the new version holds the same ids with other frames."""
    old = import_generated(checkpoints[0], progress=False).library
    study = create_study(counts=SMALL)
    assert study.library == old
    participant = start_participant(create_participants(study, 1)[0])
    client = Client()
    run_to(client, participant, "watch")
    served_before = served_series(client, participant)  # stores the bodies of factory-made stimuli too
    before = snapshot(participant)
    assert len(served_before) == SMALL["godspeed_animations"] and before["bodies"]

    report = import_generated(checkpoints[1], progress=False)
    assert report.new_library and report.created == 216
    new = report.library
    assert new != old and new.checkpoint == file_sha256(checkpoints[1])
    # The same ids with other frames: an import that overwrote them would show.
    assert (set(new.stimuli.values_list("animation", flat=True)) == set(old.stimuli.values_list("animation", flat=True))
            and not set(new.stimuli.values_list("sha256", flat=True)) & set(old.stimuli.values_list("sha256", flat=True)))

    served._body.cache_clear()
    participant_cache._fixed.cache_clear()
    shared_cache.clear()
    assert snapshot(participant) == before
    assert served_series(client, participant) == served_before
    assert Study.objects.get(pk=study.pk).library == old
    assert rebuild_plan(Participant.objects.get(pk=participant.pk)) == Participant.objects.get(pk=participant.pk).plan
    # A second participant of the old study starts after the import: still the old version.
    later = start_participant(create_participants(study, 1)[0])
    assert set(Stimulus.objects.filter(presentations__participant=later).values_list("library", flat=True)) <= {None, old.pk}


def test_a_new_study_gets_the_newest_version_and_an_old_study_keeps_its_own(designed, fake_library, checkpoints):
    """A study created after an import draws from the new version; one created before keeps the
    version it was created with, for its first participant too."""
    old = import_generated(checkpoints[0], progress=False).library
    before = create_study(name="before", counts=SMALL)
    new = import_generated(checkpoints[1], progress=False).library
    after = create_study(name="after", counts=SMALL)
    assert (Study.objects.get(pk=before.pk).library, after.library) == (old, new)
    for study, version in ((before, old), (after, new)):
        p = start_participant(create_participants(study, 1)[0])
        libraries = set(Stimulus.objects.filter(presentations__participant=p, kind="generated").values_list("library", flat=True))
        assert libraries == {version.pk}


def test_a_study_created_before_any_import_takes_the_default_at_its_first_start(designed, fake_library, checkpoints):
    """A study made before any library was imported has none; its first Start fixes the version a
    new study would get then, and a later import does not move it."""
    study = create_study(counts=SMALL)
    assert study.library is None
    first = import_generated(checkpoints[0], progress=False).library
    start_participant(create_participants(study, 1)[0])
    import_generated(checkpoints[1], progress=False)
    start_participant(create_participants(study, 1)[0])
    assert Study.objects.get(pk=study.pk).library == first
    assert set(Stimulus.objects.filter(presentations__participant__study=study, kind="generated")
               .values_list("library", flat=True)) == {first.pk}


def test_the_constant_steps_variant_is_labelled_and_never_the_default(designed, fake_library, checkpoints):
    """--steps constant asks build_library for it (the default for the paper's steps); its
    version is labelled, is a separate version of the same checkpoint, and a new study still gets
    the paper's sampling unless the experimenter picks the variant."""
    paper = import_generated(checkpoints[0], progress=False).library
    variant = import_generated(checkpoints[0], progress=False, steps="constant").library
    assert fake_library == ["radius", "constant"]
    assert variant != paper and variant.checkpoint == paper.checkpoint
    assert "constant steps" in variant.label and "steps by radius" in paper.label
    assert variant.label.startswith(f"CVAE {paper.checkpoint[:8]}")
    assert create_study(counts=SMALL).library == paper
    assert create_study(name="variant", counts=SMALL, library=variant).library == variant


def test_an_unknown_steps_value_is_refused_before_anything_is_built(designed, fake_library, checkpoints):
    """import_generated and library_imported refuse an unknown steps value with a StimulusError
    naming it and the variants, before build_library is asked; nothing is stored."""
    from study.stimuli.importer import library_imported

    with pytest.raises(StimulusError, match="steps must be one of radius, constant .*got 'sideways'"):
        import_generated(checkpoints[0], progress=False, steps="sideways")
    with pytest.raises(StimulusError, match="got 'sideways'"):
        library_imported(checkpoints[0], steps="sideways")
    assert fake_library == [] and not LibraryVersion.objects.exists()


def test_a_second_import_of_the_same_version_changes_nothing(designed, fake_library, checkpoints):
    """Importing the same checkpoint with the same sampling again adds no version and no stimulus,
    and rewrites none (same rows, same import times, same bodies)."""
    first = import_generated(checkpoints[0], progress=False)
    rows = list(Stimulus.objects.order_by("pk").values_list("pk", "library", "sha256", "imported_at"))
    bodies = list(ServedAnimation.objects.order_by("pk").values_list("pk", "body"))
    again = import_generated(checkpoints[0], progress=False)
    assert (again.library, again.new_library, again.created, again.replaced, again.unchanged) == (first.library, False, 0, 0, 216)
    assert LibraryVersion.objects.count() == 1
    assert list(Stimulus.objects.order_by("pk").values_list("pk", "library", "sha256", "imported_at")) == rows
    assert list(ServedAnimation.objects.order_by("pk").values_list("pk", "body")) == bodies


def test_the_real_generator_imports_a_version_once(designed, tmp_path):
    """import_generated with a real (untrained) checkpoint stores its 216 animations as one
    version keyed by the file's SHA-256; the same import again changes nothing."""
    from tests.generator.untrained_cvae import random_checkpoint

    path = random_checkpoint(tmp_path / "untrained.pt")
    first = import_generated(path, progress=False)
    assert (first.new_library, first.created) == (True, 216)
    assert first.library.checkpoint == file_sha256(path) and first.library.steps == "radius"
    assert set(first.library.stimuli.values_list("checkpoint", flat=True)) == {file_sha256(path)}
    again = import_generated(path, progress=False)
    assert (again.new_library, again.created, again.replaced, again.unchanged) == (False, 0, 0, 216)


def test_quickstart_on_an_existing_database_imports_a_new_checkpoint_once(rebl_dir, fake_library, checkpoints, settings):
    """quickstart with a new checkpoint imports its library as a new version once (a rerun imports
    nothing), and the demo study keeps the version it was created with."""
    from study.quickstart import prepare_demo

    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]
    create_stimuli(n_frames=2, n_designed=36, longitudes=[])  # the dataset's 36, already imported
    demo = prepare_demo(rebl_dir, checkpoints[0], links=1)
    old = demo.study.library
    assert old is not None and old.checkpoint == file_sha256(checkpoints[0])
    second = prepare_demo(rebl_dir, checkpoints[1], links=1)
    assert len(second.notes) == 1 and "new library version" in second.notes[0]
    assert LibraryVersion.objects.count() == 2 and Study.objects.get(name="demo").library == old
    third = prepare_demo(rebl_dir, checkpoints[1], links=1)
    assert third.notes == [] and LibraryVersion.objects.count() == 2 and len(fake_library) == 2


def test_import_library_command(designed, fake_library, checkpoints, capsys):
    """import_library imports a checkpoint's library as a version, says so, and imports nothing the
    second time."""
    call_command("import_library", "--checkpoint", str(checkpoints[0]))
    out = capsys.readouterr().out
    assert "new library version CVAE" in out and "216 new" in out and "New studies get: CVAE" in out
    call_command("import_library", "--checkpoint", str(checkpoints[0]))
    assert "0 new, 0 replaced, 216 unchanged" in capsys.readouterr().out
    assert LibraryVersion.objects.count() == 1


def test_import_library_refuses_bad_input_and_stores_nothing(designed, tmp_path):
    """A missing checkpoint or an unknown --steps is a CommandError naming it; nothing is stored."""
    missing = tmp_path / "missing.pt"
    with pytest.raises(CommandError, match="missing.pt"):
        call_command("import_library", "--checkpoint", str(missing))
    with pytest.raises(CommandError, match="sideways"):
        call_command("import_library", "--steps", "sideways")
    assert not LibraryVersion.objects.exists() and not Stimulus.objects.filter(kind="generated").exists()


def test_the_export_lists_the_studys_own_version(designed, fake_library, checkpoints, tmp_path):
    """stimuli.csv holds the designed stimuli and the study's version only (each id once), with
    the version's label and steps; protocol.json names the version; the analysis reads it."""
    from analysis.io import load_study_dir
    from study.export.archive import protocol_document
    from study.export.responses import export_responses
    from tests.study.experimenter_helpers import answered_participant

    old = import_generated(checkpoints[0], progress=False).library
    study = create_study(counts=SMALL)
    import_generated(checkpoints[1], progress=False)
    answered_participant(study)
    export_responses(study, tmp_path)
    rows = list(csv.DictReader(io.StringIO((tmp_path / "stimuli.csv").read_text())))
    generated = [r for r in rows if r["kind"] == "generated"]
    assert len(rows) == 6 + 216 and len({r["animation"] for r in rows}) == len(rows)
    assert {r["sha256"] for r in generated} == set(old.stimuli.values_list("sha256", flat=True))
    assert {(r["library"], r["steps"]) for r in generated} == {(old.label, "radius")}
    assert {(r["library"], r["steps"]) for r in rows if r["kind"] == "designed"} == {("", "")}
    assert protocol_document(study)["library"]["checkpoint"] == old.checkpoint
    assert len(load_study_dir(tmp_path).stimuli) == 6 + 216


def test_the_new_study_form_offers_the_labelled_versions(designed, fake_library, checkpoints):
    """The experimenter's new-study form lists every version by its label, defaults to the newest
    with the paper's sampling, and stores the one chosen."""
    from tests.study.experimenter_helpers import login_client

    paper = import_generated(checkpoints[0], progress=False).library
    variant = import_generated(checkpoints[0], progress=False, steps="constant").library
    client = login_client("alice")
    page = client.get("/experimenter/new/").content.decode()
    assert f"the default: {paper.label}" in page and variant.label in page
    # counts the six designed stimuli of the ``designed`` fixture allow (Parts A and C: 3 each)
    base = {"robot_address": "virtual", "seed": "1", "consent_text": "ok",
            "godspeed_animations": "3", "practice_trials": "1", "trials_per_cell": "1"}
    for name, library in (("default-lib", ""), ("variant-lib", str(variant.pk))):
        response = client.post("/experimenter/new/", {**base, "name": name, "library": library})
        assert response.status_code == 302, response.content.decode()[:2000]
    assert Study.objects.get(name="default-lib").library == paper
    assert Study.objects.get(name="variant-lib").library == variant


def test_the_robot_catalogue_and_test_play_use_the_study_version(designed, fake_library, checkpoints, monkeypatch):
    """A generated id names one animation per version: the catalogue finds the one of the version
    asked for (default: a new study's), and the lab robot's test play the study's own."""
    from robot.catalogue import find_animation, list_animations
    from study.lab import robot as lab_robot

    old = import_generated(checkpoints[0], progress=False).library
    new = import_generated(checkpoints[1], progress=False).library
    ref = "gen_neutral_high_LD3_5"
    sha = {v: v.stimuli.get(animation=ref).sha256 for v in (old, new)}
    assert find_animation(ref).sha256() == sha[new]
    assert find_animation(ref, old.pk).sha256() == sha[old]
    assert len(list_animations(old.pk)) == 6 + 216

    played = []

    class Recorder:
        def play(self, animation):
            played.append(animation.sha256())
            return SimpleNamespace(completed=True, reason="", duration=0.1, calls=1, warnings=[])

    study = create_study(counts=SMALL, robot_address="tcp://127.0.0.1:9559", library=old)
    monkeypatch.setattr(lab_robot, "robot_for", lambda address: Recorder())
    assert lab_robot.test_play(study, ref)["ok"]
    assert played == [sha[old]]


@pytest.mark.django_db(transaction=True)
def test_the_migration_moves_stored_stimuli_into_a_first_version_and_changes_nothing_else():
    """A database from before library versions: its generated stimuli become one version keyed by
    the checkpoint SHA-256 they carry (the paper's sampling), every study is attached to it, and no
    stimulus, body, presentation or plan changes."""
    from django.db.migrations.executor import MigrationExecutor

    before, after = [("study", "0003_served_animations")], [("study", "0004_library_versions")]
    executor = MigrationExecutor(connection)
    executor.migrate(before)
    try:
        apps = executor.loader.project_state(before).apps
        OldStimulus, OldStudy = apps.get_model("study", "Stimulus"), apps.get_model("study", "Study")
        OldParticipant, OldPresentation = apps.get_model("study", "Participant"), apps.get_model("study", "Presentation")
        OldServed, User = apps.get_model("study", "ServedAnimation"), apps.get_model("auth", "User")
        sha = "ab" * 32
        fields = [f.name for f in OldStimulus._meta.concrete_fields if f.name not in ("id", "imported_at")]
        made = []
        for i, (kind, name, provenance) in enumerate([("designed", "Happy_4", {"source": "Happy_4"}),
                                                      ("generated", "gen_negative_low_LD1_0", {"checkpoint": sha}),
                                                      ("generated", "gen_positive_high_LD3_7", {"checkpoint": sha})]):
            row = Stimulus.from_animation(make_animation(name, seed=i), kind, **provenance)
            made.append(OldStimulus.objects.create(**{f: getattr(row, f) for f in fields}))
            OldServed.objects.create(stimulus_id=made[-1].pk, sha256=row.sha256, body=f"body {i}")
        owner = User.objects.create(username="old-owner")
        studies = [OldStudy.objects.create(name=n, owner=owner, seed=7) for n in ("old-a", "old-b")]
        p = OldParticipant.objects.create(study=studies[0], code="oldparticipantcode01", plan={"B": ["x"]}, status="started")
        OldPresentation.objects.create(participant=p, part="B", set="", position=1, stimulus=made[1])
        stimuli_before = list(OldStimulus.objects.order_by("pk").values_list("pk", *fields, "imported_at"))
        served_before = list(OldServed.objects.order_by("pk").values_list("pk", "sha256", "body"))

        executor = MigrationExecutor(connection)
        executor.migrate(after)
        # The models as of 0004 (later migrations add columns the current models would read).
        new = executor.loader.project_state(after).apps
        NewVersion, NewStimulus, NewStudy, NewServed, NewPresentation, NewParticipant = (
            new.get_model("study", name) for name in
            ("LibraryVersion", "Stimulus", "Study", "ServedAnimation", "Presentation", "Participant"))
        version = NewVersion.objects.get()
        assert (version.checkpoint, version.sampling) == (sha, {"steps": "radius"})
        assert version.label.startswith("CVAE abababab… · steps by radius · imported ")
        assert dict(NewStimulus.objects.values_list("animation", "library")) == {
            "Happy_4": None, "gen_negative_low_LD1_0": version.pk, "gen_positive_high_LD3_7": version.pk}
        assert set(NewStudy.objects.values_list("library", flat=True)) == {version.pk}
        assert list(NewStimulus.objects.order_by("pk").values_list("pk", *fields, "imported_at")) == stimuli_before
        assert list(NewServed.objects.order_by("pk").values_list("pk", "sha256", "body")) == served_before
        assert list(NewPresentation.objects.values_list("participant", "stimulus")) == [(p.pk, made[1].pk)]
        assert NewParticipant.objects.get(pk=p.pk).plan == {"B": ["x"]}
    finally:
        executor = MigrationExecutor(connection)
        executor.migrate(executor.loader.graph.leaf_nodes())


def test_the_viewer_shows_the_version_asked_for(designed, fake_library, checkpoints):
    """/robot/viewer/?library=PK lists that version and offers every version by label; the JSON it
    loads is that version's frames; a library that is not a number is 404."""
    from tests.study.experimenter_helpers import login_client

    old = import_generated(checkpoints[0], progress=False).library
    new = import_generated(checkpoints[1], progress=False).library
    client = login_client("alice")
    page = client.get(f"/robot/viewer/?library={old.pk}").content.decode()
    assert old.label in page and new.label in page and f"?library={old.pk}" in page
    ref = "gen_negative_low_LD1_0"
    frames = {v: json.loads(v.stimuli.get(animation=ref).animation_json)["frames"] for v in (old, new)}
    assert client.get(f"/robot/animations/{ref}.json?library={old.pk}").json()["frames"] == frames[old]
    assert client.get(f"/robot/animations/{ref}.json").json()["frames"] == frames[new]
    assert client.get(f"/robot/animations/{ref}.json?library=x").status_code == 404
