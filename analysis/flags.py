"""The study's data-quality flags as the analysis reads them, and exclusion by flag
(``analyze --exclude-flagged KIND,...``).

The export lists each participant's flags in ``participants.csv`` (``flags``: codes separated
by ";"; ``flags.csv`` has each flag with the trials it concerns). The codes are the study's
(``study.experimenter.quality.CODES``; the analysis imports nothing from the study, and
tests/analysis/test_flags.py checks that the two lists agree).
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path

import pandas as pd

from analysis.exclusion import copy_with_exclusions, read_participants

FLAG_CODES = ("rated_early", "straightlined", "tab_hidden", "attention_failed")  # no first_touch: docs/sliders.md
SEPARATOR = ";"
OPTION = "--exclude-flagged"


def parse_kinds(text: str) -> list[str]:
    """``"rated_early,tab_hidden"`` as a list of flag codes; ValueError naming an unknown one."""
    kinds = [k.strip() for k in text.split(",") if k.strip()]
    if not kinds:
        raise ValueError(f"{OPTION} needs one or more flags, comma-separated: {', '.join(FLAG_CODES)}")
    unknown = [k for k in kinds if k not in FLAG_CODES]
    if unknown:
        raise ValueError(f"{OPTION}: unknown flag(s) {', '.join(map(repr, unknown))}; "
                         f"the flags are {', '.join(FLAG_CODES)}")
    return list(dict.fromkeys(kinds))


def codes_of(cell: object) -> list[str]:
    """The flag codes of one ``flags`` cell (empty, None or NaN: none)."""
    return [c for c in str(cell).split(SEPARATOR) if c] if isinstance(cell, str) else []


def flag_counts(participants: pd.DataFrame) -> dict[str, int] | None:
    """How many of ``participants`` carry each flag (every code, 0 included), None when the
    table has no ``flags`` column (an export from before the flags were exported)."""
    if "flags" not in participants.columns:
        return None
    counts = Counter(code for cell in participants["flags"] for code in codes_of(cell))
    return {code: int(counts.get(code, 0)) for code in FLAG_CODES}


def exclude_flagged(source: str | Path, target: str | Path, kinds: list[str]) -> list[str]:
    """Copy the export ``source`` to ``target`` with every participant who carries one of the
    flags ``kinds`` marked excluded; returns one line per participant excluded and a summary.
    ValueError when the export has no ``flags`` column."""
    source = Path(source)
    header, rows = read_participants(source)
    if "flags" not in header:
        raise ValueError(f"{source}/participants.csv has no flags column (exported before the quality flags "
                         f"were exported): export the study again, or drop {OPTION}")
    reasons = {}
    for row in rows:
        hit = [code for code in codes_of(row["flags"]) if code in kinds]
        if hit:
            reasons[row["participant"]] = "flagged " + ", ".join(hit)
    lines = copy_with_exclusions(source, target, reasons, OPTION)
    lines.append(f"{OPTION} {','.join(kinds)}: {len(lines)} participant(s) excluded")
    return lines
