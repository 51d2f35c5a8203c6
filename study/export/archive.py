"""The experimenter's export: one zip with everything needed to analyse and to audit a study.

- the CSVs of ``../shared/study-data-format.md``, written by ``study.export.export_responses``,
  with ``plays.csv`` (every play) and ``practice.csv`` (the practice trials' answers, in the
  columns of ``ratings.csv``; documented in the codebook, not read by the analysis)
  (the same files ``python manage.py export_responses`` writes; exclusions are in
  ``participants.csv``: ``excluded`` and ``exclusion_reason``);
- ``codebook.csv`` and ``codebook.md``: every column of every CSV (type, coding, meaning) and the
  wording and coding of every questionnaire item, slider and Likert item, from ``study.protocol``
  (in English, with the wording the participants read where it differs: the study's language or
  its own override; ``wording.csv`` has every string);
- ``protocol.json``: the protocol version, the study's counts, seed, robot, library version,
  consent text, language and wording overrides;
- ``plans.json``: each participant's randomisation plan as stored (drawn from the study seed and
  the participant code, so it can be rebuilt and checked).

People only (``kind`` = participant in participants.csv): previews and bots are in it only when
asked for, ``/experimenter/<study>/export.zip?include=bots,preview`` (the dashboard's "with bots
and previews" link), as ``export_responses --include bots,preview``.
"""
from __future__ import annotations

import csv
import io
import json
import tempfile
import zipfile
from pathlib import Path

from django.utils import translation
from django.utils.text import format_lazy

from generator.repair import RULE as REPAIR_RULE
from study import protocol
from study.experimenter import active_time, quality
from study.models import Study
from study.wording import texts as wording

# Column meanings: (type, coding, meaning), per file. ``codebook_rows`` refuses to write a
# codebook for a CSV column missing here, so the codebook can never fall behind the export.
_P = "the participant's code (random, never a name or an e-mail)"
_TS = "timestamp (ISO 8601, UTC)"
# What a slider's first value means (docs/sliders.md): the thumb is hidden until the first touch,
# as in the Affective Slider (Betella & Verschure 2016), so the first value is a choice, not an anchor.
FIRST_VALUE = ("the {} slider's value at its first touch: where the participant's first click (or first key) put it, "
               "with the thumb hidden until then, so no starting position anchors it; equal to the final value when the "
               "participant clicked once, as the page instructs (\"Click on each line where it fits\"): that is the intended "
               "way to answer, not a data-quality sign")
