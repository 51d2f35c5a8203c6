"""Data-quality flags per participant, for the experimenter to judge (and maybe exclude).

Signs that an answer may not reflect what the participant saw:

- ``rated_early``: a Part B rating submitted before the animation could have ended: less time
  passed between the start of its first play and the submit than the animation lasts (or it
  was never played);
- ``straightlined``: a Godspeed questionnaire answered all in one column (every item the same score);
- ``tab_hidden``: the participant's browser tab was hidden during a play (``Play.tab_hidden``, set
  by the visibility beacon, ``study.participant.beacon``);
- ``attention_failed``: an attention check (instructed response, ``Study.attention_checks``)
  answered without every slider fully to the right (``study.protocol.attention_passed``).

Sliders left at their first touch are no flag. The rating page asks "Click on each line where it
fits" and, as the Affective Slider does (Betella & Verschure 2016), hides the thumb until the
first touch so that no starting position anchors the answer: the first touch *is* the choice, and
the paper's participants "click on the sliders to enter their ratings". One click per slider is
the instructed answer, so it cannot mark a careless one; ``one_click_trials`` counts it, shown
beside the flags as a description of how the participant answered (docs/sliders.md).

Flags are computed from the stored data every time (nothing to keep in step); ``study_flags``
reads a whole study in a handful of queries for the dashboard.
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from datetime import datetime

from study import protocol
from study.models import GodspeedAnswer, Participant, Play, Study, Trial

# Server timestamps of a play's start and of the submit are both taken on arrival of a request;
# allow this much for the network (seconds).
EARLY_TOLERANCE_S = 0.25
SLIDERS = ("valence", "arousal", "dominance")


# Where a flag points: (part, set, position) of a trial, a questionnaire or an attention check.
Where = tuple[str, str, int]


@dataclass(frozen=True)
class Flag:
    """One kind of concern about one participant: ``code`` (stable, for programs), ``label`` (for
    people), ``count`` of the trials/questionnaires/plays concerned, ``detail`` naming them and
    ``trials``, each trial concerned as (part, set, position) (the export's per-trial rows)."""

    code: str
    label: str
    count: int
    detail: str
    trials: tuple[Where, ...] = ()

    def as_dict(self) -> dict:
        return {"code": self.code, "label": self.label, "count": self.count, "detail": self.detail}


# Every flag's code and what it means, for the export's codebook (one source with the labels above).
CODES = {
    "rated_early": "a Part B rating submitted before its animation could have ended (or never played)",
    "straightlined": "a Godspeed questionnaire answered with the same score on every item",
    "tab_hidden": "the browser tab was hidden during a play",
    "attention_failed": "an attention check answered without every slider fully to the right",
}


def rated_before_end(rated_at: datetime | None, first_play_start: datetime | None, duration_s: float) -> bool:
    """True when a rating was submitted before its animation could have played to the end."""
    if rated_at is None:
        return False
    if first_play_start is None:
        return True
    return (rated_at - first_play_start).total_seconds() + EARLY_TOLERANCE_S < duration_s


def straightlined(scores: list[int]) -> bool:
    """True when a questionnaire of more than one item has the same score on every item."""
    return len(scores) > 1 and len(set(scores)) == 1


def left_at_first_touch(trial: dict) -> bool:
    """True when every slider of a rated trial holds the value it got at its first touch: one
    click per slider, as the page instructs (a description, not a flag)."""
    return all(
        trial[s] is not None and trial[f"{s}_first"] is not None and abs(trial[s] - trial[f"{s}_first"]) < 1e-9
        for s in SLIDERS
    )


def _flags(trials: list[dict], first_starts: dict[int, datetime], godspeed: dict[Where, list[int]],
           hidden_plays: list[dict], checks: list[dict] = ()) -> list[Flag]:
    """The flags of one participant from their rating trials, first play start per trial,
    Godspeed scores per trial, plays with a hidden tab and answered attention checks."""
    flags: list[Flag] = []
    rated = [t for t in trials if t["rated_at"] is not None]
    early = [t for t in rated if rated_before_end(t["rated_at"], first_starts.get(t["id"]), t["duration"])]
    if early:
        flags.append(Flag("rated_early", "rated before the animation could have ended", len(early),
                          "Part B trials " + ", ".join(str(t["position"]) for t in early),
                          tuple(("B", "", t["position"]) for t in early)))
    lines = [(label, scores) for label, scores in godspeed.items() if straightlined(scores)]
    if lines:
        flags.append(Flag("straightlined", "Godspeed answers all in one column", len(lines),
                          "; ".join(f"{label[0]}/{label[1]}: all {scores[0]}" for label, scores in lines),
                          tuple(label for label, _ in lines)))
    if hidden_plays:
        flags.append(Flag("tab_hidden", "tab hidden during a play", len(hidden_plays),
                          ", ".join(f"{p['trial__part']}{p['trial__set'] and '/' + p['trial__set']} #{p['trial__position']}"
                                    for p in hidden_plays),
                          tuple(dict.fromkeys((p["trial__part"], p["trial__set"], p["trial__position"])
                                              for p in hidden_plays))))
    failed = [c for c in checks if not protocol.attention_passed([c[s] for s in SLIDERS])]
    if failed:
        flags.append(Flag("attention_failed", "failed an attention check", len(failed),
                          f"{len(failed)} of {len(checks)} attention checks: "
                          + ", ".join(f"#{c['position']}" for c in failed),
                          tuple(("attention", "", c["position"]) for c in failed)))
    return flags


def flags_by_participant(participants) -> dict[int, list[Flag]]:
    """Flags of every participant of the queryset ``participants`` (id -> flags, [] when none),
    in six queries whatever their number."""
    ids = list(participants.values_list("id", flat=True))
    trials: dict[int, list[dict]] = defaultdict(list)
    fields = ["id", "participant_id", "position", "rated_at", "stimulus__n_frames", "stimulus__fps"]
    for t in Trial.objects.filter(participant_id__in=ids, kind=Trial.Kind.RATING, part="B").values(*fields):
        t["duration"] = t["stimulus__n_frames"] / t["stimulus__fps"]
        trials[t["participant_id"]].append(t)
    first_starts: dict[int, datetime] = {}
    for p in (Play.objects.filter(participant_id__in=ids, trial__part="B", phase="rating")
              .order_by("started_at").values("trial_id", "started_at")):
        first_starts.setdefault(p["trial_id"], p["started_at"])
    godspeed: dict[int, dict[Where, list[int]]] = defaultdict(lambda: defaultdict(list))
    for a in (GodspeedAnswer.objects.filter(trial__participant_id__in=ids).order_by("trial_id", "id")
              .values("trial__participant_id", "trial__part", "trial__set", "trial__position", "score")):
        where = (a["trial__part"], a["trial__set"], a["trial__position"])
        godspeed[a["trial__participant_id"]][where].append(a["score"])
    hidden: dict[int, list[dict]] = defaultdict(list)
    for p in (Play.objects.filter(participant_id__in=ids, tab_hidden=True)
              .values("participant_id", "trial__part", "trial__set", "trial__position")):
        hidden[p["participant_id"]].append(p)
    checks: dict[int, list[dict]] = defaultdict(list)
    for c in (Trial.objects.filter(participant_id__in=ids, part="attention", rated_at__isnull=False)
              .order_by("position").values("participant_id", "position", *SLIDERS)):
        checks[c["participant_id"]].append(c)
    return {pid: _flags(trials[pid], first_starts, godspeed[pid], hidden[pid], checks[pid]) for pid in ids}


def study_flags(study: Study) -> dict[int, list[Flag]]:
    """Every participant's flags in ``study``."""
    return flags_by_participant(Participant.objects.filter(study=study))


def participant_flags(participant: Participant) -> list[Flag]:
    """One participant's flags."""
    return flags_by_participant(Participant.objects.filter(pk=participant.pk))[participant.pk]


def one_click_trials(participant: Participant) -> tuple[int, int]:
    """(Part B trials answered with one click per slider, Part B trials rated) of ``participant``:
    how they answered, the instructed way; not a data-quality flag (see the module's docstring)."""
    fields = [*SLIDERS, *(f"{s}_first" for s in SLIDERS)]
    rated = list(Trial.objects.filter(participant=participant, kind=Trial.Kind.RATING, part="B",
                                      rated_at__isnull=False).values(*fields))
    return sum(left_at_first_touch(t) for t in rated), len(rated)
