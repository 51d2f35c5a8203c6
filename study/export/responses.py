"""The study's responses as the CSV files of ``../shared/study-data-format.md``.

``export_responses(study, out_dir)`` writes participants.csv, ratings.csv, godspeed.csv,
stimuli.csv and presentations.csv exactly as the format describes (with the columns it allows
adding: ``excluded``, ``exclusion_reason``, ``abandoned``, ``study`` and ``language`` in
participants.csv, the sliders' first-touch columns in ratings.csv, ``library`` and ``steps`` in
stimuli.csv: the study's library version and its sampling), plays.csv, every play of every
animation, practice.csv, the practice trials' answers in ratings.csv's columns (outside the
format; the analysis does not read it), wording.csv, every protocol string as the study's
participants read it (its translation, or the study's override), and attention.csv, every
attention check answered (never in ratings.csv: they are not ratings). ``external_ids.csv`` (the
recruiting platform's ids: personal data) only on request; flags.csv, the data-quality flags per
participant and per trial (``study.experimenter.quality``), which participants.csv lists as
``flags`` beside each participant's ``active_minutes`` (``study.experimenter.active_time``). Participants
who never pressed Start are left out; ratings.csv holds the Part B trials answered to the end.
People only by default: previews and bots (``Participant.kind``, the ``kind`` column of
participants.csv) only when ``include`` names them (``export_responses --include bots,preview``,
the zip's ``?include=bots,preview``; ``parse_include``).
Everything is read first and each file is written beside its name and renamed, so a failed
export leaves no half-written file.
"""
from __future__ import annotations

import csv
import io
import json
import os
from datetime import datetime, timezone
from pathlib import Path

from django.db import transaction
from django.utils import translation

from study import protocol
from study.experimenter import active_time, quality
from study.models import GodspeedAnswer, Participant, Play, Presentation, Stimulus, Study, Trial
from study.wording import texts as wording

FILES = ("participants.csv", "ratings.csv", "godspeed.csv", "stimuli.csv", "presentations.csv", "plays.csv",
         "practice.csv", "wording.csv", "attention.csv", "flags.csv")