COLUMNS: dict[str, dict[str, tuple[str, str, str]]] = {
    "participants.csv": {
        "participant": ("string", "", _P),
        "sex": ("string", "F = female, M = male, O = other, N = prefer not to say; X = other or prefer not to say (studies before O and N were separate)", "self-reported sex"),
        "age": ("integer", "years", "self-reported age"),
        "robot_experience": ("integer", "0 = no experience ... 10 = extremely familiar",
                             "self-rated familiarity with the robot's animation capabilities"),
        "started_at": ("timestamp", _TS, "when the participant pressed Start"),
        "completed_at": ("timestamp", _TS + "; empty when not completed", "when the participant finished Part C"),
        "completed": ("boolean", "true/false", "reached the end of Part C"),
        "excluded": ("boolean", "true/false", "excluded from the analysis by the experimenter"),
        "exclusion_reason": ("string", "", "the experimenter's reason for the exclusion (empty when included)"),
        "abandoned": ("boolean", "true/false", "open link: left unfinished for longer than the study allows "
                      "(abandon_after_minutes); their slot was given to another arrival"),
        "study": ("string", "", "the study's name"),
        "language": ("string", "en = English, de = German (settings.LANGUAGES)",
                     "the language of the participant's pages (the study's when they started); wording.csv has what they read"),
        "active_minutes": ("float", "minutes, one decimal; empty before Start",
                           "active time on task: the gaps between the moments the steps store (start, consent, trials "
                           "shown, plays, ratings, answers, end) summed, each gap longer than "
                           f"{active_time.IDLE_GAP_S / 60:g} minutes left out as idle (not the time since Start)"),
        "flags": ("string", "flag codes separated by ';', empty = none: " + ", ".join(quality.CODES),
                  "the participant's data-quality flags (flags.csv has each with its trials; the codes are described there)"),
        "kind": ("string", "participant = a person; preview = the experimenter trying the study; bot = run_bots",
                 "who took the link: only participant rows are data. Previews and bots are exported only when asked for "
                 "(export_responses --include bots,preview; the zip's ?include=bots,preview); the analysis leaves them out"),
        "protocol_version": ("string", "", "version of the protocol (study/protocol.py) the answers were collected under"),
    },
    "wording.csv": {
        "key": ("string", "study.protocol.wording_defaults", "which protocol string (e.g. godspeed.animacy.dead_alive.left)"),
        "language": ("string", "en, de", "a language the study's participants read"),
        "text": ("string", "", "the string as those participants read it: the shipped translation, or the study's own wording"),
        "english": ("string", "", "the protocol's English wording it stands for"),
        "overridden": ("boolean", "true/false", "the study's own wording (an override on the experimenter pages, or its own consent text)"),
        "protocol_version": ("string", "", "protocol version"),
    },
    "ratings.csv": {
        "participant": ("string", "", _P),
        "trial": ("integer", "1-18", "position in the participant's Part B order (practice trials excluded)"),
        "animation": ("string", "", "stimulus id, as in stimuli.csv"),
        "v_cond": ("string", "negative (c = 0), neutral (c = 0.5), positive (c = 1)", "valence conditioning of the generator"),
        "a_cond": ("string", "low (radius 3), medium (radius 4), high (radius 5)", "arousal conditioning (latent sampling radius)"),
        "valence": ("float", "0 = Displeased ... 1 = Pleased, 100 steps", "valence slider rating"),
        "arousal": ("float", "0 = Inactive ... 1 = Active, 100 steps", "arousal slider rating"),
        "dominance": ("float", "0 = Submissive ... 1 = Dominant, 100 steps", "dominance slider rating"),
        "attention": ("integer", "1 = strongly disagree ... 5 = strongly agree", format_lazy("Likert item: {}", dict(protocol.LIKERT_ITEMS)["attention"])),
        "emotion": ("integer", "1 = strongly disagree ... 5 = strongly agree", format_lazy("Likert item: {}", dict(protocol.LIKERT_ITEMS)["emotion"])),
        "plays_rating": ("integer", ">= 1", "times the animation was played before the sliders were submitted"),
        "plays_likert": ("integer", ">= 0", "further plays on the Likert view"),
        "shown_at": ("timestamp", _TS, "trial shown"),
        "rated_at": ("timestamp", _TS, "sliders submitted"),
        "answered_at": ("timestamp", _TS, "Likert items submitted"),
        "valence_touch_ms": ("integer", "milliseconds", "time from the slider view being shown to the first touch of the valence slider: "
                             "the first press of a pointer on its line or of a key that moves it (focus and Tab never count)"),
        "arousal_touch_ms": ("integer", "milliseconds", "time from the slider view being shown to the first touch of the arousal slider: "
                             "the first press of a pointer on its line or of a key that moves it (focus and Tab never count)"),
        "dominance_touch_ms": ("integer", "milliseconds", "time from the slider view being shown to the first touch of the dominance slider: "
                             "the first press of a pointer on its line or of a key that moves it (focus and Tab never count)"),
        "valence_first": ("float", "[0, 1]", FIRST_VALUE.format("valence")),
        "arousal_first": ("float", "[0, 1]", FIRST_VALUE.format("arousal")),
        "dominance_first": ("float", "[0, 1]", FIRST_VALUE.format("dominance")),
        "protocol_version": ("string", "", "protocol version"),
    },
    "godspeed.csv": {
        "participant": ("string", "", _P),
        "part": ("string", "A = pretest, C = posttest", "which Godspeed part"),
        "set": ("string", "designed or generated", "which set of animations the questionnaire is about"),
        "scale": ("string", "anthropomorphism or animacy", "Godspeed scale"),
        "item": ("string", "see the item rows below", "Godspeed item code"),
        "score": ("integer", "1 = the left word ... 5 = the right word", "the answer"),
        "answered_at": ("timestamp", _TS, "questionnaire submitted"),
        "protocol_version": ("string", "", "protocol version"),
    },
    "stimuli.csv": {
        "animation": ("string", "", "stimulus id"),
        "kind": ("string", "designed or generated", "hand-designed (REBL-Pepper) or generated by the CVAE"),
        "source": ("string", "", "designed: the dataset's animation id; generated: empty"),
        "v_cond": ("string", "negative, neutral, positive", "generated only: valence conditioning"),
        "a_cond": ("string", "low, medium, high", "generated only: arousal conditioning"),
        "c": ("float", "0, 0.5, 1", "generated only: valence label fed to the decoder"),
        "radius": ("float", "3, 4, 5", "generated only: latent sampling radius"),
        "axis": ("string", "LD1, LD2, LD3", "generated only: latent axis the torus turns around"),
        "longitude": ("integer", "0-7", "generated only: longitude of the torus"),
        "n_frames": ("integer", "", "number of frames"),
        "fps": ("integer", "frames per second", "frame rate"),
        "checkpoint": ("string", "hex", "generated only: SHA-256 of the generator checkpoint"),
        "sha256": ("string", "hex", "SHA-256 of the animation's frames as played"),
        "library": ("string", "", "generated only: the study's library version (checkpoint, sampling, import date)"),
        "steps": ("string", "radius or constant", "generated only: interpolation steps per segment: by radius "
                  "(15/20/25 for radius 3/4/5, the paper's) or the same at every radius"),
        "repairs": ("string", "frame N (joint speed, share of its URDF maximum); ...",
                    "designed only: recording glitches repaired in the frames shown (empty: as recorded). "
                    f"Rule: {REPAIR_RULE}. Every repair is listed in the codebook's section on them"),
        "protocol_version": ("string", "", "protocol version"),
    },
    "presentations.csv": {
        "participant": ("string", "", _P),
        "part": ("string", "A, practice, B, C", "part of the protocol"),
        "set": ("string", "designed, generated or empty", "set within a Godspeed part"),
        "position": ("integer", "1-based", "order within the part (and set)"),
        "animation": ("string", "", "stimulus id, as in stimuli.csv"),
        "protocol_version": ("string", "", "protocol version"),
    },
    "plays.csv": {
        "participant": ("string", "", _P),
        "part": ("string", "A, practice, B, C", "part of the trial"),
        "set": ("string", "designed, generated or empty", "set within a Godspeed part"),
        "position": ("integer", "1-based", "the trial's position within its part"),
        "trial": ("integer", "1-based", "the trial's position within its part"),
        "phase": ("string", "watch, rating, likert", "which view asked for the play"),
        "index": ("integer", "0-based", "position in a Godspeed trial's sequence of animations"),
        "animation": ("string", "", "stimulus id"),
        "robot": ("string", "virtual or tcp://HOST:PORT", "where the animation played"),
        "started_at": ("timestamp", _TS, "play started"),
        "ended_at": ("timestamp", _TS + "; empty while playing", "play ended"),
        "completed": ("boolean", "true/false", "the play ran to its end"),
        "reason": ("string", "", "why the play did not complete"),
        "tab_hidden": ("boolean", "true/false", "the participant's browser tab was hidden during the play"),
        "protocol_version": ("string", "", "protocol version"),
    },
    "attention.csv": {
        "participant": ("string", "", _P),
        "check": ("integer", "1-based", "the attention check's number, in the order shown"),
        "after_trial": ("integer", "1-18", "the Part B trial it followed (placed by the plan's seed)"),
        "animation": ("string", "", "stimulus id of the animation played (one of the participant's Part B animations)"),
        "valence": ("float", "[0, 1]", "valence slider (instructed: fully right, 1)"),
        "arousal": ("float", "[0, 1]", "arousal slider (instructed: fully right, 1)"),
        "dominance": ("float", "[0, 1]", "dominance slider (instructed: fully right, 1)"),
        "passed": ("boolean", "true/false", f"every slider at least {protocol.ATTENTION_PASS_MIN} "
                   f"(instruction: \"{protocol.ATTENTION_INSTRUCTION}\"); not a rating: never in ratings.csv"),
        "plays_rating": ("integer", ">= 1", "times the animation was played before the sliders were submitted"),
        "shown_at": ("timestamp", _TS, "check shown"),
        "rated_at": ("timestamp", _TS, "sliders submitted"),
        "protocol_version": ("string", "", "protocol version"),
    },
    "flags.csv": {
        "participant": ("string", "", _P),
        "flag": ("string", "; ".join(f"{code} = {meaning}" for code, meaning in quality.CODES.items()),
                 "which data-quality flag (computed from the stored data; a sign for the experimenter to judge, "
                 "not an exclusion)"),
        "scope": ("string", "participant or trial",
                  "participant: the flag as raised on the participant (count, detail); trial: one trial, questionnaire "
                  "or attention check it concerns"),
        "part": ("string", "A, C (Godspeed questionnaires), B, attention; empty on participant rows",
                 "the part of the trial concerned"),
        "set": ("string", "designed, generated or empty", "the Godspeed set of a questionnaire concerned"),
        "trial": ("integer", "1-based; empty on participant rows",
                  "the trial's position in its part (as ratings.csv's trial, attention.csv's check, godspeed's series)"),
        "count": ("integer", ">= 1; empty on trial rows", "how many trials, questionnaires or plays the flag concerns"),
        "detail": ("string", "", "the flag's detail as the dashboard shows it"),
        "protocol_version": ("string", "", "protocol version"),
    },
    "external_ids.csv": {
        "participant": ("string", "", _P),
        "parameter": ("string", "e.g. PROLIFIC_PID, id (SONA), workerId (MTurk)", "the open link's query parameter the id came in"),
        "external_id": ("string", "", "PERSONAL DATA: the recruiting platform's id of the participant"),
        "other_parameters": ("string", "JSON object", "the link's other configured parameters (e.g. STUDY_ID, SESSION_ID)"),
        "arrived_at": ("timestamp", _TS, "first arrival through the open link"),
        "status": ("string", "new, started, completed", "where the participant got to"),
        "abandoned": ("boolean", "true/false", "left unfinished for longer than the study allows"),
        "completed_at": ("timestamp", _TS + "; empty when not completed", "when the participant finished"),
        "completion_code": ("string", "", "the completion code shown or sent to the platform (completed only)"),
        "protocol_version": ("string", "", "protocol version"),
    },
}

