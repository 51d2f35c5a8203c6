"""The online study's pages: the experimenter's online settings (``/experimenter/<study>/online/``:
open link, platform, cap, abandonment, completion, attention checks; behind the login and
owner-scoped like every experimenter page) and the open link, ``/s/<study>/join/``: a recruiting platform's arrivals get a participant each
(``study.online.recruitment``), after a device check in their browser and before consent.

GET checks the id and shows the device check (study/static/study/device_check.js), which posts
its result back to the same address; POST judges it and, when the browser can show the robot,
gives the arrival its participant and its resume cookie (``study.online.resume``) and sends it
to ``/p/<code>/``. An id that has a participant already goes there only with that cookie or the
platform's per-session value; without either it gets the "started already" page (409), never a
redirect (issue 21). Nothing else creates a participant from the open link. Crawlers are refused
before any id is looked up.

The code-guess limit (``study.security.ratelimit``) holds here too: an address over the limit is
refused before anything is looked up, and every "started already" answer (an id looked up
without its credential) counts against the address as an unknown participant code does, so ids
cannot be counted through from one address.
"""
from __future__ import annotations

import logging

from django.conf import settings
from django.http import Http404, HttpRequest, HttpResponse
from django.contrib import messages
from django.contrib.auth.decorators import login_required
from django.shortcuts import redirect, render
from django.utils import translation
from django.views.decorators.cache import never_cache
from django.views.decorators.http import require_http_methods

from study import protocol
from study.experimenter.access import owned_study
from study.models import Study
from study.online import recruitment, resume
from study.online.forms import OnlineSettingsForm
from study.security import ratelimit

logger = logging.getLogger("study.online.recruitment")
TEMPLATE_DIR = "study/participant/"
REFUSED_STATUS = {"invalid_id": 400, "device": 403, "full": 403, "closed": 403, "abandoned": 410, "started": 409}
REFUSED_TEMPLATE = {"full": "study_full.html", "closed": "recruitment_closed.html"}


def _open_study(name: str) -> Study:
    study = Study.objects.filter(name=name, open_link=True).first()
    if study is None:
        raise Http404("no open study of this name")
    return study


def _refused(request: HttpRequest, study: Study, refusal: recruitment.JoinRefused,
             problems: list[tuple[str, str]] = ()) -> HttpResponse:
    template = REFUSED_TEMPLATE.get(refusal.reason, "join_refused.html")
    return render(request, TEMPLATE_DIR + template, {
        "study": study, "reason": refusal.reason, "message": refusal.message, "problems": problems,
    }, status=REFUSED_STATUS[refusal.reason])


@never_cache
@require_http_methods(["GET", "POST"])
def join(request: HttpRequest, name: str) -> HttpResponse:
    """An arrival through the open link: the device check (GET), then its participant (POST)."""
    ip = ratelimit.client_ip(request)
    if ratelimit.guesses(ip) >= int(getattr(settings, "CODE_GUESS_LIMIT", ratelimit.DEFAULT_LIMIT)):
        logger.warning("open link: refused %s (over the code-guess limit)", ip)
        return HttpResponse("Too many unknown participant links from your address. Please wait.", status=429,
                            content_type="text/plain; charset=utf-8")
    study = _open_study(name)
    with translation.override(study.language):  # the study's language, not the browser's
        return _join(request, study, ip)


def _join(request: HttpRequest, study: Study, ip: str) -> HttpResponse:
    agent = request.META.get("HTTP_USER_AGENT", "")
    bound = resume.bound_code(request, study)
    try:
        arrival = recruitment.read_id(study, request.GET)
        if recruitment.is_crawler(agent):  # before any lookup: a link previewer resumes nothing
            problems = recruitment.device_problems({}, agent)
            return _refused(request, study, recruitment.JoinRefused("device", problems[0][1]), problems)
        found = recruitment.existing(study, arrival.external_id)
        if found is not None:  # the same id again: its participant with the credential, no device check needed
            participant = recruitment.arrive(study, arrival, bound)
            return resume.bind(redirect("study:participant", code=participant.code), participant)
        recruitment.check_open(study)  # closed to new arrivals: no device check for a new id
        if request.method == "GET":
            return render(request, TEMPLATE_DIR + "join_check.html", {
                "study": study, "min_width": protocol.MIN_WINDOW[0], "min_height": protocol.MIN_WINDOW[1]})
        problems = recruitment.device_problems(request.POST, agent)
        if problems:
            logger.info("open link %s: device check failed (%s)", study.name, ", ".join(c for c, _ in problems))
            return _refused(request, study, recruitment.JoinRefused("device", problems[0][1]), problems)
        participant = recruitment.arrive(study, arrival, bound)
    except recruitment.JoinRefused as refusal:
        if refusal.reason == "started":
            # An id looked up without its credential: counted as an unknown code is, so ids
            # cannot be counted through from one address. The id itself stays out of the log.
            count = ratelimit.record_miss(ip)
            logger.warning("open link %s: a started id without its resume credential from %s (%d in window)",
                           study.name, ip, count)
        return _refused(request, study, refusal)
    return resume.bind(redirect("study:participant", code=participant.code), participant)


@login_required
@require_http_methods(["GET", "POST"])
def online_settings(request: HttpRequest, name: str) -> HttpResponse:
    study = owned_study(request, name)
    form = OnlineSettingsForm(request.POST or None, instance=study)
    if request.method == "POST" and form.is_valid() and form.save_or_refuse():
        if study.open_link:
            recruitment.ensure_slots(study)  # before the first arrivals race for it
        messages.success(request, f"Online settings of {study.name} saved.")
        return redirect("experimenter:online_settings", name=study.name)
    return render(request, "study/experimenter/online_settings.html", {
        "study": study, "form": form, "slots": recruitment.slots(study),
        "join_url": request.build_absolute_uri(f"/s/{study.name}/join/"),
    }, status=400 if form.errors else 200)
