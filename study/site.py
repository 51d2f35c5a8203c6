"""The site's own pages: the landing page at ``/``, the favicon browsers ask for, and the error
pages every visitor can reach (400, 403, 404, 410, 429, 500).

A participant never sees a technical page: the error pages look like the participant pages and
speak the language of the study the address belongs to (a participant link's or an open link's),
else the browser's if the site has it (English or German). Django shows them for its own errors
(``config.urls``' handlers, ``CSRF_FAILURE_VIEW``); the participant views use
:func:`error_response` for theirs. The 500 page reads nothing from the database, which may be
what failed.
"""
from __future__ import annotations

import re

from django.conf import settings
from django.http import HttpRequest, HttpResponse
from django.shortcuts import redirect, render
from django.template import loader
from django.templatetags.static import static
from django.utils import translation
from django.utils.translation import gettext_lazy as _
from django.views.decorators.http import require_GET

ERROR_TEMPLATE = "site/error.html"
# status -> (heading, what to do); the participant's words, translated in locale/.
ERRORS = {
    400: (_("This request could not be understood"),
          _("Please go back to the page you came from and try again. If it happens again, contact the "
            "experimenter who gave you the link.")),
    403: (_("This page is not available"),
          _("Your browser was refused this page. If you were answering a study, go back to the link you were "
            "given and reload it; your answers so far are kept.")),
    404: (_("This page does not exist"),
          _("Please check the link you were given: it may be mistyped, incomplete or no longer valid. If it "
            "came from a study, contact the experimenter who gave it to you.")),
    410: (_("This link is no longer valid"),
          _("The study behind this link has ended or given your place to someone else. Thank you for your "
            "interest.")),
    429: (_("Too many attempts"),
          _("Too many unknown links were tried from your address. Please wait a few minutes and check the "
            "link you were given.")),
    500: (_("Something went wrong on our side"),
          _("Your answers so far are saved. Please reload the page in a minute; if it happens again, contact "
            "the experimenter who gave you the link.")),
}
_STUDY_PATH = re.compile(r"^/(?:p/(?P<code>[^/\x00]{1,64})|s/(?P<name>[-\w]{1,100}))/")


def page_language(request: HttpRequest, use_database: bool = True) -> str:
    """The language of the study that ``request``'s address belongs to, else the browser's
    preferred one among the site's languages."""
    if use_database:
        match = _STUDY_PATH.match(request.path)
        try:
            language = _study_language(match) if match else None
        except Exception:  # noqa: BLE001 (an error page must render whatever the database does)
            language = None
        if language:
            return language
    return translation.get_language_from_request(request) or settings.LANGUAGE_CODE


def _study_language(match: re.Match) -> str | None:
    from study.models import Participant, Study
    from study.wording.texts import language_of

    if match["code"]:
        participant = Participant.objects.select_related("study").filter(code=match["code"]).first()
        return language_of(participant) if participant else None
    study = Study.objects.filter(name=match["name"], open_link=True).only("language").first()
    return study.language if study else None


def error_response(request: HttpRequest, status: int, *, language: str | None = None,
                   use_database: bool = True) -> HttpResponse:
    """The styled error page for ``status``, in ``language`` (default: :func:`page_language`)."""
    heading, text = ERRORS[status]
    with translation.override(language or page_language(request, use_database)):
        body = loader.render_to_string(ERROR_TEMPLATE, {"status": status, "heading": heading, "text": text, "step": {"kind": "error"}},
                                       request=request if use_database else None)
    return HttpResponse(body, status=status)


def bad_request(request: HttpRequest, exception: Exception | None = None) -> HttpResponse:
    return error_response(request, 400)


def permission_denied(request: HttpRequest, exception: Exception | None = None) -> HttpResponse:
    return error_response(request, 403)


def csrf_failure(request: HttpRequest, reason: str = "") -> HttpResponse:
    """CSRF_FAILURE_VIEW: an expired form (a tab left open for a day) gets the study's 403 page."""
    return error_response(request, 403)


def page_not_found(request: HttpRequest, exception: Exception | None = None) -> HttpResponse:
    return error_response(request, 404)


def server_error(request: HttpRequest) -> HttpResponse:
    return error_response(request, 500, use_database=False)


@require_GET
def landing(request: HttpRequest) -> HttpResponse:
    """What this is, the experimenter login, and where participants go."""
    return render(request, "site/landing.html")


@require_GET
def favicon(request: HttpRequest) -> HttpResponse:
    """Browsers ask for /favicon.ico on every page that names no icon (the participant pages
    among them): send them to the SVG that WhiteNoise serves with the other static files (its
    hashed name is looked up per request, since the manifest exists only after collectstatic)."""
    return redirect(static("site/favicon.svg"))
