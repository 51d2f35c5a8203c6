"""Read and write a study directory in the export format (``../shared/study-data-format.md``).

``load_study_dir(path)`` validates every file, column and value and returns a ``StudyData``;
anything wrong raises ``StudyDataError`` naming the file, the line (header = line 1), the column,
the value and what was expected. Nothing is silently dropped: previews and bots (a ``kind``
other than ``participant``: test traffic, not people), participants marked ``excluded`` and
those not ``completed`` are removed from every table and each removal is stated in
``StudyData.notes`` (the kinds left out are counted in ``StudyData.left_out``). ``write_study_dir(data, path)`` writes the same format (the simulator uses it).
"""
from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.data import A_LEVELS, GODSPEED_ITEMS, LIKERT_ITEMS, RATINGS, SCALES, V_LEVELS, StudyData

REQUIRED_FILES = ("participants.csv", "ratings.csv", "godspeed.csv")
OPTIONAL_FILES = ("stimuli.csv", "presentations.csv")
MAX_LISTED = 10  # problems listed in one error message; the rest are counted
EXCLUSION_MARK = "(--exclude-"   # in exclusion_reason: written by analysis.exclusion for an analyze option


class StudyDataError(ValueError):
    """The study directory does not follow the export format; the message says where and why."""


@dataclass(frozen=True)
class Col:
    """One column of the format: its kind, allowed levels or range, and whether it may be empty."""

    kind: str                      # "str", "level", "int", "float", "bool", "timestamp"
    levels: tuple[str, ...] = ()
    lo: float | None = None
    hi: float | None = None
    optional: bool = False         # empty cells allowed


_TS = Col("timestamp")
_ALL_ITEMS = tuple(sorted({i for items in GODSPEED_ITEMS.values() for i in items}))

SCHEMA: dict[str, dict[str, Col]] = {
    "participants.csv": {
        "participant": Col("str"),
        "sex": Col("level", ("F", "M", "O", "N", "X")),  # X: before O and N were separate
        "age": Col("int", lo=1, hi=120),
        "robot_experience": Col("int", lo=0, hi=10),
        "started_at": _TS,
        "completed_at": Col("timestamp", optional=True),
        "completed": Col("bool"),
        "protocol_version": Col("str"),
    },
    "ratings.csv": {
        "participant": Col("str"),
        "trial": Col("int", lo=1, hi=18),
        "animation": Col("str"),
        "v_cond": Col("level", V_LEVELS),
        "a_cond": Col("level", A_LEVELS),
        **{r: Col("float", lo=0.0, hi=1.0) for r in RATINGS},
        **{i: Col("int", lo=1, hi=5) for i in LIKERT_ITEMS},
        "plays_rating": Col("int", lo=1),
        "plays_likert": Col("int", lo=0),
        "shown_at": _TS,
        "rated_at": _TS,
        "answered_at": _TS,
        "protocol_version": Col("str"),
    },
    "godspeed.csv": {
        "participant": Col("str"),
        "part": Col("level", ("A", "C")),
        "set": Col("level", ("designed", "generated")),
        "scale": Col("level", SCALES),
        "item": Col("level", _ALL_ITEMS),
        "score": Col("int", lo=1, hi=5),
        "answered_at": _TS,
        "protocol_version": Col("str"),
    },
    "stimuli.csv": {
        "animation": Col("str"),
        "kind": Col("level", ("designed", "generated")),
        "source": Col("str", optional=True),
        "v_cond": Col("level", V_LEVELS, optional=True),
        "a_cond": Col("level", A_LEVELS, optional=True),
        "c": Col("float", lo=0.0, hi=1.0, optional=True),
        "radius": Col("float", lo=0.0, optional=True),
        "axis": Col("level", ("LD1", "LD2", "LD3"), optional=True),
        "longitude": Col("int", lo=0, hi=7, optional=True),
        "n_frames": Col("int", lo=1),
        "fps": Col("int", lo=1),
        "checkpoint": Col("str", optional=True),
        "sha256": Col("str"),
    },
    "presentations.csv": {
        "participant": Col("str"),
        "part": Col("level", ("A", "B", "C", "practice")),
        "set": Col("level", ("designed", "generated"), optional=True),
        "position": Col("int", lo=1),
        "animation": Col("str"),
        "protocol_version": Col("str"),
    },
}
# Extra columns this package reads when present (the format allows added columns).
EXTRA: dict[str, dict[str, Col]] = {
    "participants.csv": {"excluded": Col("bool"), "exclusion_reason": Col("str", optional=True),
                         # the data-quality flags (analysis.flags) and active time, in exports since issue 20
                         "flags": Col("str", optional=True), "active_minutes": Col("float", lo=0.0, optional=True),
                         "kind": Col("level", ("participant", "preview", "bot"))},
}
PEOPLE = "participant"  # the kind that is data; the others are left out (an export without the column: all people)
SIMULATED = Col("bool")  # a `simulated` column may be on every file
KEYS = {  # what identifies a row: a second row with the same key is a duplicate
    "participants.csv": ("participant",),
    "ratings.csv": ("participant", "trial"),
    "godspeed.csv": ("participant", "part", "set", "scale", "item"),
    "stimuli.csv": ("animation",),
    "presentations.csv": ("participant", "part", "set", "position"),
}
_INT_RE = re.compile(r"^[+-]?\d+$")
# Text cells that a spreadsheet would run as a formula are written with a leading "'" (OWASP's
# CSV-injection advice; study.export does the same), as is text that starts with "'".
FORMULA_START = ("=", "+", "-", "@", "\t", "\r", "'")


