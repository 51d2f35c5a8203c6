"""The loader reads the export format exactly; each bad input gets a clear error or a stated exclusion."""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from analysis.io import StudyDataError, load_study_dir, write_study_dir
from analysis.simulate import write_simulated_study


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    """A valid simulated study of 4 participants, written once."""
    return write_simulated_study(4, seed=11, out=tmp_path_factory.mktemp("pristine"))


@pytest.fixture
def study_dir(pristine, tmp_path) -> Path:
    """A fresh copy of the valid study that a test may break."""
    return Path(shutil.copytree(pristine, tmp_path / "study"))


def edit(directory: Path, fname: str, change) -> None:
    """Apply ``change`` to one CSV read as strings, and write it back."""
    df = pd.read_csv(directory / fname, dtype=str, keep_default_na=False)
    df = change(df)
    df.to_csv(directory / fname, index=False)


def set_cell(fname: str, row: int, column: str, value: str):
    def change(df):
        df.loc[row, column] = value
        return df
    return fname, change


def test_valid_export_loads_with_types_and_simulated_flag(study_dir):
    """A valid export loads whole, typed, marked simulated, with its protocol version."""
    data = load_study_dir(study_dir)
    assert data.simulated is True
    assert data.protocol_version == "simulated-1"
    assert len(data.participants) == 4 and len(data.ratings) == 4 * 18
    assert data.ratings["valence"].dtype == float and data.ratings["attention"].dtype == "int64"
    assert str(data.ratings["shown_at"].dt.tz) == "UTC"
    assert data.notes == []


def test_round_trip_keeps_every_value(study_dir, tmp_path):
    """Writing a loaded study and loading it again gives the same tables."""
    first = load_study_dir(study_dir)
    second = load_study_dir(write_study_dir(first, tmp_path / "again"))
    for name in ("participants", "ratings", "godspeed", "stimuli", "presentations"):
        pd.testing.assert_frame_equal(getattr(first, name), getattr(second, name))


def test_missing_file_is_named(study_dir):
    """A missing required file is named in the error."""
    (study_dir / "godspeed.csv").unlink()
    with pytest.raises(StudyDataError, match=r"missing file\(s\) godspeed\.csv"):
        load_study_dir(study_dir)


def test_not_a_directory(tmp_path):
    """A path that is not a directory is refused with what was expected."""
    with pytest.raises(StudyDataError, match="not a directory"):
        load_study_dir(tmp_path / "nowhere")


def test_missing_column_is_named(study_dir):
    """A missing column names the file and the column."""
    edit(study_dir, "ratings.csv", lambda df: df.drop(columns=["valence"]))
    with pytest.raises(StudyDataError, match=r"ratings\.csv: missing column\(s\) valence"):
        load_study_dir(study_dir)


