"""Excluding participants by a rule before the analysis, stated in the report.

``copy_with_exclusions`` copies an export directory and marks the given participants excluded
in the copy's ``participants.csv`` (``excluded`` true, the reason appended to
``exclusion_reason``), so the loader (``analysis.io.load_study_dir``) drops them and states each
in the report's notes. Only those two cells change; every other byte is copied as it is. The
rules: a failed attention check (``analysis.attention``), a data-quality flag (``analysis.flags``).
"""
from __future__ import annotations

import csv
import shutil
from pathlib import Path


def read_participants(source: str | Path) -> tuple[list[str], list[dict]]:
    """(header, rows) of ``source``/participants.csv."""
    with (Path(source) / "participants.csv").open(newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        return list(reader.fieldnames or []), list(reader)


def copy_with_exclusions(source: str | Path, target: str | Path, reasons: dict[str, str], option: str) -> list[str]:
    """Copy ``source`` to ``target`` with each participant of ``reasons`` (code -> why) marked
    excluded; returns one line per participant excluded, naming ``option``, in the file's order."""
    source, target = Path(source), Path(target)
    header, rows = read_participants(source)
    shutil.copytree(source, target, dirs_exist_ok=True)
    for column in ("excluded", "exclusion_reason"):
        if column not in header:
            header.insert(header.index("protocol_version") if "protocol_version" in header else len(header), column)
    lines = []
    for row in rows:
        row["excluded"] = row.get("excluded") or "false"
        row["exclusion_reason"] = row.get("exclusion_reason") or ""
        why = reasons.get(row["participant"])
        if why:
            why = f"{why} ({option})"  # the option's name marks it: the report says who excluded them (analysis.io)
            row["excluded"] = "true"
            row["exclusion_reason"] = f"{row['exclusion_reason']}; {why}" if row["exclusion_reason"] else why
            lines.append(f"excluded {row['participant']}: {why}")
    with (target / "participants.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=header, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return lines
