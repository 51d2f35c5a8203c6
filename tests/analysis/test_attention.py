"""Excluding participants who failed an attention check (analyze --exclude-failed-attention)."""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from django.core.management import CommandError, call_command

from analysis.attention import exclude_failed_attention, failed_attention
from analysis.io import load_study_dir

DEMO = Path(__file__).resolve().parents[2] / "fixtures" / "demo_study"


def with_attention(tmp_path: Path, rows: list[tuple[str, int, str]]) -> Path:
    """A copy of the demo study with an attention.csv of (participant, check, passed) rows."""
    src = tmp_path / "src"
    shutil.copytree(DEMO, src)
    lines = ["participant,check,after_trial,animation,valence,arousal,dominance,passed,plays_rating,shown_at,rated_at,protocol_version"]
    lines += [f"{p},{k},3,gen_x,1.0,1.0,{'1.0' if ok == 'true' else '0.2'},{ok},1,,,simulated-1" for p, k, ok in rows]
    (src / "attention.csv").write_text("\n".join(lines) + "\n")
    return src


def test_failed_participants_are_excluded_and_listed(tmp_path):
    """A participant with any failed check is marked excluded in the copy (with the count as
    the reason), dropped by the loader and named in its notes; one who passed every check stays;
    the other files are copied unchanged."""
    src = with_attention(tmp_path, [("S0001", 1, "true"), ("S0001", 2, "false"), ("S0002", 1, "true"),
                                    ("S0002", 2, "true")])
    lines = exclude_failed_attention(src, tmp_path / "out")
    assert lines[0] == "excluded S0001: failed 1 of 2 attention checks (--exclude-failed-attention)"
    assert "1 participant(s) excluded" in lines[-1]
    data = load_study_dir(tmp_path / "out")
    assert "S0001" not in set(data.participants["participant"]) and "S0002" in set(data.participants["participant"])
    assert "S0001" not in set(data.ratings["participant"])
    assert any("S0001" in n and "attention" in n for n in data.notes)
    assert (tmp_path / "out" / "ratings.csv").read_bytes() == (src / "ratings.csv").read_bytes()
    full = load_study_dir(src)
    assert len(full.participants) == len(data.participants) + 1


def test_unknown_ids_in_attention_csv_are_warned_about(tmp_path):
    """Attention checks of a participant not in participants.csv are named in a warning, not
    ignored silently."""
    src = with_attention(tmp_path, [("S0001", 1, "true"), ("S9999", 1, "false")])
    lines = exclude_failed_attention(src, tmp_path / "out")
    warning = [x for x in lines if x.startswith("WARNING")]
    assert len(warning) == 1 and "S9999" in warning[0] and "not in participants.csv" in warning[0]
    assert "0 participant(s) excluded" in lines[-1]


def test_a_bad_passed_cell_is_named(tmp_path):
    """attention.csv's passed must be true/false; the error names the file and line."""
    src = with_attention(tmp_path, [("S0001", 1, "yes")])
    with pytest.raises(ValueError, match="line 2: passed is 'yes'"):
        failed_attention(src / "attention.csv")


def test_analyze_without_attention_csv_says_so(tmp_path):
    """--exclude-failed-attention on an export without attention.csv is a clear command error."""
    with pytest.raises(CommandError, match="no attention.csv"):
        call_command("analyze", "--input", str(DEMO), "--exclude-failed-attention", "--out", str(tmp_path / "r"))


def test_analyze_lists_the_exclusions_and_analyses_the_checked_copy(tmp_path, monkeypatch, capsys):
    """analyze --exclude-failed-attention writes one log line per participant excluded and runs
    the analysis on the copy where they are marked excluded (the analysis itself is stubbed)."""
    import analysis.management.commands.analyze as command

    seen = {}

    def fake_analyze(source, out, ci, jobs, **settings):
        seen["excluded"] = set(load_study_dir(source).participants["participant"])
        return {"html": "r.html", "markdown": "r.md", "results": "r.json", "tables": "t", "figures": "f", "elapsed_s": 0.0}

    monkeypatch.setattr(command, "analyze", fake_analyze)
    src = with_attention(tmp_path, [("S0003", 1, "false")])
    call_command("analyze", "--input", str(src), "--exclude-failed-attention", "--out", str(tmp_path / "r"))
    out = capsys.readouterr().out
    assert "excluded S0003: failed 1 of 1 attention checks" in out
    assert "S0003" not in seen["excluded"] and "S0001" in seen["excluded"]
