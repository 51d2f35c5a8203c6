"""The visibility beacon: the participant's page reports when its tab is hidden or shown.

``POST /p/<code>/visibility/`` with ``state=hidden`` (or ``visible``) and the CSRF token, sent by
``study/static/study/visibility_beacon.js`` (``navigator.sendBeacon``, so it gets through even
as the tab goes away). ``hidden`` marks every play of the participant that is running now
``tab_hidden`` (a data-quality flag, ``study.quality``); either state counts as a heartbeat.
"""
from __future__ import annotations

from datetime import timedelta

from django.http import Http404, HttpRequest, HttpResponse, HttpResponseBadRequest
from django.utils import timezone
from django.views.decorators.http import require_POST

from study.models import Participant, Play
from study.security.ratelimit import limit_code_guesses

# A play with no end report is taken as running until its animation's duration plus this margin
# has passed since its start (a closed tab never reports the end) (seconds).
OPEN_PLAY_MARGIN_S = 5.0


def mark_hidden(participant: Participant, now=None) -> int:
    """Mark the participant's running plays as played with the tab hidden; returns how many."""
    now = now or timezone.now()
    running = [
        p.id for p in participant.plays.filter(ended_at__isnull=True, tab_hidden=False).select_related("stimulus")
        if p.started_at + timedelta(seconds=p.stimulus.duration + OPEN_PLAY_MARGIN_S) >= now
    ]
    return Play.objects.filter(id__in=running).update(tab_hidden=True) if running else 0


@require_POST
@limit_code_guesses
def visibility(request: HttpRequest, code: str) -> HttpResponse:
    state = request.POST.get("state", "")
    if state not in ("hidden", "visible"):
        return HttpResponseBadRequest("state must be 'hidden' or 'visible'", content_type="text/plain")
    participant = Participant.objects.filter(code=code).first()
    if participant is None:
        raise Http404("no such participant")
    now = timezone.now()
    if state == "hidden":
        mark_hidden(participant, now)
    Participant.objects.filter(pk=participant.pk).update(last_seen_at=now)
    return HttpResponse(status=204)
