"""The experimenter's export zip: the format's CSVs, a codebook of every column and item, the
protocol, each participant's plan, and exclusions stated."""
from __future__ import annotations

import csv
import io
import json
import zipfile

import pytest

from study import protocol
from study.export.archive import codebook_rows
from study.export.responses import export_responses
from study.participant.plan import create_participants, rebuild_plan
from tests.study.experimenter_helpers import answered_participant, login_client
from tests.study.factories import create_stimuli, create_study

pytestmark = pytest.mark.django_db

CSVS = ["participants.csv", "ratings.csv", "godspeed.csv", "stimuli.csv", "presentations.csv", "plays.csv",
        "practice.csv", "wording.csv", "attention.csv", "flags.csv"]


@pytest.fixture
def study():
    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    study = create_study("s1", owner_name="alice", seed=99)
    answered_participant(study)
    excluded = answered_participant(study, straightline=True)
    excluded.excluded, excluded.exclusion_reason = True, "straight-lined every questionnaire"
    excluded.save()
    create_participants(study, 1)  # never started: no rows, no plan
    return study


@pytest.fixture
def archive(study):
    response = login_client("alice").get("/experimenter/s1/export.zip")
    assert response.status_code == 200 and response["Content-Type"] == "application/zip"
    assert 's1-export.zip' in response["Content-Disposition"]
    return zipfile.ZipFile(io.BytesIO(response.content))


def _rows(archive, name):
    return list(csv.DictReader(io.StringIO(archive.read(name).decode("utf-8"))))


def test_zip_holds_the_format_csvs_exactly_as_export_responses_writes_them(archive, study, tmp_path):
    """Every CSV of the data format is in the zip, byte for byte what `export_responses` writes."""
    assert set(archive.namelist()) == set(CSVS) | {"codebook.csv", "codebook.md", "protocol.json", "plans.json"}
    written = export_responses(study, tmp_path)
    for name in CSVS:
        assert archive.read(name) == written[name].read_bytes(), name
    assert len(_rows(archive, "ratings.csv")) == 2 * 18 and len(_rows(archive, "godspeed.csv")) == 2 * 4 * 11


def test_exclusion_and_its_reason_are_in_the_export(archive):
    """The excluded participant is marked excluded with the experimenter's reason; the other not."""
    rows = _rows(archive, "participants.csv")
    assert sorted((r["excluded"], r["exclusion_reason"]) for r in rows) == [
        ("false", ""), ("true", "straight-lined every questionnaire")]


def test_codebook_describes_every_column_and_every_item(archive):
    """codebook.csv has a row for each column of each CSV in the zip, and the wording and coding
    of all 11 Godspeed items, the 3 sliders and the 2 Likert items."""
    book = _rows(archive, "codebook.csv")
    described = {(r["file"], r["column"]) for r in book}
    for name in CSVS:
        header = next(csv.reader(io.StringIO(archive.read(name).decode())))
        assert {(name, c) for c in header} <= described, name
    assert all(r["meaning"] for r in book)
    items = [r for r in book if r["column"].startswith("score (scale=")]
    assert len(items) == 11
    assert {"file": "godspeed.csv", "column": "score (scale=anthropomorphism, item=rigid_elegant)", "type": "integer",
            "coding": "1 = Moving rigidly ... 5 = Moving elegantly",
            "meaning": "Godspeed anthropomorphism: Moving rigidly / Moving elegantly (5-point semantic differential)"} in book
    likert = [r for r in book if r["meaning"].startswith('Likert item: "')]
    assert [r["column"] for r in likert] == ["attention", "emotion"]
    assert "The robot's behaviour draws my attention" in likert[0]["meaning"]
    assert "1 = Strongly disagree" in likert[0]["coding"] and "5 = Strongly agree" in likert[0]["coding"]
    sliders = {r["column"]: r["coding"] for r in book if r["meaning"].startswith("slider ")}
    assert sliders["dominance"].startswith("0 = Submissive ... 1 = Dominant")
    assert "## ratings.csv" in archive.read("codebook.md").decode()


def test_codebook_refuses_an_undescribed_column():
    """A CSV column with no description stops the export with a message naming file and column."""
    with pytest.raises(ValueError, match=r"column 'mood' of ratings.csv has no description"):
        codebook_rows({"ratings.csv": ["participant", "mood"]})


def test_protocol_document_states_version_counts_seed_and_items(archive, study):
    """protocol.json carries the protocol version, the study's counts, seed, robot, consent text
    and the declared items."""
    doc = json.loads(archive.read("protocol.json"))
    assert doc["protocol_version"] == protocol.PROTOCOL_VERSION == study.protocol_version
    assert doc["counts"] == study.protocol.as_dict() and doc["seed"] == 99 and doc["robot"] == "virtual"
    assert doc["consent_text"] == study.consent_text
    assert [i[0] for i in doc["godspeed"]["animacy"]] == [i[0] for i in protocol.GODSPEED_SCALES["animacy"]]


def test_plans_are_each_participants_stored_plan_and_rebuild(archive, study):
    """plans.json has every started participant's stored plan, which draws again identically
    from the study seed and the code."""
    doc = json.loads(archive.read("plans.json"))
    started = list(study.participants.exclude(status="new"))
    assert doc["seed"] == 99 and set(doc["participants"]) == {p.code for p in started}
    for p in started:
        assert doc["participants"][p.code] == p.plan == rebuild_plan(p)


def test_practice_answers_are_exported_documented_and_left_out_of_the_analysis(archive, study, tmp_path):
    """practice.csv holds each started participant's practice trials (3 each) with the stored
    sliders and Likert answers, the codebook describes each of its columns, ratings.csv has no
    practice trial, and the analysis reads the export as before."""
    from analysis.io import load_study_dir
    from study.models import Trial

    rows = _rows(archive, "practice.csv")
    assert len(rows) == 2 * 3 and sorted({r["trial"] for r in rows}) == ["1", "2", "3"]
    trial = Trial.objects.get(participant__code=rows[0]["participant"], part="practice", position=int(rows[0]["trial"]))
    assert float(rows[0]["valence"]) == trial.valence and int(rows[0]["attention"]) == trial.attention
    practice = set(Trial.objects.filter(part="practice").values_list("participant__code", "stimulus__animation"))
    assert practice == {(r["participant"], r["animation"]) for r in rows}
    assert not practice & {(r["participant"], r["animation"]) for r in _rows(archive, "ratings.csv")}
    described = {r["column"] for r in _rows(archive, "codebook.csv") if r["file"] == "practice.csv"}
    assert described == set(rows[0]) and "practice.csv" in archive.read("codebook.md").decode()
    archive.extractall(tmp_path)
    data = load_study_dir(tmp_path)
    assert len(data.ratings) == 18  # the included participant's Part B only (the other is excluded)
