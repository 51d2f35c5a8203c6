"""The participant page's requests while a trial plays: the animation, the plays, a heartbeat.

Every request names the participant by code and a trial; a trial that is not the participant's
current one (or is another participant's) is refused with 404, so nobody reads or writes
another's data. The animation is served without its id and provenance (the conditions stay hidden).
"""
from __future__ import annotations

import json

from django.db import transaction
from django.http import Http404, HttpRequest, HttpResponse, JsonResponse
from django.utils import timezone
from django.utils.translation import gettext
from django.utils.translation import gettext_lazy as _
from django.views.decorators.cache import never_cache
from django.views.decorators.http import require_GET, require_POST

from study.lab.plays import RobotBusy, play_on_robot
from study.models import Participant, Play, Trial
from study.participant.steps import PLAY_PHASE, trial_of
from study.participant.views import SEEN_RESOLUTION, get_participant
from study.security.ratelimit import limit_code_guesses
from study.stimuli.served import anonymised_json
from study.wording.texts import participant_language

FAILURE_MESSAGE = _("Something went wrong with the robot. Please wait for the experimenter.")


def current_trial(participant: Participant, trial_id: int) -> tuple[Trial, str]:
    """The participant's current trial if it is ``trial_id``, and its play phase; else 404."""
    step = participant.current_step
    if step is None or step["kind"] not in PLAY_PHASE:
        raise Http404("no animation to play at this step")
    trial = trial_of(participant, step)
    if trial.pk != trial_id:
        raise Http404("not the current trial")
    return trial, PLAY_PHASE[step["kind"]]


def _stimulus(trial: Trial, index: int):
    stimulus = trial.stimulus_at(index)
    if stimulus is None:
        raise Http404("no such animation in this trial")
    return stimulus


@limit_code_guesses
@require_GET
def animation(request: HttpRequest, code: str, trial: int, index: int) -> HttpResponse:
    """The animation JSON for the virtual Pepper, anonymised."""
    participant = get_participant(code)
    trial_obj, _ = current_trial(participant, trial)
    # Encoded once per worker (study.stimuli.served, issue 6's load target).
    response = HttpResponse(anonymised_json(_stimulus(trial_obj, index), index), content_type="application/json")
    response["Cache-Control"] = "private, max-age=3600"
    return response


def _body(request: HttpRequest) -> dict:
    try:
        body = json.loads(request.body or b"{}")
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ValueError("the request body is not JSON") from None
    except RecursionError:  # study.security.input_guard refuses it first; this holds without it
        raise ValueError("the request body is nested too deeply") from None
    if not isinstance(body, dict):
        raise ValueError("the request body must be a JSON object")
    return body


# Ids and indexes are database integers: a larger number would overflow the query (SQLite
# raises OverflowError on a Python int beyond 64 bits) instead of matching nothing.
MAX_INT = 2**63 - 1
# What the page sends as an unfinished play's reason (participant.js): nothing else is a reason.
END_REASONS = ("stopped",)


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _int(body: dict, key: str) -> int:
    value = body.get(key)
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_INT:
        raise ValueError(f"{key!r} must be a whole number from 0 to {MAX_INT}, got {_shown(value)}")
    return value


