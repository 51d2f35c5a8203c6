"""The site's own pages: the landing page at ``/`` and the favicon browsers ask for."""
from __future__ import annotations

from django.http import HttpRequest, HttpResponse
from django.shortcuts import redirect, render
from django.templatetags.static import static
from django.views.decorators.http import require_GET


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
