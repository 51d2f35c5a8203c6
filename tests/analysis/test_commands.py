"""The analysis commands: analyze (--input, --study, --demo), simulate_study, power."""
from __future__ import annotations

import json
import random

import pytest
from django.core.management import CommandError, call_command
from django.test import Client

from analysis.io import load_study_dir
from study import protocol
from study.participant.plan import create_participants, start_participant
from tests.study.factories import create_stimuli, create_study
from tests.study.helpers import advance


@pytest.fixture
def study(db):
    """A database study with small counts (1 trial per cell, 2 Godspeed animations) and tiny stimuli."""
    create_stimuli(n_frames=3, n_designed=6, longitudes=range(1))
    return create_study(counts={"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1})


def test_simulate_study_writes_a_loadable_simulated_study(tmp_path, capsys):
    """simulate_study writes the export format, marked simulated, reproducible from the seed."""
    call_command("simulate_study", "--participants", "5", "--seed", "3", "--out", str(tmp_path / "a"))
    call_command("simulate_study", "--participants", "5", "--seed", "3", "--out", str(tmp_path / "b"))
    assert "5 participants (seed 3)" in capsys.readouterr().out
    data = load_study_dir(tmp_path / "a")
    assert data.simulated and len(data.participants) == 5
    assert (tmp_path / "a" / "ratings.csv").read_bytes() == (tmp_path / "b" / "ratings.csv").read_bytes()


def test_simulate_study_refuses_zero_participants(tmp_path):
    """A clear error instead of an empty study."""
    with pytest.raises(CommandError, match="at least 1 participant"):
        call_command("simulate_study", "--participants", "0", "--out", str(tmp_path))


def test_analyze_demo_works_from_the_committed_fixture(tmp_path, capsys):
    """analyze --demo reports the committed simulated study, saying first that it is simulated."""
    call_command("analyze", "--demo", "--out", str(tmp_path), "--ci", "wald")
    assert "report.html" in capsys.readouterr().out
    assert "SIMULATED DATA" in (tmp_path / "report.md").read_text().splitlines()[0]
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["n_participants"] == 20 and results["ci_method"] == "wald"


def test_analyze_bad_input_is_a_command_error(tmp_path):
    """A directory that is not an export gives a CommandError naming what is missing."""
    (tmp_path / "empty").mkdir()
    with pytest.raises(CommandError, match=r"missing file\(s\) participants\.csv, ratings\.csv, godspeed\.csv"):
        call_command("analyze", "--input", str(tmp_path / "empty"), "--out", str(tmp_path / "out"))


def test_analyze_needs_one_source(tmp_path):
    """One of --input, --study or --demo is required."""
    with pytest.raises(CommandError, match="one of the arguments --input --study --demo is required"):
        call_command("analyze", "--out", str(tmp_path))


@pytest.mark.django_db
def test_analyze_unknown_study(tmp_path):
    """--study with a name that is not in the database says so."""
    with pytest.raises(CommandError, match="no study named 'nope'"):
        call_command("analyze", "--study", "nope", "--out", str(tmp_path))


def _complete(participant, rng: random.Random) -> None:
    """Walk a participant through the whole protocol with varied answers."""
    client = Client()
    start_participant(participant)
    for _ in range(500):
        participant.refresh_from_db()
        kind = participant.current_step["kind"]
        if kind == "debrief":
            return
        extra = {}
        if kind == "rate":
            extra = {name: round(rng.random(), 2) for name, _, _ in protocol.SLIDERS}
        elif kind == "likert":
            extra = {"attention": rng.randint(1, 5), "emotion": rng.randint(1, 5)}
        elif kind == "godspeed":
            extra = {f"{s}__{i}": rng.randint(1, 5) for s, items in protocol.GODSPEED_SCALES.items()
                     for i, _, _ in items}
        elif kind == "demographics":
            extra = {"sex": rng.choice("FM"), "age": rng.randint(20, 40)}
        assert advance(client, participant, **extra).status_code == 302
    raise AssertionError("never reached the debrief")


@pytest.mark.django_db
def test_analyze_study_goes_through_the_export(study, tmp_path):
    """analyze --study exports the database study and analyses it: real data, no simulated banner."""
    rng = random.Random(7)
    for p in create_participants(study, 3):
        _complete(p, rng)
    call_command("analyze", "--study", study.name, "--out", str(tmp_path), "--ci", "wald", "--jobs", "2")
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["simulated"] is False and results["n_participants"] == 3
    assert (tmp_path / "report.md").read_text().startswith("# ")


@pytest.mark.django_db
def test_analyze_study_leaves_out_bots_and_previews_and_says_how_many(study, tmp_path, capsys):
    """analyze --study with 3 people, 2 bots and a preview who all finished analyses the 3 people,
    prints how many bots and previews it left out, and names each in the report's notes."""
    from study.models import Participant

    rng = random.Random(7)
    for p in create_participants(study, 3):
        _complete(p, rng)
    tests = [*create_participants(study, 2, kind=Participant.Kind.BOT),
             *create_participants(study, 1, kind=Participant.Kind.PREVIEW)]
    for p in tests:
        _complete(p, rng)
    capsys.readouterr()
    call_command("analyze", "--study", study.name, "--out", str(tmp_path), "--ci", "wald", "--jobs", "2")
    assert "left out 2 bot(s) and 1 preview(s)" in capsys.readouterr().out
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["n_participants"] == 3
    assert sum(note.startswith("left out ") for note in results["notes"]) == 3
    report = (tmp_path / "report.md").read_text()
    assert all(p.code in report for p in tests)


def test_power_command_writes_table_and_figure(tmp_path, capsys):
    """power runs the simulated analyses and writes its files, stating the unresolved contrasts."""
    call_command("power", "--participants", "8,12", "--reps", "3", "--jobs", "1", "--out", str(tmp_path))
    out = capsys.readouterr().out
    assert "valence neutral < positive (H1)" in out and "power.png" in out
    assert json.loads((tmp_path / "power.json").read_text())["participants"] == [8, 12]


def test_power_command_rejects_bad_sizes(tmp_path):
    """--participants must be integers."""
    with pytest.raises(CommandError, match="comma-separated integers"):
        call_command("power", "--participants", "ten,20", "--out", str(tmp_path))


def test_too_few_participants_is_a_command_error(tmp_path):
    """Two participants cannot carry a repeated-measures ANOVA: a clear error, no report."""
    call_command("simulate_study", "--participants", "2", "--seed", "1", "--out", str(tmp_path / "s"))
    with pytest.raises(CommandError, match="at least 3"):
        call_command("analyze", "--input", str(tmp_path / "s"), "--out", str(tmp_path / "out"))
    assert not (tmp_path / "out" / "results.json").exists()