# What the codebook says of the recruiting platforms' ids, whether or not they are exported.
EXTERNAL_IDS_NOTE = (
    "Open-link participants' recruiting-platform ids (e.g. Prolific's PROLIFIC_PID) are personal data: they "
    "are stored apart from the answers (table ExternalId) and are not part of the default export. "
    "`python manage.py export_responses --study NAME --out DIR --with-external-ids` adds external_ids.csv "
    "(participant code, platform id, completion) for payment reconciliation only; keep that file apart from "
    "the data set and delete it once the participants are paid.")


# practice.csv: the practice trials, in ratings.csv's columns; the analysis does not read it.
COLUMNS["practice.csv"] = {
    **COLUMNS["ratings.csv"],
    "trial": ("integer", "1-based", "position in the participant's practice trials (before Part B; not analysed)"),
}


def _as_read(study: Study | None, keys: list[str]) -> str:
    """How the participants of ``study`` read ``keys``, where that is not the protocol's English:
    '; shown in de as "Tot" / "Lebendig" (the study's own wording)'; empty otherwise."""
    if study is None:
        return ""
    with translation.override(study.language):
        words = wording.for_study(study)
        shown = [words[k] for k in keys]
    if study.language == "en" and not any(words.is_overridden(k) for k in keys):
        return ""
    own = " (the study's own wording)" if any(words.is_overridden(k) for k in keys) else ""
    return f"; shown in {study.language} as " + " / ".join(f'"{t}"' for t in shown) + own


