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
"""
from __future__ import annotations

from django.conf import settings
from django.http import HttpRequest, HttpResponse

from study.models import Participant, Study

SALT = "study.online.resume"
MAX_AGE_S = 30 * 24 * 3600  # longer than any study runs; the cookie names a participant, nothing more


def cookie_name(study_id: int) -> str:
    """One cookie per study: a browser may take part in several studies."""
    return f"rebl_resume_{study_id}"


def bound_code(request: HttpRequest, study: Study | int) -> str | None:
    """The participant code this browser's resume cookie names in ``study``, None without a
    valid one (missing, tampered, expired or signed for another study)."""
    study_id = study if isinstance(study, int) else study.pk
    name = cookie_name(study_id)
    if name not in request.COOKIES:
        return None
    return request.get_signed_cookie(name, default=None, salt=f"{SALT}:{study_id}", max_age=MAX_AGE_S)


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
