"""The data-quality flags in the analysis (issue 20): ``analyze --exclude-flagged KIND,...``
excludes by flag and lists whom it excluded; the report's participant table counts the flags."""
from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest
from django.core.management import CommandError, call_command

from analysis.flags import FLAG_CODES, exclude_flagged, flag_counts, parse_kinds
from analysis.io import load_study_dir
from analysis.report_tables import demographics, demographics_table

DEMO = Path(__file__).resolve().parents[2] / "fixtures" / "demo_study"


def with_flags(tmp_path: Path, flags: dict[str, str]) -> Path:
    """A copy of the demo study whose participants.csv has a flags column (participant -> cell)
    and active_minutes."""
    src = tmp_path / "src"
    shutil.copytree(DEMO, src)
    with (src / "participants.csv").open(newline="") as f:
        reader = csv.DictReader(f)
        header, rows = list(reader.fieldnames), list(reader)
    header[header.index("protocol_version"):header.index("protocol_version")] = ["active_minutes", "flags"]
    for i, row in enumerate(rows):
        row["flags"] = flags.get(row["participant"], "")
        row["active_minutes"] = f"{20 + i % 7:.1f}"
    with (src / "participants.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=header, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return src


def test_the_flag_codes_are_the_studys():
    """analysis.flags knows exactly the flags study.experimenter.quality raises (the analysis
    imports nothing from the study, so this keeps the two in step)."""
    from study.experimenter.quality import CODES

    assert set(FLAG_CODES) == set(CODES)


def test_kinds_are_parsed_and_an_unknown_one_is_named():
    """A comma-separated list of known flags is accepted (duplicates once); an unknown flag or
    an empty list is a ValueError naming it and the known ones."""
    assert parse_kinds("tab_hidden, rated_early,tab_hidden") == ["tab_hidden", "rated_early"]
    with pytest.raises(ValueError, match="unknown flag.*'tab_hiden'.*rated_early"):
        parse_kinds("tab_hiden")
    with pytest.raises(ValueError, match="needs one or more flags"):
        parse_kinds(" , ")


def test_flagged_participants_are_excluded_and_listed(tmp_path):
    """Participants with one of the given flags are marked excluded in the copy, with the flags
    as the reason, dropped by the loader and named in its notes; a participant with only other
    flags stays; the other files are copied unchanged."""
    src = with_flags(tmp_path, {"S0001": "tab_hidden", "S0002": "rated_early;straightlined", "S0003": "rated_early"})
    lines = exclude_flagged(src, tmp_path / "out", ["tab_hidden", "straightlined"])
    assert lines[:2] == ["excluded S0001: flagged tab_hidden (--exclude-flagged)",
                         "excluded S0002: flagged straightlined (--exclude-flagged)"]
    assert lines[-1] == "--exclude-flagged tab_hidden,straightlined: 2 participant(s) excluded"
    data = load_study_dir(tmp_path / "out")
    kept = set(data.participants["participant"])
    assert {"S0001", "S0002"}.isdisjoint(kept) and "S0003" in kept
    assert any("S0002" in n and "flagged straightlined" in n for n in data.notes)
    assert (tmp_path / "out" / "ratings.csv").read_bytes() == (src / "ratings.csv").read_bytes()


def test_an_export_without_flags_is_refused(tmp_path):
    """An export from before the flags (no flags column) cannot be filtered by them: the
    command says so and what to do."""
    with pytest.raises(CommandError, match="no flags column.*export the study again"):
        call_command("analyze", "--input", str(DEMO), "--exclude-flagged", "tab_hidden", "--out", str(tmp_path / "r"))
    with pytest.raises(CommandError, match="unknown flag"):
        call_command("analyze", "--input", str(DEMO), "--exclude-flagged", "bogus", "--out", str(tmp_path / "r"))


def test_analyze_lists_the_exclusions_and_analyses_the_filtered_copy(tmp_path, monkeypatch, capsys):
    """analyze --exclude-flagged writes one line per participant excluded and analyses the copy
    without them (the analysis itself is stubbed)."""
    import analysis.management.commands.analyze as command

    seen = {}

    def fake_analyze(source, out, ci, jobs, **settings):
        seen["kept"] = set(load_study_dir(source).participants["participant"])
        return {"html": "r.html", "markdown": "r.md", "results": "r.json", "tables": "t", "figures": "f", "elapsed_s": 0.0}

    monkeypatch.setattr(command, "analyze", fake_analyze)
    src = with_flags(tmp_path, {"S0004": "attention_failed;tab_hidden"})
    call_command("analyze", "--input", str(src), "--exclude-flagged", "attention_failed", "--out", str(tmp_path / "r"))
    out = capsys.readouterr().out
    assert "excluded S0004: flagged attention_failed (--exclude-flagged)" in out and "1 participant(s) excluded" in out
    assert "S0004" not in seen["kept"] and "S0001" in seen["kept"]


def test_the_participant_table_counts_the_flags_and_the_active_time(tmp_path):
    """With flags in participants.csv, the report's participant table has a row of how many
    analysed participants carry a flag, by flag, and one of their active time; without, neither."""
    src = with_flags(tmp_path, {"S0001": "tab_hidden", "S0002": "rated_early;tab_hidden"})
    d = demographics(load_study_dir(src).participants)
    assert d["flagged"] == 2 and d["flags"]["tab_hidden"] == 2 and d["flags"]["rated_early"] == 1
    rows = {r[0]: r for r in demographics_table(d).rows}
    assert rows["with a data-quality flag"][1:] == ["2", "rated_early: 1, tab_hidden: 2"]
    assert rows["active time (minutes)"][1].startswith("2")
    plain = demographics(load_study_dir(DEMO).participants)
    assert "flags" not in plain and flag_counts(load_study_dir(DEMO).participants) is None
    assert "with a data-quality flag" not in {r[0] for r in demographics_table(plain).rows}
