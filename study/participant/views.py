"""The participant's pages: one address, ``/p/<code>/``, that always shows the current step.

GET never changes the flow (a link preview or a refresh does not consume anything); POST
answers the current step, validated on the server, stored in one transaction with the step's
advance, and redirects back (so refresh, back button and double submit land on the current step).
A form for an earlier step (a second click, an old tab) stores nothing and shows the current step.
Every page speaks the participant's language (``study.wording.texts.participant_language``: the study's,
not the browser's), with the study's wording overrides.
"""
from __future__ import annotations

import logging
from datetime import timedelta

from django.contrib import messages
from django.db import transaction
from django.http import Http404, HttpRequest, HttpResponse
from django.shortcuts import redirect, render
from django.utils import timezone
from django.utils.safestring import mark_safe
from django.utils.translation import gettext as _
from django.views.decorators.cache import never_cache
from django.views.decorators.http import require_http_methods, require_POST

from study import protocol
from study.lab.session_end import rest_after_session
from study.models import ExternalId, Participant, Trial
from study.online import resume
from study.participant import cache as participant_cache
from study.participant.plan import PlanError, start_participant
from study.participant.progress import progress_of
from study.participant.query import participant_by_code
from study.participant.steps import HANDLERS, trial_of
from study.security.ratelimit import limit_code_guesses
from study.stimuli.served import anonymised_json
from study.wording.texts import Wording, for_study, participant_language

TEMPLATE_DIR = "study/participant/"
logger = logging.getLogger("study")
# A page load or a heartbeat within this long of the last one heard (a submit's redirect, a quick
# refresh) does not write ``last_seen_at`` again: the dashboard marks a page away after 60 s, and on SQLite
# every write waits for the one writer lock.
SEEN_RESOLUTION = timedelta(seconds=10)
# The participant's fields a submit writes: the step's advance, and the answers that the consent and
# demographics handlers (study.participant.steps) store on the participant's own row.
ADVANCE_FIELDS = ["step", "last_seen_at", "status", "completed_at"]
ANSWER_FIELDS = ["consented_at", "age", "sex", "robot_experience"]


def get_participant(code: str) -> Participant:
    """The participant of ``code`` with its study, else 404. The plan comes from
    ``study.participant.cache`` (it never changes after Start), not from the row."""
    participant = participant_by_code(code)
    if participant is None:
        raise Http404("no such participant")
    fixed = participant_cache.fixed(participant)
    participant.plan = fixed.plan if fixed is not None else {}
    return participant


def context_for(participant: Participant, step: dict, trial: Trial | None, form, wording: Wording) -> dict:
    study = participant.study
    ctx = {"participant": participant, "study": study, "step": step, "step_index": participant.step,
           "trial": trial, "form": form, "progress": progress_of(participant.plan, participant.step, wording),
           "protocol": protocol, "server_robot": study.uses_server_robot, "w": wording.tree(),
           "js_text": js_text(wording)}
    if step["kind"] == "intro":
        title, paragraphs = wording.intro(step["part"], protocol.Protocol(**participant.plan["protocol"]))
        ctx.update(intro_title=title, intro_paragraphs=paragraphs)
    if step["kind"] == "debrief":
        ctx["debrief_about"] = wording.debrief_about()
    if trial is not None and step["kind"] in ("watch", "rate", "likert"):
        ctx["n_animations"] = trial.n_stimuli() if step["kind"] == "watch" else 1
        ctx["play_phase"] = {"watch": "watch", "rate": "rating", "likert": "likert"}[step["kind"]]
    if trial is not None and step["kind"] in ("watch", "rate") and not study.uses_server_robot:
        ctx["first_animation"] = first_animation(trial)
    if step["kind"] == "rate":
        ctx["sliders"] = [{"name": n, "left": wording[f"slider.{n}.left"], "right": wording[f"slider.{n}.right"],
                           "icons": protocol.SLIDER_ICONS[n], "bound": form[n]} for n, _l, _r in protocol.SLIDERS]
        if step.get("part") == "attention":
            ctx["attention_instruction"] = protocol.ATTENTION_INSTRUCTION
    if step["kind"] == "debrief":
        ctx["completion_code"], ctx["completion_url"] = study.completion_target(participant)
    return ctx


def first_animation(trial: Trial) -> str:
    """The trial's first animation, anonymised (what ``/trial/<id>/animation/0.json`` serves),
    written into the watch and rating pages: the page's Play needs no request after the page is
    in. ``<`` is escaped as JSON allows (``\\u003c``), so the text cannot end its ``<script>``."""
    stimulus = trial.stimulus_at(0)
    return mark_safe(anonymised_json(stimulus, 0).decode().replace("<", "\\u003c")) if stimulus else ""