# participants.csv's flags cell: the participant's flag codes, in this separator.
FLAG_SEPARATOR = ";"
# Personal data (the recruiting platform's ids): written only when asked for (``with_external_ids``).
EXTERNAL_IDS = "external_ids.csv"
SLIDER_EXTRA = [f"{name}_{suffix}" for name, _, _ in protocol.SLIDERS for suffix in ("touch_ms", "first")]
HEADERS: dict[str, list[str]] = {
    "participants.csv": ["participant", "sex", "age", "robot_experience", "started_at", "completed_at", "completed",
                         "excluded", "exclusion_reason", "abandoned", "study", "language", "active_minutes", "flags",
                         "kind", "protocol_version"],
    "ratings.csv": ["participant", "trial", "animation", "v_cond", "a_cond", "valence", "arousal", "dominance",
                    "attention", "emotion", "plays_rating", "plays_likert", "shown_at", "rated_at", "answered_at",
                    *SLIDER_EXTRA, "protocol_version"],
    "godspeed.csv": ["participant", "part", "set", "scale", "item", "score", "answered_at", "protocol_version"],
    "stimuli.csv": ["animation", "kind", "source", "v_cond", "a_cond", "c", "radius", "axis", "longitude",
                    "n_frames", "fps", "checkpoint", "sha256", "library", "steps", "repairs", "protocol_version"],
    "presentations.csv": ["participant", "part", "set", "position", "animation", "protocol_version"],
    "wording.csv": ["key", "language", "text", "english", "overridden", "protocol_version"],
    "plays.csv": ["participant", "part", "set", "position", "trial", "phase", "index", "animation", "robot",
                  "started_at", "ended_at", "completed", "reason", "tab_hidden", "protocol_version"],
    "attention.csv": ["participant", "check", "after_trial", "animation", "valence", "arousal", "dominance", "passed",
                      "plays_rating", "shown_at", "rated_at", "protocol_version"],
    "flags.csv": ["participant", "flag", "scope", "part", "set", "trial", "count", "detail", "protocol_version"],
}
# Written only on request (personal data), so not among the default files above.
PERSONAL_HEADERS: dict[str, list[str]] = {
    EXTERNAL_IDS: ["participant", "parameter", "external_id", "other_parameters", "arrived_at", "status", "abandoned",
                   "completed_at", "completion_code", "protocol_version"],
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


def stimulus_repairs(study: Study) -> dict[str, list[dict]]:
    """The glitch repairs (generator.repair) of the study's designed stimuli, by id: what the
    frames it showed differ by from the dataset's recording (empty lists are left out)."""
    rows = Stimulus.of_library(study.library).filter(kind=Stimulus.Kind.DESIGNED).values_list("animation", "animation_json")
    out = {}
    for animation, text in rows:
        repairs = (json.loads(text).get("meta") or {}).get("repairs") or []
        if repairs:
            out[animation] = repairs
    return out


def describe_repairs(repairs: list[dict]) -> str:
    """E.g. "frame 10 (LElbowYaw 10.96 rad/s, 149% of its URDF maximum)"; empty for none."""
    return "; ".join(f"frame {r['frame']} ({r['joint']} {r['speed']:.2f} rad/s, {r['fraction']:.0%} of its URDF maximum)"
                     for r in repairs)


# What ``--include`` may name: the kinds of test participant, in the singular or the plural.
INCLUDE_NAMES = {"bot": Participant.Kind.BOT, "bots": Participant.Kind.BOT,
                 "preview": Participant.Kind.PREVIEW, "previews": Participant.Kind.PREVIEW}


def parse_include(text: str | None) -> frozenset[str]:
    """The participant kinds an ``include`` list such as "bots,preview" adds to the people
    (empty or None: none). ValueError names a word that is not a kind."""
    kinds = set()
    for word in (w.strip().lower() for w in (text or "").split(",")):
        if not word:
            continue
        if word not in INCLUDE_NAMES:
            raise ValueError(f"--include: {word!r} is not a kind to include; expected bots and/or preview, "
                             f"e.g. --include bots,preview (participants are always included)")
        kinds.add(INCLUDE_NAMES[word])
    return frozenset(kinds)


def exported_participants(study: Study, include: frozenset[str] = frozenset()):
    """The study's participants the export holds: those who pressed Start, people only, plus the
    test kinds in ``include`` (``Participant.Kind`` values)."""
    kinds = {Participant.Kind.PARTICIPANT, *include}
    return study.participants.started().filter(kind__in=kinds).order_by("started_at", "id")


def tables(study: Study, with_external_ids: bool = False, include: frozenset[str] = frozenset()) -> dict[str, list[list]]:
    """The rows of every file (header excluded), read in one transaction; ``external_ids.csv``
    only ``with_external_ids``; previews and bots only as ``include`` names them. Reads only:
    participants gone too long are marked abandoned by arrivals and by ``manage.py free_abandoned``
    (study.online.recruitment), never by an export."""
    version = study.protocol_version
    with transaction.atomic():
        started = exported_participants(study, include)
        participants = list(started)
        codes = {p.pk: p.code for p in participants}
        flags = quality.flags_by_participant(started)
        active = active_time.active_by_participant(started)
        out: dict[str, list[list]] = {name: [] for name in FILES}
        for p in participants:
            out["participants.csv"].append([
                p.code, p.sex, p.age, p.robot_experience, p.started_at, p.completed_at,
                p.status == Participant.Status.COMPLETED, p.excluded, p.exclusion_reason, p.abandoned_at is not None,
                study.name, p.language or study.language, active_time.minutes(active[p.pk]),
                FLAG_SEPARATOR.join(f.code for f in flags[p.pk]), p.kind, version])
        out["flags.csv"] = flag_rows(flags, codes, version)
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
        repairs = stimulus_repairs(study)
        for s in Stimulus.of_library(library).defer("animation_json").order_by("kind", "animation"):
            generated = s.kind == Stimulus.Kind.GENERATED
            out["stimuli.csv"].append([
                s.animation, s.kind, s.source, s.v_cond, s.a_cond, s.c, s.radius, s.axis, s.longitude,
                s.n_frames, _fps(s.fps), s.checkpoint, s.sha256, library.label if generated else "",
                library.steps if generated else "", describe_repairs(repairs.get(s.animation, [])), version])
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
        out["attention.csv"] = attention_rows(study, codes, version)
        if with_external_ids:
            out[EXTERNAL_IDS] = external_id_rows(study, version)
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


def flag_rows(flags: dict, codes: dict[int, str], version: str) -> list[list]:
    """The quality flags (``study.experimenter.quality``): per flag of a participant, one row of
    scope ``participant`` (its count and detail), then one of scope ``trial`` per trial,
    questionnaire or attention check it concerns (part, set, position)."""
    rows = []
    for pid, code in codes.items():
        for f in flags[pid]:
            rows.append([code, f.code, "participant", "", "", "", f.count, f.detail, version])
            rows += [[code, f.code, "trial", part, set_, position, "", "", version] for part, set_, position in f.trials]
    return rows


def attention_rows(study: Study, codes: dict[int, str], version: str) -> list[list]:
    """One row per attention check answered (``study.protocol.attention_passed``)."""
    rows = []
    checks = (Trial.objects.filter(participant__in=codes, part="attention", rated_at__isnull=False)
              .select_related("stimulus", "participant").order_by("participant__started_at", "participant_id", "position"))
    for t in checks:
        placed = t.participant.plan.get("attention", [])
        after = placed[t.position - 1]["after"] if t.position <= len(placed) else None
        values = [t.valence, t.arousal, t.dominance]
        rows.append([codes[t.participant_id], t.position, after, t.stimulus.animation, *values,
                     protocol.attention_passed(values), t.plays_rating, t.shown_at, t.rated_at, version])
    return rows


def external_id_rows(study: Study, version: str) -> list[list]:
    """Every open-link arrival's platform id, for payment reconciliation (personal data). Only
    people arrive through the open link: previews and bots have no platform id."""
    from study.models import ExternalId

    rows = []
    for e in ExternalId.objects.filter(study=study).select_related("participant").order_by("arrived_at", "id"):
        p = e.participant
        code, _ = study.completion_target(p)
        rows.append([p.code, e.parameter, e.external_id, json.dumps(e.parameters, sort_keys=True) if e.parameters else "",
                     e.arrived_at, p.status, p.abandoned_at is not None, p.completed_at,
                     code if p.status == Participant.Status.COMPLETED else "", version])
    return rows


def render_csv(header: list[str], rows: list[list]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([cell(v) for v in row] for row in rows)
    return buffer.getvalue()


def export_responses(study: Study, out_dir: str | Path, with_external_ids: bool = False,
                     include: frozenset[str] = frozenset()) -> dict[str, Path]:
    """Write the study's CSVs to ``out_dir`` (created if needed); returns file name -> path.
    ``with_external_ids`` adds ``external_ids.csv`` (personal data: never by default);
    ``include`` adds the previews and/or bots (``Participant.Kind`` values; see ``parse_include``)."""
    out_dir = Path(out_dir)
    headers = {**HEADERS, **PERSONAL_HEADERS}
    texts = {name: render_csv(headers[name], rows) for name, rows in tables(study, with_external_ids, include).items()}
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    for name, text in texts.items():
        path = out_dir / name
        tmp = out_dir / f".{name}.part"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
        written[name] = path
    return written