class _Problems:
    """Collects problems so one error lists them all (up to ``MAX_LISTED``)."""

    def __init__(self) -> None:
        self.items: list[str] = []
        self.unlisted = 0          # problems found but not worded (past MAX_LISTED per check)

    def add(self, message: str) -> None:
        self.items.append(message)

    def each(self, mask: np.ndarray, limit: int = MAX_LISTED) -> np.ndarray:
        """The first ``limit`` row indices where ``mask`` holds; the rest are counted."""
        idx = np.flatnonzero(mask)
        self.unlisted += max(0, len(idx) - limit)
        return idx[:limit]

    def rows(self, fname: str, df: pd.DataFrame, mask: np.ndarray, column: str, what: str) -> None:
        """Report each row of ``df`` where ``mask`` holds: ``what`` describes the expectation."""
        for idx in self.each(mask, MAX_LISTED + 1):
            value = df[column].iloc[idx]
            self.add(f"{fname}, line {idx + 2}, column '{column}': {value!r}; expected {what}")

    def raise_if_any(self, path: Path) -> None:
        if not self.items:
            return
        shown = self.items[:MAX_LISTED]
        more = len(self.items) - len(shown) + self.unlisted
        tail = f"\n  ... and {more} more" if more > 0 else ""
        raise StudyDataError(f"invalid study data in {path}:\n  " + "\n  ".join(shown) + tail)


