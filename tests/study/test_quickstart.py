"""Importing the stimuli and the quickstart command."""
from __future__ import annotations

import pytest
from django.contrib.auth import authenticate
from django.core.management import CommandError, call_command

from study.models import Participant, Stimulus, Study
from study.stimuli import StimulusError, import_designed, save_stimuli
from tests.study.factories import make_animation

pytestmark = pytest.mark.django_db


def test_designed_animations_import_once_with_provenance(rebl_dir):
    """The dataset's 36 designed animations become stimuli (id, source, frames, SHA-256); a second
    import changes nothing."""
    first = import_designed(rebl_dir, progress=False)
    assert first.created == 36
    assert import_designed(rebl_dir, progress=False).unchanged == 36
    happy = Stimulus.objects.get(animation="Happy_4")
    assert happy.kind == "designed" and happy.source == "Happy_4" and happy.fps == 25
    assert happy.to_animation().sha256() == happy.sha256 and happy.n_frames == happy.to_animation().n_frames


def test_changed_frames_of_a_shown_stimulus_are_refused(participant):
    """Re-importing a stimulus a participant has seen, with other frames, stops the import."""
    shown = participant.presentations.first().stimulus
    with pytest.raises(StimulusError, match=f"stimulus {shown.animation}: its frames differ"):
        save_stimuli([(make_animation(shown.animation, n_frames=9, seed=99), shown.kind, {})], progress=False,
                     library=shown.library)
    assert Stimulus.objects.get(pk=shown.pk).n_frames == 3


def fake_imports(monkeypatch) -> list:
    """The imports themselves are tested above and in tests/generator; here tiny stand-ins with the
    real ids (36 designed, 216 generated). Returns the dataset directories asked for."""
    from study.stimuli import checkpoint_sha256
    from tests.study.factories import create_stimuli, test_library

    asked = []

    def import_designed(data_dir, progress=True):
        asked.append(data_dir)
        create_stimuli(n_frames=2, n_designed=36, longitudes=[])
        return "36 new"

    def import_generated(checkpoint=None, progress=True, *, steps="radius"):
        create_stimuli(n_frames=2, n_designed=0, library=test_library(checkpoint_sha256(checkpoint), steps))
        return "216 new"
    monkeypatch.setattr("study.quickstart.import_designed", import_designed)
    monkeypatch.setattr("study.quickstart.import_generated", import_generated)
    return asked


def test_quickstart_creates_the_demo_study_links_and_login(rebl_dir, monkeypatch, capsys, settings):
    """quickstart --no-serve imports the stimuli from REBL_DATA, creates study `demo` with the
    virtual robot and links, and prints links and a login that works."""
    settings.REBL_DATA = rebl_dir
    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]  # speed, not security
    asked = fake_imports(monkeypatch)
    call_command("quickstart", "--no-serve")
    assert asked == [rebl_dir]
    out = capsys.readouterr().out
    study = Study.objects.get(name="demo")
    assert study.robot_address == "virtual" and Stimulus.objects.count() == 36 + 216
    codes = list(study.participants.values_list("code", flat=True))
    assert len(codes) == 5 and all(f"/p/{c}/" in out for c in codes)
    password = out.split("password: ")[1].split()[0]
    assert authenticate(username="experimenter", password=password) is not None
    call_command("quickstart", "--no-serve")  # a second run keeps the study and its links
    assert Study.objects.count() == 1 and Participant.objects.count() == 5


def test_quickstart_without_dataset_says_how_to_get_it(tmp_path, settings):
    """Without the dataset, quickstart stops and names fetch_rebl and REBL_DATA."""
    settings.REBL_DATA = tmp_path / "nowhere"
    with pytest.raises(CommandError, match="fetch_rebl") as info:
        call_command("quickstart", "--no-serve")
    assert "REBL_DATA" in str(info.value) and str(tmp_path / "nowhere") in str(info.value)
