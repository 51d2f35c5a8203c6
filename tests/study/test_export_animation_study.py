"""`export_animation ID --study NAME` exports what that study plays: the stimulus of its own
library version (its steps and frames), not a fresh decode with the default steps."""
from __future__ import annotations

import pytest
from django.core.management import CommandError, call_command

from robot.animation import load_animation
from study.models import Stimulus
from tests.study.factories import create_stimuli, create_study
from tests.study.factories import test_library as library_version

pytestmark = pytest.mark.django_db


@pytest.fixture
def two_studies():
    """A study on a constant-steps version and one on a paper's-steps version, the same ids with
    other frames (and other lengths)."""
    constant, radius = library_version("aa" * 32, "constant"), library_version("bb" * 32, "radius")
    create_stimuli(n_frames=6, n_designed=2, library=constant, seed=10)
    create_stimuli(n_frames=4, n_designed=0, library=radius, seed=20)
    return create_study(name="constant-study", library=constant), create_study(name="paper-study", library=radius)


def test_a_generated_id_exports_the_studys_own_stimulus(two_studies, tmp_path):
    """The same id exported for each study gives that study's stored frames (SHA-256 as stored)."""
    for study in two_studies:
        out = tmp_path / f"{study.name}.json"
        call_command("export_animation", "gen_neutral_high_LD3_5", out=str(out), study=study.name)
        stored = Stimulus.objects.get(library=study.library, animation="gen_neutral_high_LD3_5")
        exported = load_animation(out)
        assert exported.sha256() == stored.sha256 and exported.n_frames == stored.n_frames
    out = tmp_path / "by-key.json"
    call_command("export_animation", "gen_neutral_high_LD3_5", out=str(out), library=two_studies[0].library_id)
    assert load_animation(out).n_frames == 6


def test_bad_study_options_are_clear_errors(two_studies, tmp_path):
    """An unknown study, or --study with --library, is a CommandError naming it; no file is written."""
    out = tmp_path / "x.json"
    with pytest.raises(CommandError, match="nobody-study"):
        call_command("export_animation", "gen_neutral_high_LD3_5", out=str(out), study="nobody-study")
    with pytest.raises(CommandError, match="--study or --library, not both"):
        call_command("export_animation", "gen_neutral_high_LD3_5", out=str(out), study="paper-study", library=1)
    with pytest.raises(CommandError, match="gen_neutral_high_LD9_5"):
        call_command("export_animation", "gen_neutral_high_LD9_5", out=str(out), study="paper-study")
    assert not out.exists()