def js_text(wording: Wording) -> dict[str, str]:
    """What participant.js writes on the page, in the participant's language ({i}, {n}: numbers)."""
    return {
        "loading": _("Loading the robot…"), "wait": _("Please wait for the experimenter."),
        "playing": _("Playing…"), "robot_playing": _("The robot is playing…"),
        "of": _("({i} of {n})"), "finished": _("Finished."), "robot_finished": _("The robot has finished."),
        "interrupted": _("The animation was interrupted."),
        "try_again": wording["button.try_again"], "play_again": wording["button.play_again"],
        "play_series_again": wording["button.play_series_again"],
        "all_played": _("All animations played. Please continue to the questions."),
        "locked": _("Play the animation to its end to unlock the sliders."),
        "left": _("Please set every slider ({n} left)."),
        "can_change": _("You can change the sliders until you press Continue."),
        # The browser's own validation bubbles speak the browser's language, not the study's.
        "invalid_check": _("Please tick this box to continue."),
        "invalid_choice": _("Please choose one of these answers."),
        "invalid_number": _("Please enter a whole number from {min} to {max}."),
        "invalid_value": _("Please fill in this field."),
    }


def device_notice() -> dict:
    """What the welcome page's device check (study/static/study/device_check.js) may show: the
    participant's link exists already, so a failing browser is told why and Start is disabled."""
    window = protocol.DEVICE_PROBLEMS["window"] % {"width": protocol.MIN_WINDOW[0], "height": protocol.MIN_WINDOW[1],
                                                   "actual": _("smaller")}
    return {"device_min": protocol.MIN_WINDOW, "device_notices": [
        ("webgl2", protocol.DEVICE_PROBLEMS["webgl2"]), ("module_worker", protocol.DEVICE_PROBLEMS["module_worker"]),
        ("window", window)]}


def abandoned(request: HttpRequest, participant: Participant) -> HttpResponse:
    """An open-link participant found gone too long (study.online.recruitment): the slot went to someone else."""
    return render(request, TEMPLATE_DIR + "join_refused.html", {
        "study": participant.study, "reason": "abandoned",
        "message": _("You left this study for too long, so your place was given to someone else. "
                     "Thank you for your interest."),
    }, status=410)


@limit_code_guesses
@never_cache
@require_http_methods(["GET", "POST"])
def page(request: HttpRequest, code: str) -> HttpResponse:
    """The current step: GET shows it, POST answers it."""
    participant = get_participant(code)
    with participant_language(participant):
        if participant.abandoned_at is not None:
            return abandoned(request, participant)
        if request.method == "POST":
            return submit(request, participant)
        return show(request, participant)


def show(request: HttpRequest, participant: Participant) -> HttpResponse:
    """The current step's page. A browser that opens the link before the study is finished is
    bound to the participant (``study.online.resume``): an open-link participant's completion
    code is shown only to such a browser (issue 21)."""
    response = _show(request, participant)
    if participant.status != Participant.Status.COMPLETED and not resume.is_bound(request, participant):
        resume.bind(response, participant)
    return response


def _show(request: HttpRequest, participant: Participant) -> HttpResponse:
    now = timezone.now()
    if participant.last_seen_at is None or now - participant.last_seen_at >= SEEN_RESOLUTION:
        Participant.objects.filter(pk=participant.pk).update(last_seen_at=now)
    wording = for_study(participant.study)
    if participant.status == Participant.Status.NEW:
        # An open-link participant came with a platform id only: the page shows them the link
        # that is theirs alone, the way back that someone knowing the id cannot take.
        personal = (request.build_absolute_uri(f"/p/{participant.code}/")
                    if ExternalId.objects.filter(participant_id=participant.pk).exists() else "")
        return render(request, TEMPLATE_DIR + "welcome.html", {"participant": participant, "study": participant.study,
                                                               "w": wording.tree(), "personal_link": personal,
                                                               **device_notice()})
    step = participant.current_step
    handler = HANDLERS[step["kind"]]
    trial = trial_of(participant, step)
    if trial is not None and step["kind"] in ("watch", "rate"):
        # The first showing only (the cached trial does not know whether it was shown: one
        # conditional UPDATE instead of a read and a write).
        Trial.objects.filter(pk=trial.pk, shown_at__isnull=True).update(shown_at=now)
    form = handler.form(initial={"step": participant.step, "trial": trial.pk if trial else None}, wording=wording)
    ctx = context_for(participant, step, trial, form, wording)
    if step["kind"] == "debrief" and not resume.is_bound(request, participant) and \
            ExternalId.objects.filter(participant_id=participant.pk).exists():
        ctx.update(completion_hidden=True, completion_code="", completion_url="")
    return render(request, TEMPLATE_DIR + handler.template, ctx)


