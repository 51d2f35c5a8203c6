"""The study's responses as the CSV files of ``../shared/study-data-format.md``.

``export_responses(study, out_dir)`` writes participants.csv, ratings.csv, godspeed.csv,
stimuli.csv and presentations.csv exactly as the format describes (with the columns it allows
adding: ``excluded``, ``exclusion_reason``, ``study`` and ``language`` in participants.csv, the
sliders' first-touch columns in ratings.csv, ``library`` and ``steps`` in stimuli.csv: the study's
library version and its sampling), plays.csv, every play of every animation, practice.csv, the
practice trials' answers in ratings.csv's columns (outside the format; the analysis does not
read it), and wording.csv, every protocol string as the study's participants read it (its
translation, or the study's override). Participants
who never pressed Start are left out; ratings.csv holds the Part B trials answered to the end.
Everything is read first and each file is written beside its name and renamed, so a failed
export leaves no half-written file.
"""
from __future__ import annotations

import csv
import io
import os
from datetime import datetime, timezone
from pathlib import Path

from django.db import transaction
from django.utils import translation

from study import protocol, wording
from study.models import GodspeedAnswer, Participant, Play, Presentation, Stimulus, Study, Trial

FILES = ("participants.csv", "ratings.csv", "godspeed.csv", "stimuli.csv", "presentations.csv", "plays.csv",
         "practice.csv", "wording.csv")
SLIDER_EXTRA = [f"{name}_{suffix}" for name, _, _ in protocol.SLIDERS for suffix in ("touch_ms", "first")]
HEADERS: dict[str, list[str]] = {
    "participants.csv": ["participant", "sex", "age", "robot_experience", "started_at", "completed_at", "completed",
                         "excluded", "exclusion_reason", "study", "language", "protocol_version"],
    "ratings.csv": ["participant", "trial", "animation", "v_cond", "a_cond", "valence", "arousal", "dominance",
                    "attention", "emotion", "plays_rating", "plays_likert", "shown_at", "rated_at", "answered_at",
                    *SLIDER_EXTRA, "protocol_version"],
    "godspeed.csv": ["participant", "part", "set", "scale", "item", "score", "answered_at", "protocol_version"],
    "stimuli.csv": ["animation", "kind", "source", "v_cond", "a_cond", "c", "radius", "axis", "longitude",
                    "n_frames", "fps", "checkpoint", "sha256", "library", "steps", "protocol_version"],
    "presentations.csv": ["participant", "part", "set", "position", "animation", "protocol_version"],
    "wording.csv": ["key", "language", "text", "english", "overridden", "protocol_version"],
    "plays.csv": ["participant", "part", "set", "position", "trial", "phase", "index", "animation", "robot",
                  "started_at", "ended_at", "completed", "reason", "tab_hidden", "protocol_version"],
}
# The practice trials' answers, in ratings.csv's columns (not part of the data format: the
# analysis does not read them).
HEADERS["practice.csv"] = list(HEADERS["ratings.csv"])


# A text cell starting with one of these is read as a formula by spreadsheets (CSV injection,
# OWASP): such cells get a leading "'". A cell that starts with "'" gets one more, so the rule can be
# undone exactly: analysis.io drops one leading "'" of every text column it reads.
FORMULA_START = ("=", "+", "-", "@", "\t", "\r", "'")


def neutralise(text: str) -> str:
    """``text`` safe to open in a spreadsheet: a leading "'" before = + - @ tab CR (and ')."""
    return "'" + text if text.startswith(FORMULA_START) else text


def cell(value) -> str:
    """A value as the format writes it: ISO 8601 UTC, true/false, empty for None; text neutralised
    against formula injection (free text from participants and experimenters lands here)."""
    if isinstance(value, str):
        return neutralise(value)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, datetime):
        return value.astimezone(timezone.utc).isoformat(timespec="microseconds").replace("+00:00", "Z")
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _fps(value: float) -> int | float:
    return int(value) if float(value).is_integer() else value