BAD_VALUES = [
    (set_cell("ratings.csv", 1, "v_cond", "happy"),
     r"ratings\.csv, line 3, column 'v_cond': 'happy'; expected one of negative, neutral, positive"),
    (set_cell("ratings.csv", 0, "a_cond", "extreme"), r"line 2, column 'a_cond': 'extreme'; expected one of low"),
    (set_cell("ratings.csv", 4, "valence", "1.2"), r"ratings\.csv, line 6, column 'valence': '1\.2'; expected a number in \[0, 1\]"),
    (set_cell("ratings.csv", 4, "dominance", "-0.01"), r"column 'dominance': '-0\.01'; expected a number in \[0, 1\]"),
    (set_cell("ratings.csv", 2, "arousal", "high"), r"column 'arousal': 'high'; expected a number"),
    (set_cell("ratings.csv", 2, "attention", "6"), r"column 'attention': '6'; expected an integer in \[1, 5\]"),
    (set_cell("ratings.csv", 2, "emotion", "3.5"), r"column 'emotion': '3\.5'; expected an integer"),
    (set_cell("ratings.csv", 2, "trial", "19"), r"column 'trial': '19'; expected an integer in \[1, 18\]"),
    (set_cell("ratings.csv", 2, "plays_rating", "0"), r"column 'plays_rating': '0'; expected an integer >= 1"),
    (set_cell("ratings.csv", 2, "rated_at", "yesterday"), r"column 'rated_at': 'yesterday'; expected an ISO 8601"),
    (set_cell("ratings.csv", 2, "valence", ""), r"ratings\.csv, line 4, column 'valence': ''; expected a value \(the cell is empty\)"),
    (set_cell("godspeed.csv", 3, "score", "0"), r"godspeed\.csv, line 5, column 'score': '0'; expected an integer in \[1, 5\]"),
    (set_cell("godspeed.csv", 3, "part", "B"), r"godspeed\.csv, line 5, column 'part': 'B'; expected one of A, C"),
    (set_cell("godspeed.csv", 0, "item", "dead_alive"),
     r"godspeed\.csv, line 2, column 'item': 'dead_alive' is not an item of anthropomorphism"),
    (set_cell("participants.csv", 0, "sex", "female"), r"participants\.csv, line 2, column 'sex': 'female'; expected one of F, M, O, N, X"),
    (set_cell("participants.csv", 1, "age", "26.5"), r"column 'age': '26\.5'; expected an integer"),
    (set_cell("participants.csv", 1, "robot_experience", "11"), r"column 'robot_experience': '11'; expected an integer in \[0, 10\]"),
    (set_cell("participants.csv", 1, "completed", "yes"), r"column 'completed': 'yes'; expected true or false"),
    (set_cell("participants.csv", 1, "completed_at", ""), r"column 'completed_at': empty although completed is true"),
    (set_cell("stimuli.csv", 40, "axis", "LD4"), r"stimuli\.csv, line 42, column 'axis': 'LD4'; expected one of LD1, LD2, LD3"),
]


@pytest.mark.parametrize("mutation, message", BAD_VALUES, ids=[m[0][0] + ":" + m[1][:30] for m in BAD_VALUES])
def test_bad_value_names_file_line_column_and_expectation(study_dir, mutation, message):
    """Each out-of-range or unknown value is reported with its file, line, column and what was expected."""
    fname, change = mutation
    edit(study_dir, fname, change)
    with pytest.raises(StudyDataError, match=message):
        load_study_dir(study_dir)


def test_many_problems_are_listed_together(study_dir):
    """All problems are reported at once, the long tail counted."""
    edit(study_dir, "ratings.csv", lambda df: df.assign(valence="2"))
    with pytest.raises(StudyDataError) as err:
        load_study_dir(study_dir)
    assert str(err.value).count("column 'valence'") == 10
    # every bad row is counted (4 participants x 18 trials = 72), not only the ones worded
    n_rows = len(pd.read_csv(study_dir / "ratings.csv"))
    assert re.search(rf"\.\.\. and {n_rows - 10} more", str(err.value)), str(err.value)[-80:]


def test_protocol_version_mix_is_refused(study_dir):
    """Rows of two protocol versions are never mixed silently."""
    edit(study_dir, "godspeed.csv", lambda df: df.assign(protocol_version="paper-2"))
    with pytest.raises(StudyDataError, match=r"protocol_version: the files mix 2 values"):
        load_study_dir(study_dir)


def test_simulated_and_real_rows_are_not_mixed(study_dir):
    """A file claiming real data beside simulated files is refused."""
    edit(study_dir, "ratings.csv", lambda df: df.assign(simulated="false"))
    with pytest.raises(StudyDataError, match=r"simulated: the files mix 2 values"):
        load_study_dir(study_dir)


def test_export_without_simulated_column_is_real(study_dir):
    """Files without a ``simulated`` column are real data."""
    for f in ("participants.csv", "ratings.csv", "godspeed.csv", "stimuli.csv", "presentations.csv"):
        edit(study_dir, f, lambda df: df.drop(columns=["simulated"]))
    assert load_study_dir(study_dir).simulated is False


def test_duplicate_rows_are_refused(study_dir):
    """A second row for the same participant and trial is a duplicate, with both lines named."""
    edit(study_dir, "ratings.csv", lambda df: pd.concat([df, df.iloc[[5]]], ignore_index=True))
    with pytest.raises(StudyDataError, match=r"ratings\.csv, line 74: duplicate row for participant='S0001', "
                                             r"trial='6' \(first at line 7\)"):
        load_study_dir(study_dir)