def refused(request: HttpRequest, participant: Participant, message: str) -> HttpResponse:
    """The current step again, with ``message`` as its error and status 400; nothing is stored."""
    step = participant.current_step
    handler = HANDLERS[step["kind"]]
    trial = trial_of(participant, step)
    wording = for_study(participant.study)
    form = handler.form(initial={"step": participant.step, "trial": trial.pk if trial else None}, wording=wording)
    messages.error(request, message)  # shown on the page rendered now
    return render(request, TEMPLATE_DIR + handler.template, context_for(participant, step, trial, form, wording), status=400)


def submit(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Answer the current step: validate, store with the step's advance in one transaction, redirect."""
    try:
        posted_step = int(request.POST.get("step", ""))
    except ValueError:
        posted_step = None
    # Read and validate without the lock: the form, the trial and the checks (plays are only ever
    # added) do not change under us, so the lock (on SQLite the one writer lock) is held only to
    # store the answer with the step's advance.
    code = participant.code
    if participant.status == Participant.Status.NEW:
        messages.info(request, _("Please press Start to begin."))
        return redirect("study:participant", code=code)
    if posted_step is None or not 0 <= posted_step <= participant.step:
        # No page of the site sends this (a page names its own step): refused with 400 and the
        # current page, so a client can tell the answer was not stored.
        return refused(request, participant, _("That answer does not belong to this page and was not stored."))
    step = participant.current_step
    if posted_step < participant.step or step["kind"] == "debrief":
        # Already answered (double submit, back button, second tab): answers are final.
        return redirect("study:participant", code=code)
    handler = HANDLERS[step["kind"]]
    trial = trial_of(participant, step)
    wording = for_study(participant.study)
    form = handler.form(request.POST, wording=wording)
    if form.is_valid():
        if (trial.pk if trial else None) != form.cleaned_data.get("trial"):
            form.add_error(None, _("That answer belongs to a different trial and was not stored."))
        elif (problem := handler.check(participant, trial)) is not None:
            form.add_error(None, problem)
    if form.is_valid():
        with transaction.atomic():
            now = timezone.now()
            participant.step = posted_step + 1
            participant.last_seen_at = now
            if participant.current_step["kind"] == "debrief":
                participant.status = Participant.Status.COMPLETED
                participant.completed_at = now
            # The step's advance first, as one conditional UPDATE: it takes the participant's row
            # lock (concurrent submits of one participant queue on it) and says whether this answer
            # is still to be stored, the lock and the check of a SELECT ... FOR UPDATE in the same
            # statement. Only what the advance writes: a field another request changed meanwhile
            # (an exclusion by the experimenter, a heartbeat) is not overwritten.
            advanced = Participant.objects.filter(pk=participant.pk, step=posted_step).order_by().update(
                **{name: getattr(participant, name) for name in ADVANCE_FIELDS})
            if not advanced:
                # The same answer was stored meanwhile (a double submit that raced): answers are final.
                return redirect("study:participant", code=code)
            before = {name: getattr(participant, name) for name in ANSWER_FIELDS}
            handler.save(participant, trial, form, now)
            changed = [name for name in ANSWER_FIELDS if getattr(participant, name) != before[name]]
            if changed:  # consent and demographics answer on the participant's own row
                participant.save(update_fields=changed)
        if participant.status == Participant.Status.COMPLETED and participant.study.uses_server_robot:
            # The lab robot rests until the next play, in the background: the debrief never waits for it.
            rest_after_session(participant.study.robot_address)
        return redirect("study:participant", code=code)
    # Refused: nothing was stored; the same step again, with the reasons.
    return render(request, TEMPLATE_DIR + handler.template, context_for(participant, step, trial, form, wording), status=400)


@limit_code_guesses
@require_POST
def start(request: HttpRequest, code: str) -> HttpResponse:
    """The Start button: draws the plan (once) and shows the first step."""
    participant = get_participant(code)
    if participant.abandoned_at is not None:
        with participant_language(participant):
            return abandoned(request, participant)
    try:
        start_participant(participant)
    except PlanError as exc:
        # The study is not ready (stimuli missing): the participant cannot fix that, the
        # experimenter can, and is told in the log and on the study's dashboard.
        logger.error("study %s: participant %s cannot start: %s", participant.study.name, participant.code, exc)
        with participant_language(participant):
            return render(request, TEMPLATE_DIR + "unavailable.html", {"study": participant.study}, status=503)
    return redirect("study:participant", code=code)
