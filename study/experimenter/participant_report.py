"""One participant as the experimenter sees them: the plan as a table and every answer so far.

``plan_rows`` lists the animations of the stored plan in the order shown, with their conditions;
``godspeed_table`` and ``rating_rows`` hold the answers (Godspeed items per series; sliders,
Likert items, play counts and times per rating trial, practice included); ``answers_csv`` is all
of it as one long CSV, one answer a row (the participant's own download; the study's export is
``study.export.archive``).
"""
from __future__ import annotations

import csv
import io

from study import protocol
from study.export.responses import cell
from study.models import GodspeedAnswer, Participant, Presentation, Trial

PART_ORDER = {"A": 0, "practice": 1, "B": 2, "C": 3}
# Rating-kind trials in the order the plan shows them: an attention check sits among Part B's
# trials, so it is sorted by the plan's steps, not by part (a check has no part order of its own).
RATE_PARTS = ("practice", "B", "attention")
CSV_HEADER = ["participant", "part", "set", "position", "animation", "v_cond", "a_cond", "item", "value",
              "plays_rating", "plays_likert", "shown_at", "rated_at", "answered_at"]


def plan_rows(participant: Participant) -> list[dict]:
    """Every animation of the participant's plan in the order shown: part, series (set) or
    trial position, stimulus id, kind and conditions."""
    rows = (Presentation.objects.filter(participant=participant).select_related("stimulus")
            .defer("stimulus__animation_json").order_by("id"))
    return [{"part": p.part, "set": p.set, "position": p.position, "animation": p.stimulus.animation,
             "kind": p.stimulus.kind, "v_cond": p.stimulus.v_cond, "a_cond": p.stimulus.a_cond}
            for p in rows]


def godspeed_table(participant: Participant) -> dict:
    """The Godspeed answers: ``series`` (part, set, position, answered_at) in the order shown and
    ``items``, one per protocol item in the published order, each with its score per series
    (None where not answered yet)."""
    trials = list(participant.trials.filter(kind=Trial.Kind.GODSPEED).order_by("id"))
    trials.sort(key=lambda t: (PART_ORDER[t.part], t.position))
    scores = {(a.trial_id, a.scale, a.item): a.score
              for a in GodspeedAnswer.objects.filter(trial__participant=participant)}
    items = [{"scale": scale, "item": code, "left": left, "right": right,
              "scores": [scores.get((t.pk, scale, code)) for t in trials]}
             for scale, rows in protocol.GODSPEED_SCALES.items() for code, left, right in rows]
    series = [{"part": t.part, "set": t.set, "position": t.position, "answered_at": t.answered_at} for t in trials]
    return {"series": series, "items": items}


def shown_order(participant: Participant) -> dict[tuple[str, int], int]:
    """(part, position) of each rating-kind step -> its index among the plan's steps."""
    return {(s["part"], s["position"]): i for i, s in enumerate(participant.steps)
            if s["kind"] == "rate" and s.get("part") in RATE_PARTS}


def rating_rows(participant: Participant) -> list[dict]:
    """The rating trials (practice, then Part B with its attention checks where they were shown)
    in order with the stimulus, its conditions, the sliders, the Likert items (none on an
    attention check), play counts and times (``seconds_to_rate``: from the trial shown to the
    sliders submitted); ``attention_passed`` is set on attention checks only."""
    trials = list(participant.trials.filter(kind=Trial.Kind.RATING).select_related("stimulus")
                  .defer("stimulus__animation_json"))
    order = shown_order(participant)
    trials.sort(key=lambda t: (order.get((t.part, t.position), len(order)), t.part, t.position))
    rows = []
    for t in trials:
        sliders = [getattr(t, name) for name, _, _ in protocol.SLIDERS]
        rows.append({
            "part": t.part, "position": t.position, "animation": t.stimulus.animation,
            "attention_passed": (protocol.attention_passed(sliders) if t.part == "attention" and t.rated_at else None),
            "v_cond": t.stimulus.v_cond, "a_cond": t.stimulus.a_cond,
            **{name: getattr(t, name) for name, _, _ in protocol.SLIDERS},
            **{name: getattr(t, name) for name, _ in protocol.LIKERT_ITEMS},
            "plays_rating": t.plays_rating, "plays_likert": t.plays_likert,
            "shown_at": t.shown_at, "rated_at": t.rated_at, "answered_at": t.answered_at,
            "seconds_to_rate": (round((t.rated_at - t.shown_at).total_seconds(), 1)
                                if t.rated_at and t.shown_at else None),
        })
    return rows


def answers_csv(participant: Participant) -> str:
    """Every answer of the participant, one a row (``CSV_HEADER``): demographics (part
    ``demographics``), each Godspeed item (``item`` = scale/item code), each slider and Likert
    item of the practice and Part B. Values as the study's export writes them."""
    code = participant.code
    out = []
    for item in ("sex", "age", "robot_experience"):
        value = getattr(participant, item)
        if value not in (None, ""):
            out.append([code, "demographics", "", "", "", "", "", item, value, "", "", "", "", participant.consented_at])
    table = godspeed_table(participant)
    for i, series in enumerate(table["series"]):
        for item in table["items"]:
            if item["scores"][i] is not None:
                out.append([code, series["part"], series["set"], series["position"], "", "", "",
                            f"{item['scale']}/{item['item']}", item["scores"][i], "", "", "", "", series["answered_at"]])
    questions = [name for name, _, _ in protocol.SLIDERS] + [name for name, _ in protocol.LIKERT_ITEMS]
    for r in rating_rows(participant):
        for q in questions:
            if r[q] is not None:
                out.append([code, r["part"], "", r["position"], r["animation"], r["v_cond"], r["a_cond"], q, r[q],
                            r["plays_rating"], r["plays_likert"], r["shown_at"], r["rated_at"], r["answered_at"]])
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_HEADER)
    writer.writerows([cell(v) for v in row] for row in out)
    return buffer.getvalue()
