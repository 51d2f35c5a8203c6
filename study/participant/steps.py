"""What each kind of step shows, checks and stores (the participant's flow is
``study.protocol.Protocol.steps``; the views call these).

A step handler names its template and form, may refuse a valid-looking form for what the
database knows (``check``: e.g. a rating before the animation was played to its end), and
stores the answer (``save``), inside the view's transaction together with the step's advance.
"""
from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Callable

from django import forms
from django.utils.translation import gettext as _

from study import protocol
from study.models import GodspeedAnswer, Participant, Play, Trial
from study.participant import cache as participant_cache, forms as f

# Which play phase belongs to which step kind.
PLAY_PHASE = {"watch": "watch", "rate": "rating", "likert": "likert"}


def _nothing(participant: Participant, trial: Trial | None, form: forms.Form, now: datetime) -> None:
    """Intro pages store nothing; the step's advance is the record."""


def _no_check(participant: Participant, trial: Trial | None) -> str | None:
    return None


def _save_consent(participant, trial, form, now) -> None:
    participant.consented_at = now


def _save_demographics(participant, trial, form, now) -> None:
    participant.age = form.cleaned_data["age"]
    participant.sex = form.cleaned_data["sex"]
    participant.robot_experience = form.cleaned_data["robot_experience"]


def _check_watched(participant, trial) -> str | None:
    n = trial.n_stimuli()
    done = set(Play.objects.filter(trial=trial, phase="watch", completed=True).order_by().values_list("index", flat=True))
    if not set(range(n)) <= done:
        return _("Please watch all the animations to the end before answering the questions.")
    return None


def _save_godspeed(participant, trial, form, now) -> None:
    GodspeedAnswer.objects.bulk_create(
        GodspeedAnswer(trial=trial, scale=scale, item=item, score=score, answered_at=now)
        for scale, item, score in form.answers()
    )
    trial.answered_at = now
    trial.save(update_fields=["answered_at"])


def _check_rated_after_play(participant, trial) -> str | None:
    if not Play.objects.filter(trial=trial, phase="rating", completed=True).exists():
        return _("Please play the animation to its end before rating it.")
    return None


# A rating's form fields, stored on the trial as they are named: each slider with its first touch.
SLIDER_FIELDS = [name + suffix for name, _, _ in protocol.SLIDERS for suffix in ("", "_first", "_touch_ms")]


def _save_rating(participant, trial, form, now) -> None:
    for name in SLIDER_FIELDS:
        setattr(trial, name, form.cleaned_data[name])
    trial.rated_at = now
    trial.plays_rating = Play.objects.filter(trial=trial, phase="rating").count()
    # Only what a rating writes: no other field of the trial.
    trial.save(update_fields=SLIDER_FIELDS + ["rated_at", "plays_rating"])


def _save_likert(participant, trial, form, now) -> None:
    for name, _ in protocol.LIKERT_ITEMS:
        setattr(trial, name, form.cleaned_data[name])
    trial.answered_at = now
    trial.plays_likert = Play.objects.filter(trial=trial, phase="likert").count()
    trial.save(update_fields=[name for name, _ in protocol.LIKERT_ITEMS] + ["answered_at", "plays_likert"])


@dataclass(frozen=True)
class StepHandler:
    template: str
    form: type[forms.Form]
    save: Callable = _nothing
    check: Callable = _no_check
    has_trial: bool = False


HANDLERS: dict[str, StepHandler] = {
    "consent": StepHandler("consent.html", f.ConsentForm, _save_consent),
    "demographics": StepHandler("demographics.html", f.DemographicsForm, _save_demographics),
    "intro": StepHandler("intro.html", f.ContinueForm),
    "watch": StepHandler("watch.html", f.ContinueForm, check=_check_watched, has_trial=True),
    "godspeed": StepHandler("godspeed.html", f.GodspeedForm, _save_godspeed, has_trial=True),
    "rate": StepHandler("rate.html", f.RatingForm, _save_rating, _check_rated_after_play, has_trial=True),
    "likert": StepHandler("likert.html", f.LikertForm, _save_likert, has_trial=True),
    "debrief": StepHandler("debrief.html", f.ContinueForm),
}


def trial_of(participant: Participant, step: dict) -> Trial | None:
    """The trial a step belongs to (None for steps outside trials), with its stimulus and series
    from ``study.participant.cache``: its answers and timestamps load only if read."""
    if not HANDLERS[step["kind"]].has_trial:
        return None
    return participant_cache.trial(participant, step["part"], step["set"], step["position"])