def item_rows(study: Study | None = None) -> list[dict]:
    """The wording and coding of every answer a participant gives, in the protocol's English, with
    the wording ``study``'s participants read where it differs."""
    rows = []
    with translation.override("en"):
        for scale, items in protocol.GODSPEED_SCALES.items():
            for code, left, right in items:
                keys = [f"godspeed.{scale}.{code}.left", f"godspeed.{scale}.{code}.right"]
                rows.append({"file": "godspeed.csv", "column": f"score (scale={scale}, item={code})", "type": "integer",
                             "coding": f"1 = {left} ... {protocol.GODSPEED_POINTS} = {right}",
                             "meaning": f"Godspeed {scale}: {left} / {right} (5-point semantic differential)"
                                        + _as_read(study, keys)})
        for field, left, right in protocol.SLIDERS:
            keys = [f"slider.{field}.left", f"slider.{field}.right", "task_question"]
            rows.append({"file": "ratings.csv", "column": field, "type": "float",
                         "coding": f"0 = {left} ... 1 = {right}, {protocol.SLIDER_STEPS} steps, no number shown",
                         "meaning": f"slider {left}-{right}; question: {protocol.TASK_QUESTION}" + _as_read(study, keys)})
        likert = "; ".join(f"{v} = {label}" for v, label in protocol.LIKERT_CHOICES)
        for field, text in protocol.LIKERT_ITEMS:
            rows.append({"file": "ratings.csv", "column": field, "type": "integer", "coding": likert,
                         "meaning": f"Likert item: \"{text}\"" + _as_read(study, [f"likert.{field}"])})
    return rows