def _convert(fname: str, df: pd.DataFrame, column: str, col: Col, problems: _Problems) -> pd.Series:
    """Parse one column of strings into its type, reporting every cell that does not fit."""
    raw = df[column].astype(str).str.strip()
    empty = (raw == "").to_numpy()
    if not col.optional and empty.any():
        problems.rows(fname, df, empty, column, "a value (the cell is empty)")
    present = ~empty
    if col.kind in ("str",):
        # The study's export puts a "'" before a text cell that a spreadsheet would run as a formula
        # (and before one starting with "'"): one leading "'" is dropped, giving the text as entered.
        raw = raw.where(~raw.str.startswith("'"), raw.str[1:])
        return raw.where(present, None) if col.optional else raw
    if col.kind == "level":
        bad = present & ~raw.isin(col.levels).to_numpy()
        problems.rows(fname, df, bad, column, "one of " + ", ".join(col.levels))
        return raw.where(present, None) if col.optional else raw
    if col.kind == "bool":
        low = raw.str.lower()
        bad = present & ~low.isin(("true", "false")).to_numpy()
        problems.rows(fname, df, bad, column, "true or false")
        return low == "true"
    if col.kind == "timestamp":
        parsed = pd.to_datetime(raw.where(present, None), utc=True, format="ISO8601", errors="coerce")
        bad = present & parsed.isna().to_numpy()
        problems.rows(fname, df, bad, column, "an ISO 8601 timestamp")
        return parsed
    # numbers
    numbers = pd.to_numeric(raw.where(present, None), errors="coerce")
    bad = present & numbers.isna().to_numpy()
    if col.kind == "int":
        bad |= present & ~raw.str.match(_INT_RE).to_numpy()
        what = "an integer"
    else:
        bad |= present & ~np.isfinite(numbers.to_numpy(dtype=float, na_value=np.nan)) & ~numbers.isna().to_numpy()
        what = "a number"
    problems.rows(fname, df, bad, column, what)
    ok = present & ~bad
    values = numbers.to_numpy(dtype=float, na_value=np.nan)
    out_of_range = np.zeros(len(df), dtype=bool)
    if col.lo is not None:
        out_of_range |= ok & (values < col.lo)
    if col.hi is not None:
        out_of_range |= ok & (values > col.hi)
    if out_of_range.any():
        span = (f"in [{col.lo:g}, {col.hi:g}]" if col.hi is not None else f">= {col.lo:g}")
        problems.rows(fname, df, out_of_range, column, f"{what} {span}")
    if col.kind == "int":
        if bad.any() or (not col.optional and empty.any()):
            return pd.Series(values, index=df.index)  # the file is rejected anyway
        ints = pd.Series(values, index=df.index).astype("Int64")
        return ints if col.optional else ints.astype("int64")
    return pd.Series(values, index=df.index, dtype="float64")


def _read(path: Path, fname: str, problems: _Problems) -> pd.DataFrame | None:
    """Read one CSV as strings and parse its columns; ``None`` when it had problems."""
    try:
        raw = pd.read_csv(path / fname, dtype=str, keep_default_na=False, encoding="utf-8")
    except UnicodeDecodeError as exc:
        problems.add(f"{fname}: not UTF-8 ({exc})")
        return None
    except pd.errors.ParserError as exc:
        problems.add(f"{fname}: not a readable CSV file ({exc})")
        return None
    except pd.errors.EmptyDataError:
        problems.add(f"{fname}: the file is empty (expected a header row)")
        return None
    raw.columns = [c.strip() for c in raw.columns]
    schema = SCHEMA[fname]
    missing = [c for c in schema if c not in raw.columns]
    if missing:
        problems.add(f"{fname}: missing column(s) {', '.join(missing)} "
                     f"(the format requires {', '.join(schema)})")
        return None
    before = len(problems.items)
    out = raw.copy()
    specs = {**schema, **EXTRA.get(fname, {}), "simulated": SIMULATED}
    for column, col in specs.items():
        if column in raw.columns:
            out[column] = _convert(fname, raw, column, col, problems)
    if len(problems.items) > before:
        return None
    key = list(KEYS[fname])
    dup = out.duplicated(key, keep="first").to_numpy()
    for idx in problems.each(dup):
        first = out.index[(out[key] == out[key].iloc[idx]).all(axis=1)][0]
        problems.add(f"{fname}, line {idx + 2}: duplicate row for "
                     + ", ".join(f"{k}={str(out[k].iloc[idx])!r}" for k in key)
                     + f" (first at line {first + 2})")
    return None if dup.any() else out


def _check_godspeed_items(g: pd.DataFrame, problems: _Problems) -> None:
    """Each item must belong to its scale (``artificial_lifelike`` is on both)."""
    ok = np.array([item in GODSPEED_ITEMS[scale] for scale, item in zip(g["scale"], g["item"])],
                  dtype=bool)
    for idx in problems.each(~ok):
        scale = g["scale"].iloc[idx]
        problems.add(f"godspeed.csv, line {idx + 2}, column 'item': {g['item'].iloc[idx]!r} is not "
                     f"an item of {scale}; expected one of {', '.join(GODSPEED_ITEMS[scale])}")


