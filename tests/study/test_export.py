"""The export equals the database and follows study-data-format.md."""
from __future__ import annotations

import pandas as pd
import pytest
from django.core.management import CommandError, call_command
from django.test import Client

from study.export.responses import HEADERS, export_responses
from study.models import GodspeedAnswer, Participant, Presentation, Stimulus, Trial
from study.participant.plan import create_participants, start_participant
from tests.study.helpers import run_to

pytestmark = pytest.mark.django_db

FORMAT_COLUMNS = {  # the columns study-data-format.md names, per file
    "participants.csv": ["participant", "sex", "age", "robot_experience", "started_at", "completed_at", "completed",
                         "protocol_version"],
    "ratings.csv": ["participant", "trial", "animation", "v_cond", "a_cond", "valence", "arousal", "dominance",
                    "attention", "emotion", "plays_rating", "plays_likert", "shown_at", "rated_at", "answered_at",
                    "protocol_version"],
    "godspeed.csv": ["participant", "part", "set", "scale", "item", "score", "answered_at", "protocol_version"],
    "stimuli.csv": ["animation", "kind", "source", "v_cond", "a_cond", "c", "radius", "axis", "longitude", "n_frames",
                    "fps", "checkpoint", "sha256", "protocol_version"],
    "presentations.csv": ["participant", "part", "set", "position", "animation", "protocol_version"],
}


@pytest.fixture
def finished(study):
    """One participant through to the end, one halfway through Part B, one never started."""
    done, half, _ = create_participants(study, 3)
    start_participant(done)
    start_participant(half)
    run_to(Client(), done, "debrief")
    run_to(Client(), half, "rate", "B")
    Participant.objects.filter(pk=half.pk).update(excluded=True, exclusion_reason="left early")
    return study


def test_every_file_has_the_format_columns(finished, tmp_path):
    """Each file carries (at least, and in order) the columns the format names."""
    export_responses(finished, tmp_path)
    for name, columns in FORMAT_COLUMNS.items():
        header = list(pd.read_csv(tmp_path / name, nrows=0).columns)
        assert [c for c in header if c in columns] == columns, name
    assert "excluded" in HEADERS["participants.csv"] and "exclusion_reason" in HEADERS["participants.csv"]


def test_export_equals_the_database(finished, tmp_path):
    """Row counts and values of every file equal what the database holds."""
    export_responses(finished, tmp_path)
    people = pd.read_csv(tmp_path / "participants.csv", dtype=str, keep_default_na=False)
    assert len(people) == 2  # the one who never pressed Start is not a participant yet
    done = Participant.objects.get(study=finished, status="completed")
    row = people.set_index("participant").loc[done.code]
    assert (row.sex, int(row.age), int(row.robot_experience), row.completed, row.excluded) == ("F", 30, 4, "true", "false")
    half = people[people.excluded == "true"].iloc[0]
    assert half.completed == "false" and half.completed_at == "" and half.exclusion_reason == "left early"

    ratings = pd.read_csv(tmp_path / "ratings.csv")
    db = Trial.objects.filter(part="B", answered_at__isnull=False)
    assert len(ratings) == db.count() == 9
    assert ratings.valence.eq(0.42).all() and ratings.attention.eq(4).all() and ratings.emotion.eq(2).all()
    assert sorted(ratings.trial) == list(range(1, 10))
    first = db.get(participant=done, position=1)
    r1 = ratings[ratings.trial == 1].iloc[0]
    assert (r1.animation, r1.v_cond, r1.a_cond) == (first.stimulus.animation, first.stimulus.v_cond, first.stimulus.a_cond)
    assert pd.Timestamp(r1.rated_at) == pd.Timestamp(first.rated_at)

    godspeed = pd.read_csv(tmp_path / "godspeed.csv")
    assert len(godspeed) == GodspeedAnswer.objects.count() == 4 * 11 + 2 * 11  # the half-way one did Part A
    mine = godspeed[godspeed.participant == done.code]
    assert set(mine.part) == {"A", "C"} and set(mine.set) == {"designed", "generated"}
    assert set(mine.groupby(["part", "set"]).size()) == {11}

    stimuli = pd.read_csv(tmp_path / "stimuli.csv", keep_default_na=False)
    assert len(stimuli) == Stimulus.objects.count() == 33
    gen = stimuli[stimuli.animation == "gen_positive_high_LD2_0"].iloc[0]
    assert (gen.kind, float(gen.c), float(gen.radius), gen.axis, int(gen.longitude), int(gen.fps)) == (
        "generated", 1.0, 5.0, "LD2", 0, 25)
    assert gen.sha256 == Stimulus.objects.get(animation="gen_positive_high_LD2_0").to_animation().sha256()

    presentations = pd.read_csv(tmp_path / "presentations.csv", keep_default_na=False)
    assert len(presentations) == Presentation.objects.count()
    plan_b = [a for a in done.plan["B"]]
    mine = presentations[(presentations.participant == done.code) & (presentations.part == "B")]
    assert list(mine.sort_values("position").animation) == plan_b


def test_timestamps_are_iso_utc_and_versions_present(finished, tmp_path):
    """Timestamps end in Z (UTC), booleans are true/false, every file carries protocol_version."""
    export_responses(finished, tmp_path)
    ratings = pd.read_csv(tmp_path / "ratings.csv")
    assert ratings.shown_at.str.match(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{6}Z$").all()
    for name in HEADERS:
        assert set(pd.read_csv(tmp_path / name).protocol_version) <= {finished.protocol_version}, name


def test_command_writes_the_files_and_names_an_unknown_study(finished, tmp_path):
    """export_responses --study --out writes every file; an unknown study is a CommandError naming it."""
    call_command("export_responses", study=finished.name, out=str(tmp_path / "out"))
    assert sorted(p.name for p in (tmp_path / "out").glob("*.csv")) == sorted(HEADERS)
    with pytest.raises(CommandError, match="no study named 'nope'"):
        call_command("export_responses", study="nope", out=str(tmp_path))