def codebook_rows(headers: dict[str, list[str]], study: Study | None = None) -> list[dict]:
    """One row per column of every exported CSV (``headers``: file name -> its header), then the
    item rows (with the wording ``study``'s participants read). Raises ValueError naming a column
    that has no description."""
    rows = []
    for name, columns in headers.items():
        known = COLUMNS.get(name)
        if known is None:
            raise ValueError(f"codebook: no column descriptions for {name}")
        for column in columns:
            if column not in known:
                raise ValueError(f"codebook: column {column!r} of {name} has no description in study.export.archive.COLUMNS")
            type_, coding, meaning = known[column]
            with translation.override("en"):
                rows.append({"file": name, "column": column, "type": type_, "coding": coding, "meaning": str(meaning)})
    note = {"file": "external_ids.csv", "column": "(all)", "type": "personal data", "coding": "",
            "meaning": EXTERNAL_IDS_NOTE}
    return rows + item_rows(study) + ([] if "external_ids.csv" in headers else [note])


def kinds_note(include: frozenset[str]) -> str:
    """What the codebook says about the participant kinds an export holds."""
    held = "people only (kind = participant)" if not include else \
        "people (kind = participant) and " + " and ".join(f"{k}s (kind = {k})" for k in sorted(include))
    return (f"This export holds {held}. Previews (the experimenter trying the study) and bots (run_bots) are test "
            f"traffic: left out unless asked for (export_responses --include bots,preview; the zip's "
            f"?include=bots,preview), never counted in the study's caps or balance, and left out by the analysis.")