def _check_participants(p: pd.DataFrame, problems: _Problems) -> None:
    """A completed participant has a completion time."""
    bad = (p["completed"] & p["completed_at"].isna()).to_numpy()
    for idx in problems.each(bad):
        problems.add(f"participants.csv, line {idx + 2}, column 'completed_at': empty although "
                     f"completed is true; expected the completion time")


def _check_ids(frames: dict[str, pd.DataFrame], problems: _Problems) -> None:
    """Participants and animations referred to in one file must exist in the file that lists them."""
    known = set(frames["participants.csv"]["participant"])
    for fname in ("ratings.csv", "godspeed.csv", "presentations.csv"):
        if fname not in frames:
            continue
        df = frames[fname]
        bad = ~df["participant"].isin(known).to_numpy()
        for idx in problems.each(bad):
            problems.add(f"{fname}, line {idx + 2}, column 'participant': "
                         f"{df['participant'].iloc[idx]!r} is not in participants.csv")
    stimuli = frames.get("stimuli.csv")
    if stimuli is None:
        return
    by_id = stimuli.set_index("animation")
    for fname in ("ratings.csv", "presentations.csv"):
        if fname not in frames:
            continue
        df = frames[fname]
        bad = ~df["animation"].isin(by_id.index).to_numpy()
        for idx in problems.each(bad):
            problems.add(f"{fname}, line {idx + 2}, column 'animation': "
                         f"{df['animation'].iloc[idx]!r} is not in stimuli.csv")
    r = frames["ratings.csv"]
    known_anim = r["animation"].isin(by_id.index).to_numpy()
    for column in ("v_cond", "a_cond"):
        listed = r["animation"].map(by_id[column])
        bad = known_anim & (listed != r[column]).to_numpy()
        for idx in problems.each(bad):
            problems.add(f"ratings.csv, line {idx + 2}, column '{column}': {r[column].iloc[idx]!r} "
                         f"but stimuli.csv gives {listed.iloc[idx]!r} for {r['animation'].iloc[idx]!r}")


def _single_value(frames: dict[str, pd.DataFrame], column: str, problems: _Problems) -> set:
    values: dict[object, list[str]] = {}
    for fname, df in frames.items():
        if column in df.columns:
            for v in pd.unique(df[column]):
                values.setdefault(v, []).append(fname)
    if len(values) > 1:
        listing = "; ".join(f"{v!r} in {', '.join(f)}" for v, f in values.items())
        problems.add(f"{column}: the files mix {len(values)} values ({listing}); expected one "
                     f"value in every row of every file (never mix protocol versions or "
                     f"simulated with real data)")
    return set(values)


def load_study_dir(path: str | os.PathLike) -> StudyData:
    """Read and validate a study export directory; exclusions are applied and stated in ``notes``.

    Required: ``participants.csv``, ``ratings.csv``, ``godspeed.csv``; ``stimuli.csv`` and
    ``presentations.csv`` are read and cross-checked when present. Raises ``StudyDataError``.
    """
    path = Path(path)
    if not path.is_dir():
        raise StudyDataError(f"{path}: not a directory (expected a study export directory "
                             f"with {', '.join(REQUIRED_FILES)})")
    missing = [f for f in REQUIRED_FILES if not (path / f).is_file()]
    if missing:
        raise StudyDataError(f"{path}: missing file(s) {', '.join(missing)} "
                             f"(the export format requires {', '.join(REQUIRED_FILES)})")
    problems = _Problems()
    frames: dict[str, pd.DataFrame] = {}
    for fname in REQUIRED_FILES + OPTIONAL_FILES:
        if (path / fname).is_file():
            df = _read(path, fname, problems)
            if df is not None:
                frames[fname] = df
    problems.raise_if_any(path)
    _check_participants(frames["participants.csv"], problems)
    _check_godspeed_items(frames["godspeed.csv"], problems)
    _check_ids(frames, problems)
    protocols = _single_value(frames, "protocol_version", problems)
    sim = {f: (d["simulated"] if "simulated" in d.columns
               else pd.Series(False, index=d.index)).to_frame("simulated")
           for f, d in frames.items()}
    simulated = _single_value(sim, "simulated", problems)
    problems.raise_if_any(path)

    notes = []
    if not (path / "stimuli.csv").is_file():
        notes.append("stimuli.csv absent: animation ids and conditions were not cross-checked")
    participants = frames["participants.csv"]
    left_out = _test_participants(participants, notes)
    dropped = [*(pid for pids in left_out.values() for pid in pids), *_exclusions(participants, notes)]
    keep = ~participants["participant"].isin(dropped)
    if not keep.any():
        raise StudyDataError(f"{path}: no participant is left after exclusions "
                             f"({len(participants)} listed, {len(dropped)} excluded"
                             + "".join(f", of them {len(p)} {k}(s)" for k, p in left_out.items() if p) + ")")
    tables = {f: d[~d["participant"].isin(dropped)].reset_index(drop=True)
              if "participant" in d.columns else d for f, d in frames.items()}
    return StudyData(participants=tables["participants.csv"], ratings=tables["ratings.csv"],
                     godspeed=tables["godspeed.csv"], stimuli=tables.get("stimuli.csv"),
                     presentations=tables.get("presentations.csv"),
                     simulated=bool(simulated == {True}), protocol_version=str(next(iter(protocols))),
                     notes=notes, left_out={k: len(p) for k, p in left_out.items()})


