"""Exclusion of participants who failed an attention check (``analyze --exclude-failed-attention``).

The study's export has ``attention.csv`` (one row per attention check answered, with ``passed``
true/false) when the study ran attention checks. ``exclude_failed_attention`` copies an export
directory and marks every participant with a failed check as excluded in the copy's
``participants.csv`` (``excluded`` true, the reason in ``exclusion_reason``), so the loader
(``analysis.io.load_study_dir``) drops them and states each one in the report's notes
(``analysis.exclusion.copy_with_exclusions``).
"""
from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

from analysis.exclusion import copy_with_exclusions, read_participants

ATTENTION_FILE = "attention.csv"


def attention_counts(attention_csv: str | Path) -> dict[str, tuple[int, int]]:
    """Participant -> (checks failed, checks answered), for everyone in the file. Raises
    ValueError naming the row whose ``passed`` is not true/false."""
    counts: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    with Path(attention_csv).open(newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        missing = {"participant", "passed"} - set(reader.fieldnames or [])
        if missing:
            raise ValueError(f"{attention_csv}: missing column(s) {', '.join(sorted(missing))}")
        for line, row in enumerate(reader, start=2):
            if row["passed"] not in ("true", "false"):
                raise ValueError(f"{attention_csv}, line {line}: passed is {row['passed']!r}, expected true or false")
            c = counts[row["participant"]]
            c[0] += row["passed"] == "false"
            c[1] += 1
    return {p: (f, n) for p, (f, n) in counts.items()}


def failed_attention(attention_csv: str | Path) -> dict[str, tuple[int, int]]:
    """Participant -> (checks failed, checks answered), for those who failed at least one."""
    return {p: (f, n) for p, (f, n) in attention_counts(attention_csv).items() if f}


def exclude_failed_attention(source: str | Path, target: str | Path) -> list[str]:
    """Copy the export ``source`` to ``target`` with the participants who failed an attention
    check marked excluded; returns one log line per participant excluded (and a summary)."""
    source, target = Path(source), Path(target)
    if not (source / ATTENTION_FILE).is_file():
        raise ValueError(f"{source}: no {ATTENTION_FILE}, so no attention check to exclude by (the study ran "
                         f"none, or was exported before they existed); drop --exclude-failed-attention")
    counts = attention_counts(source / ATTENTION_FILE)
    reasons = {p: f"failed {n_failed} of {n} attention checks" for p, (n_failed, n) in counts.items() if n_failed}
    lines = copy_with_exclusions(source, target, reasons, "--exclude-failed-attention")
    n_excluded = len(lines)
    _, rows = read_participants(source)
    unknown = sorted(set(counts) - {row["participant"] for row in rows})
    if unknown:
        lines.append(f"WARNING: {ATTENTION_FILE} has attention checks of {len(unknown)} participant(s) not in "
                     f"participants.csv ({', '.join(unknown[:10])}{' ...' if len(unknown) > 10 else ''}): ignored")
    lines.append(f"--exclude-failed-attention: {n_excluded} participant(s) excluded for failed attention checks")
    return lines