def _codebook_md(study: Study, rows: list[dict], include: frozenset[str] = frozenset()) -> str:
    lines = [f"# Codebook of study {study.name}", "",
             f"Protocol version {study.protocol_version}. Timestamps ISO 8601 UTC; booleans true/false.", "",
             f"Participants' language: {study.get_language_display()} ({study.language}); each participant's is in "
             f"participants.csv (language). The item rows give the protocol's English wording and, where it differs, "
             f"the wording the participants read; {len(study.wording)} item(s) use the study's own wording "
             f"(wording.csv: every string as read, with overridden = true for the study's own).", "",
             "**External ids (personal data).** " + EXTERNAL_IDS_NOTE, "",
             "**Participant kinds.** " + kinds_note(include), ""]
    lines += _repairs_md(study)
    current = None
    for row in rows:
        if row["file"] != current:
            current = row["file"]
            lines += ["", f"## {current}", "", "| column | type | coding | meaning |", "|---|---|---|---|"]
        cells = [row[k].replace("|", "\\|") for k in ("column", "type", "coding", "meaning")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _repairs_md(study: Study) -> list[str]:
    """The codebook's list of the repaired recording glitches of the study's designed stimuli."""
    from study.export.responses import describe_repairs, stimulus_repairs

    repairs = stimulus_repairs(study)
    lines = [f"**Repaired recording glitches of the designed animations.** Rule: {REPAIR_RULE}. "
             "The dataset's files are unchanged; the frames shown (stimuli.csv, sha256) carry the repairs.", ""]
    if not repairs:
        return lines + ["The study's designed stimuli are as recorded (no repair).", ""]
    lines += [f"- {animation}: {describe_repairs(r)}" for animation, r in sorted(repairs.items())]
    return lines + [""]


def protocol_document(study: Study) -> dict:
    """The protocol the study ran: version, counts, seed, robot, library version, consent, every
    item's wording (the protocol's English), the study's language and its own wording (overrides,
    by key), and how participants were recruited and checked (online studies)."""
    with translation.override("en"):
        def words(rows) -> list[list]:
            return [[v if isinstance(v, int) else str(v) for v in row] for row in rows]

        return {
            "study": study.name,
            "protocol_version": study.protocol_version,
            "counts": study.protocol.as_dict(),
            "seed": study.seed,
            "robot": study.robot_address,
            "library": library_document(study),
            "consent_text": study.consent_text,
            "flow": list(protocol.FLOW),
            "godspeed": {s: words(items) for s, items in protocol.GODSPEED_SCALES.items()},
            "sliders": words(protocol.SLIDERS),
            "slider_steps": protocol.SLIDER_STEPS,
            "task_question": str(protocol.TASK_QUESTION),
            "likert_items": words(protocol.LIKERT_ITEMS),
            "likert_choices": words(protocol.LIKERT_CHOICES),
            "language": study.language,
            "wording_overrides": dict(study.wording),
            # Online studies (issue 16): how participants were recruited and checked.
            "attention_checks": {"per_participant": study.attention_checks,
                                 "instruction": str(protocol.ATTENTION_INSTRUCTION),
                                 "pass_min": protocol.ATTENTION_PASS_MIN},
            "open_link": {"enabled": study.open_link, "closed_to_new_arrivals": study.open_link_closed,
                          "cap": study.participant_cap,
                          "id_parameters": study.id_parameters,
                          "abandon_after_minutes": study.abandon_after_minutes,
                          "device_check": {"webgl2": True, "module_worker": True,
                                           "min_window": list(protocol.MIN_WINDOW)}},
        }


def library_document(study: Study) -> dict | None:
    """The study's library version: what generated its stimuli; None before one is set."""
    v = study.library
    if v is None:
        return None
    return {"label": v.label, "checkpoint": v.checkpoint, "sampling": v.sampling_settings,
            "imported_at": v.imported_at.isoformat(), "n_generated": v.stimuli.filter(kind="generated").count()}


def plans_document(study: Study, include: frozenset[str] = frozenset()) -> dict:
    """Each exported participant's stored randomisation plan, by code (``include``: as the CSVs')."""
    from study.export.responses import exported_participants

    return {
        "study": study.name, "seed": study.seed, "protocol_version": study.protocol_version,
        # Plans are drawn at Start: participants who never started have none (and no rows).
        "participants": {p.code: p.plan for p in exported_participants(study, include)},
    }


def write_study_zip(study: Study, target, include: frozenset[str] = frozenset()) -> list[str]:
    """Write the export of ``study`` as a zip to ``target`` (a path or a binary file); returns the
    names it holds. People only, plus the previews and/or bots ``include`` names."""
    from study.export.responses import export_responses  # the CSVs of study-data-format.md (issue 5's)

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        export_responses(study, out, include=include)
        csvs = sorted(out.glob("*.csv"))
        headers = {}
        for path in csvs:
            with path.open(newline="", encoding="utf-8") as f:
                headers[path.name] = next(csv.reader(f), [])
        rows = codebook_rows(headers, study)
        codebook = io.StringIO()
        writer = csv.DictWriter(codebook, fieldnames=["file", "column", "type", "coding", "meaning"], lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for path in csvs:
                zf.write(path, path.name)
            zf.writestr("codebook.csv", codebook.getvalue())
            zf.writestr("codebook.md", _codebook_md(study, rows, include))
            zf.writestr("protocol.json", json.dumps(protocol_document(study), indent=2) + "\n")
            zf.writestr("plans.json", json.dumps(plans_document(study, include), indent=2, sort_keys=True) + "\n")
            return zf.namelist()


def study_zip_bytes(study: Study, include: frozenset[str] = frozenset()) -> bytes:
    """The export zip of ``study`` in memory (for the download view)."""
    buffer = io.BytesIO()
    write_study_zip(study, buffer, include)
    return buffer.getvalue()