def _test_participants(participants: pd.DataFrame, notes: list[str]) -> dict[str, list[str]]:
    """The previews and bots (``kind`` column), by kind, each left out with a line in ``notes``."""
    out: dict[str, list[str]] = {"bot": [], "preview": []}
    if "kind" not in participants.columns:
        return out
    for pid, kind in zip(participants["participant"], participants["kind"]):
        if kind != PEOPLE:
            out[kind].append(pid)
            notes.append(f"left out {pid}: a {kind}, not a person (kind = {kind})")
    return out


def _exclusions(participants: pd.DataFrame, notes: list[str]) -> list[str]:
    """People removed before analysis, each with the reason written to ``notes``."""
    if "kind" in participants.columns:
        participants = participants[participants["kind"] == PEOPLE]
    dropped: list[str] = []
    if "excluded" in participants.columns:
        reasons = participants.get("exclusion_reason", pd.Series(None, index=participants.index))
        for pid, reason in zip(participants.loc[participants["excluded"], "participant"],
                               reasons[participants["excluded"]]):
            dropped.append(pid)
            why = f": {reason}" if isinstance(reason, str) and reason else ""
            if isinstance(reason, str) and EXCLUSION_MARK in reason:   # an analyze option excluded them
                notes.append(f"excluded {pid}: {reason}")
            else:
                notes.append(f"excluded {pid}: marked excluded by the experimenter{why}")
    for pid in participants.loc[~participants["completed"], "participant"]:
        if pid not in dropped:
            dropped.append(pid)
            notes.append(f"excluded {pid}: did not complete the study (completed = false)")
    return dropped


def _format_cell(value: object) -> str:
    if value is None or (not isinstance(value, (str, list)) and pd.isna(value)):
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, pd.Timestamp):
        return value.tz_convert("UTC").strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, str) and value.startswith(FORMULA_START):
        return "'" + value  # as the study's export writes it: safe in a spreadsheet, undone by _convert
    return str(value)


def write_study_dir(data: StudyData, path: str | os.PathLike) -> Path:
    """Write ``data`` as an export directory; each file appears whole or not at all."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    tables = {"participants.csv": data.participants, "ratings.csv": data.ratings,
              "godspeed.csv": data.godspeed, "stimuli.csv": data.stimuli,
              "presentations.csv": data.presentations}
    for fname, df in tables.items():
        if df is None:
            continue
        order = [c for c in SCHEMA[fname] if c in df.columns] + \
                [c for c in df.columns if c not in SCHEMA[fname]]
        text = df[order].map(_format_cell)
        fd, tmp = tempfile.mkstemp(dir=path, prefix=f".{fname}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            text.to_csv(fh, index=False, lineterminator="\n")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path / fname)
    return path