def test_unknown_participant_is_refused(study_dir):
    """Ratings of a participant that participants.csv does not list are an error."""
    edit(study_dir, "ratings.csv", lambda df: df.assign(participant=df["participant"].replace("S0002", "S9999")))
    with pytest.raises(StudyDataError, match=r"ratings\.csv, line \d+, column 'participant': 'S9999' is not in participants\.csv"):
        load_study_dir(study_dir)


def test_unknown_animation_is_refused(study_dir):
    """A rated animation missing from stimuli.csv is an error."""
    edit(study_dir, "stimuli.csv", lambda df: df.iloc[40:])
    with pytest.raises(StudyDataError, match=r"column 'animation': 'designed_\d+' is not in stimuli\.csv|"
                                             r"column 'animation': 'gen_\w+' is not in stimuli\.csv"):
        load_study_dir(study_dir)


def test_condition_disagreeing_with_stimulus_is_refused(study_dir):
    """A trial whose v_cond is not its animation's v_cond is an error."""
    def change(df):
        df.loc[0, "v_cond"] = {"negative": "positive"}.get(df.loc[0, "v_cond"], "negative")
        return df
    edit(study_dir, "ratings.csv", change)
    with pytest.raises(StudyDataError, match=r"ratings\.csv, line 2, column 'v_cond': .* but stimuli\.csv gives"):
        load_study_dir(study_dir)


def test_excluded_participant_is_removed_and_stated(study_dir):
    """``excluded = true`` removes the participant from every table, with the reason in the notes."""
    def change(df):
        df["excluded"] = ["false", "true", "false", "false"]
        df["exclusion_reason"] = ["", "fell asleep", "", ""]
        return df
    edit(study_dir, "participants.csv", change)
    data = load_study_dir(study_dir)
    assert "S0002" not in set(data.participants["participant"])
    for table in (data.ratings, data.godspeed, data.presentations):
        assert "S0002" not in set(table["participant"])
    assert data.notes == ["excluded S0002: marked excluded by the experimenter: fell asleep"]


def test_attention_exclusion_is_not_called_the_experimenter_s(study_dir):
    """A participant excluded by --exclude-failed-attention is stated as such, one excluded by
    hand as marked by the experimenter."""
    def change(df):
        df["excluded"] = ["true", "true"] + ["false"] * (len(df) - 2)
        df["exclusion_reason"] = ["failed 1 of 3 attention checks (--exclude-failed-attention)", "fell asleep"] \
            + [""] * (len(df) - 2)
        return df
    edit(study_dir, "participants.csv", change)
    notes = load_study_dir(study_dir).notes
    assert "excluded S0001: failed 1 of 3 attention checks (--exclude-failed-attention)" in notes
    assert "excluded S0002: marked excluded by the experimenter: fell asleep" in notes


def test_incomplete_participant_is_removed_and_stated(study_dir):
    """A participant who did not complete the study is excluded, and the report is told why."""
    def change(df):
        df.loc[2, "completed"] = "false"
        df.loc[2, "completed_at"] = ""
        return df
    edit(study_dir, "participants.csv", change)
    data = load_study_dir(study_dir)
    assert len(data.participants) == 3 and "S0003" not in set(data.ratings["participant"])
    assert data.notes == ["excluded S0003: did not complete the study (completed = false)"]


def test_no_participant_left_is_an_error(study_dir):
    """Excluding everyone leaves nothing to analyse: an error, not an empty report."""
    edit(study_dir, "participants.csv", lambda df: df.assign(excluded="true"))
    with pytest.raises(StudyDataError, match="no participant is left after exclusions"):
        load_study_dir(study_dir)


def test_optional_files_may_be_absent(study_dir):
    """Without stimuli.csv the study still loads, and the notes say what was not cross-checked."""
    (study_dir / "stimuli.csv").unlink()
    (study_dir / "presentations.csv").unlink()
    data = load_study_dir(study_dir)
    assert data.stimuli is None and data.presentations is None
    assert any("stimuli.csv absent" in n for n in data.notes)
