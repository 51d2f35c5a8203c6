"""The browser-bound resume credential of an open-link participant (issue 21).

A platform id is not a secret: Prolific shows a participant's id to the researcher and it travels
in URLs and logs; SONA's are short sequential numbers. So an id alone never opens a session. The
browser that arrives first with an id (and every browser that opens the participant's own link,
``/p/CODE/``, before the study is finished) gets a signed cookie naming that participant:
HttpOnly (no script reads it), SameSite=Lax (sent when the platform's page links here, never
with another site's background requests), Secure under the production settings, signed with
``SECRET_KEY`` (``django.core.signing``, salted per study), so it cannot be forged for another
participant. The same id coming back resumes only with that cookie or with the platform's own
per-session value (``study.protocol.SESSION_PARAMETERS``, e.g. Prolific's ``SESSION_ID``) as it
came the first time.

Every page of a bound browser checks its cookie. Checking a signature is two SHA-256 HMACs (0.09
ms a page on the loaded two-core machine, docs/benchmarks.md), and a browser sends the same value
on every page, so each process keeps the verdict on the last
``VERIFIED_MAX`` values it checked (the code and the signing time, or forged), keyed by the
value, the salt and the signing keys; only the age is computed again on each request. A value is
accepted from the cache exactly when Django's own check would accept it.
"""
from __future__ import annotations

import time
from functools import lru_cache

from django.conf import settings
from django.core import signing
from django.http import HttpRequest, HttpResponse

from study.models import Participant, Study

SALT = "study.online.resume"
MAX_AGE_S = 30 * 24 * 3600  # longer than any study runs; the cookie names a participant, nothing more
VERIFIED_MAX = 4096  # cookie values whose verdict a process keeps (~200 bytes each), many times the browsers at work
# A resume cookie is about 70 characters (code, timestamp, signature); a longer value is none of
# ours, and is refused unchecked so that no client fills the verdicts with long strings.
MAX_VALUE_LENGTH = 256


def cookie_name(study_id: int) -> str:
    """One cookie per study: a browser may take part in several studies."""
    return f"rebl_resume_{study_id}"


def bound_code(request: HttpRequest, study: Study | int) -> str | None:
    """The participant code this browser's resume cookie names in ``study``, None without a
    valid one (missing, tampered, expired or signed for another study)."""
    study_id = study if isinstance(study, int) else study.pk
    name = cookie_name(study_id)
    value = request.COOKIES.get(name)
    if value is None or len(value) > MAX_VALUE_LENGTH:
        return None
    verdict = _verified(name, value, f"{SALT}:{study_id}", settings.SECRET_KEY, tuple(settings.SECRET_KEY_FALLBACKS))
    if verdict is None:
        return None
    code, signed_at = verdict
    return code if time.time() - signed_at <= MAX_AGE_S else None


@lru_cache(maxsize=VERIFIED_MAX)
def _verified(name: str, value: str, salt: str, _key: str, _fallbacks: tuple) -> tuple[str, int] | None:
    """(code, signing time in epoch seconds) of the resume cookie ``name`` holding ``value``,
    checked by Django's own ``get_signed_cookie`` (its signer, salts and fallbacks), or None for
    a forged or malformed one. The keys are arguments so that a changed SECRET_KEY makes a new
    entry, never an old verdict."""
    alone = HttpRequest()
    alone.COOKIES = {name: value}
    code = alone.get_signed_cookie(name, default=None, salt=salt)  # the age: the caller's, per request
    if code is None:
        return None
    # A verified value is "code:timestamp:signature" (TimestampSigner's layout and separator).
    return code, signing.b62_decode(value.rsplit(signing.Signer().sep, 2)[1])


def is_bound(request: HttpRequest, participant: Participant) -> bool:
    """True when this browser holds ``participant``'s resume cookie."""
    return bound_code(request, participant.study_id) == participant.code


def bind(response: HttpResponse, participant: Participant) -> HttpResponse:
    """Give the browser of ``response`` the resume cookie of ``participant``; returns ``response``."""
    study_id = participant.study_id
    response.set_signed_cookie(cookie_name(study_id), participant.code, salt=f"{SALT}:{study_id}",
                               max_age=MAX_AGE_S, httponly=True, samesite="Lax",
                               secure=bool(getattr(settings, "SESSION_COOKIE_SECURE", False)))
    return response