@limit_code_guesses
@never_cache
@require_POST
def play(request: HttpRequest, code: str) -> HttpResponse:
    """Record a play. ``{"event": "start", "trial", "index"}`` opens one (virtual Pepper) and
    answers its id; ``{"event": "end", "play", "completed", "tab_hidden"}`` closes it;
    ``{"event": "robot", "trial", "index"}`` plays on the lab robot and answers when it has finished.
    A start may carry the end of the series' previous play (``"ended": {"play", "completed",
    "tab_hidden", "reason"}``, as the page sends it: one request between two animations instead of
    two); it is closed first, in the same transaction, and the answer says whether it was open."""
    participant = get_participant(code)
    try:
        body = _body(request)
        event = body.get("event")
        if event not in ("start", "end", "robot"):
            raise ValueError(f"'event' must be start, end or robot, got {_shown(event)}")
        server_robot = participant.study.uses_server_robot
        if (event == "robot") != server_robot:
            raise ValueError("this study plays on " + ("the lab robot" if server_robot else "the virtual Pepper"))
        if event == "end":
            return _end(participant, body)
        trial, phase = current_trial(participant, _int(body, "trial"))
        index = _int(body, "index")
        stimulus = _stimulus(trial, index)
    except ValueError as exc:
        return JsonResponse({"error": str(exc)}, status=400)
    if event == "start":
        def start() -> Play:
            return Play.objects.create(participant=participant, trial=trial, stimulus=stimulus, phase=phase,
                                       index=index, robot="virtual", started_at=timezone.now())

        ended = body.get("ended")
        if "ended" not in body:
            return JsonResponse({"play": start().pk, "duration": stimulus.duration})
        try:
            if not isinstance(ended, dict):
                raise ValueError(f"'ended' must be a JSON object, got {_shown(ended)}")
            with transaction.atomic():
                closed = _close(participant, ended)
                p = start()
        except ValueError as exc:
            return JsonResponse({"error": str(exc)}, status=400)
        return JsonResponse({"play": p.pk, "duration": stimulus.duration, "ended": closed})
    try:
        p = play_on_robot(trial, stimulus, phase, index, participant.study.robot_address)
    except RobotBusy:
        with participant_language(participant):
            busy = gettext("The robot is still busy. Please wait a moment and press Play again.")
        return JsonResponse({"error": busy}, status=409)
    with participant_language(participant):
        return JsonResponse({"play": p.pk, "completed": p.completed,
                             "message": "" if p.completed else str(FAILURE_MESSAGE)})


def _close(participant: Participant, body: dict) -> bool:
    """Close the participant's open virtual play ``body["play"]``; False if there is none such."""
    play_id = _int(body, "play")
    completed = body.get("completed")
    if not isinstance(completed, bool):
        raise ValueError(f"'completed' must be true or false, got {_shown(completed)}")
    tab_hidden = body.get("tab_hidden", False)
    if not isinstance(tab_hidden, bool):
        raise ValueError(f"'tab_hidden' must be true or false, got {_shown(tab_hidden)}")
    reason = body.get("reason", "")
    if not isinstance(reason, str) or reason not in ("", *END_REASONS):
        raise ValueError(f"'reason' must be empty or one of {', '.join(END_REASONS)}, got {_shown(reason)}")
    reason = reason or END_REASONS[0]
    # Only the participant's own open play can be closed, once.
    return bool(Play.objects.filter(pk=play_id, participant=participant, ended_at__isnull=True, robot="virtual").update(
        ended_at=timezone.now(), completed=completed, tab_hidden=tab_hidden, reason="" if completed else reason,
    ))


def _end(participant: Participant, body: dict) -> JsonResponse:
    if not _close(participant, body):
        raise Http404("no such open play")
    return JsonResponse({"play": body["play"], "completed": body["completed"]})


@limit_code_guesses
@never_cache
@require_POST
def heartbeat(request: HttpRequest, code: str) -> HttpResponse:
    """The open page says it is still there; answers the current step (a stale tab reloads).
    Within ``SEEN_RESOLUTION`` of the last time the participant was heard it writes nothing, as
    a page load does: one small query then, and a second one, the write, otherwise."""
    # Saying the page is there needs neither the plan nor the study.
    # order_by(): the model's default ordering would join the study table to sort one row.
    seen = Participant.objects.filter(code=code).order_by().values_list("pk", "step", "status", "last_seen_at").first()
    if seen is None:
        raise Http404("no such participant")
    pk, step, status, last_seen_at = seen
    now = timezone.now()
    if last_seen_at is None or now - last_seen_at >= SEEN_RESOLUTION:
        Participant.objects.filter(pk=pk).update(last_seen_at=now)
    return JsonResponse({"step": step, "status": status})