def tables(study: Study) -> dict[str, list[list]]:
    """The rows of every file (header excluded), read in one transaction."""
    version = study.protocol_version
    with transaction.atomic():
        participants = list(study.participants.exclude(status=Participant.Status.NEW).order_by("started_at", "id"))
        codes = {p.pk: p.code for p in participants}
        out: dict[str, list[list]] = {name: [] for name in FILES}
        for p in participants:
            out["participants.csv"].append([
                p.code, p.sex, p.age, p.robot_experience, p.started_at, p.completed_at,
                p.status == Participant.Status.COMPLETED, p.excluded, p.exclusion_reason, study.name,
                p.language or study.language, version])
        trials = (Trial.objects.filter(participant__in=codes, part__in=("B", "practice"), answered_at__isnull=False)
                  .select_related("stimulus").order_by("participant__started_at", "participant_id", "position"))
        for t in trials:
            s = t.stimulus
            out["ratings.csv" if t.part == "B" else "practice.csv"].append([
                codes[t.participant_id], t.position, s.animation, s.v_cond, s.a_cond, t.valence, t.arousal,
                t.dominance, t.attention, t.emotion, t.plays_rating, t.plays_likert, t.shown_at, t.rated_at,
                t.answered_at, *[getattr(t, c) for c in SLIDER_EXTRA], version])
        answers = (GodspeedAnswer.objects.filter(trial__participant__in=codes).select_related("trial")
                   .order_by("trial__participant__started_at", "trial__participant_id", "trial_id", "id"))
        for a in answers:
            out["godspeed.csv"].append([codes[a.trial.participant_id], a.trial.part, a.trial.set, a.scale, a.item,
                                        a.score, a.answered_at, version])
        # The stimuli the study's participants could be shown: the designed ones and its library version's.
        library = study.library
        for s in Stimulus.of_library(library).defer("animation_json").order_by("kind", "animation"):
            generated = s.library_id is not None
            out["stimuli.csv"].append([
                s.animation, s.kind, s.source, s.v_cond, s.a_cond, s.c, s.radius, s.axis, s.longitude,
                s.n_frames, _fps(s.fps), s.checkpoint, s.sha256, library.label if generated else "",
                library.steps if generated else "", version])
        presentations = (Presentation.objects.filter(participant__in=codes).select_related("stimulus")
                         .order_by("participant__started_at", "participant_id", "id"))
        for pr in presentations:
            out["presentations.csv"].append([codes[pr.participant_id], pr.part, pr.set, pr.position,
                                             pr.stimulus.animation, version])
        plays = (Play.objects.filter(participant__in=codes).select_related("trial", "stimulus")
                 .order_by("participant__started_at", "participant_id", "started_at", "id"))
        for pl in plays:
            t = pl.trial
            out["plays.csv"].append([codes[pl.participant_id], t.part, t.set, t.position, t.position, pl.phase,
                                     pl.index, pl.stimulus.animation, pl.robot, pl.started_at, pl.ended_at,
                                     pl.completed, pl.reason, pl.tab_hidden, version])
    out["wording.csv"] = [[*row, version] for row in wording_rows(study, {p.language for p in participants})]
    return out


def wording_rows(study: Study, languages: set[str]) -> list[list]:
    """(key, language, text, english, overridden) of every protocol string, in each language the
    study's participants read (the study's own when none has started): the text they read and the
    protocol's English it stands for."""
    languages = sorted((languages - {""}) or {study.language})
    english = wording.Wording()
    with translation.override("en"):
        english_text = {key: english[key] for key in english.keys()}
    rows = []
    for language in languages:
        with translation.override(language):
            words = wording.for_study(study)
            for key in words.keys():
                rows.append([key, language, words[key], english_text[key], words.is_overridden(key)])
    return rows


def render_csv(header: list[str], rows: list[list]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([cell(v) for v in row] for row in rows)
    return buffer.getvalue()


def export_responses(study: Study, out_dir: str | Path) -> dict[str, Path]:
    """Write the study's CSVs to ``out_dir`` (created if needed); returns file name -> path."""
    out_dir = Path(out_dir)
    texts = {name: render_csv(HEADERS[name], rows) for name, rows in tables(study).items()}
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    for name, text in texts.items():
        path = out_dir / name
        tmp = out_dir / f".{name}.part"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
        written[name] = path
    return written
