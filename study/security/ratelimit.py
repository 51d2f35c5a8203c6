"""Participant codes cannot be enumerated: unknown codes are counted per client IP and refused.

A participant link carries an unguessable code (``secrets``), but a guesser could still try many.
``limit_code_guesses`` wraps every view that looks a participant up by its code: each lookup of a
code that does not exist (the view raises ``Http404`` or answers 404, and no participant has the
code) counts against the client's IP in Django's cache. A real participant's own 404s (an old
tab asking for a previous trial's animation) do not count: a lab behind one NAT address must not
be locked out by its own participants (issue 13); once an IP has ``CODE_GUESS_LIMIT`` misses within ``CODE_GUESS_WINDOW`` seconds,
its further requests to these views get 429 until the window ends, whatever code they carry.
Every miss and every refusal is logged (logger ``study.security``) with the IP and the code tried.

The cache must be shared by all server processes for the count to hold: production settings use
the file cache on one machine, Redis (``REDIS_URL``) for several; the count is atomic on either
(``study.security.counters``), and a miss past the limit is answered 429 too, so parallel
guesses get at most ``CODE_GUESS_LIMIT`` 404s. Settings: ``CODE_GUESS_LIMIT`` (default 20), ``CODE_GUESS_WINDOW`` (default
600 s), ``CODE_GUESS_PROXY_HOPS`` (default 0: trust ``REMOTE_ADDR``; n: the n-th address from the
right of ``X-Forwarded-For``, as set by n trusted proxies).
"""
from __future__ import annotations

import functools
import logging
from typing import Callable

from django.conf import settings
from django.http import Http404, HttpRequest, HttpResponse
from django.utils.translation import gettext

from study.security import counters

logger = logging.getLogger("study.security")

DEFAULT_LIMIT = 20
DEFAULT_WINDOW = 600  # seconds


def client_ip(request: HttpRequest) -> str:
    """The client's address: ``REMOTE_ADDR``, or behind ``CODE_GUESS_PROXY_HOPS`` trusted proxies
    the address the outermost of them saw (the right-most entries of X-Forwarded-For are theirs)."""
    hops = int(getattr(settings, "CODE_GUESS_PROXY_HOPS", 0))
    if hops > 0:
        forwarded = [a.strip() for a in request.META.get("HTTP_X_FORWARDED_FOR", "").split(",") if a.strip()]
        if len(forwarded) >= hops:
            return forwarded[-hops]
    return request.META.get("REMOTE_ADDR", "unknown")


def _key(ip: str) -> str:
    return f"study:code-guesses:{ip}"


def guesses(ip: str) -> int:
    """Misses counted for ``ip`` in the current window."""
    return counters.count(_key(ip))


def record_miss(ip: str) -> int:
    """Count one unknown code for ``ip``; the window starts at the first miss and lasts
    ``CODE_GUESS_WINDOW`` seconds. Returns the count (atomic: ``study.security.counters``)."""
    return counters.hit(_key(ip), int(getattr(settings, "CODE_GUESS_WINDOW", DEFAULT_WINDOW)))


def _known(code: str) -> bool:
    from study.models import Participant

    return Participant.objects.filter(code=code).exists()


def _count_if_unknown(ip: str, code: str) -> int:
    """After a 404: count and log it if no participant has ``code`` (one query, on 404s only);
    the count, or 0 for a real participant's own 404."""
    if _known(code):
        return 0
    count = record_miss(ip)
    logger.warning("participant code guessing: unknown code %r from %s (%d in window)", code, ip, count)
    return count


def _refusal() -> HttpResponse:
    # No participant is known here, so no study language: the site's default language.
    response = HttpResponse(
        gettext("Too many unknown participant links from your address. Please wait and check the link you were given."),
        status=429, content_type="text/plain; charset=utf-8",
    )
    response["Retry-After"] = str(int(getattr(settings, "CODE_GUESS_WINDOW", DEFAULT_WINDOW)))
    return response


def limit_code_guesses(view: Callable[..., HttpResponse]) -> Callable[..., HttpResponse]:
    """Decorate a view whose URL carries a participant ``code``: count its 404s per IP, refuse
    with 429 (and a ``Retry-After``) once the IP is over the limit."""

    @functools.wraps(view)
    def wrapped(request: HttpRequest, *args, **kwargs) -> HttpResponse:
        ip = client_ip(request)
        code = str(kwargs.get("code", ""))[:64]
        limit = int(getattr(settings, "CODE_GUESS_LIMIT", DEFAULT_LIMIT))
        if guesses(ip) >= limit:
            logger.warning("participant code guessing: refused %s (over %d unknown codes), tried %r", ip, limit, code)
            return _refusal()
        # Parallel guesses all pass the check above at once; the count after a miss is exact,
        # so a miss past the limit is refused too: at most CODE_GUESS_LIMIT 404s in a window.
        try:
            response = view(request, *args, **kwargs)
        except Http404:
            if _count_if_unknown(ip, code) > limit:
                return _refusal()
            raise
        if response.status_code == 404 and _count_if_unknown(ip, code) > limit:
            return _refusal()
        return response

    return wrapped
