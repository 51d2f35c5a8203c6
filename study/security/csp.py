"""Content-Security-Policy on every response (issue 13): scripts only from this server or inline
with the response's nonce, nothing from elsewhere, no plugins, no framing.

Django 5.2 has no CSP support of its own (it arrives in 6.0), so this is a small middleware. Each
response gets a fresh nonce (``request.csp_nonce``, in templates ``{{ csp_nonce }}`` through the
context processor), and an inline ``<script>`` runs only if it carries it: an injected script
(were escaping ever to fail) does not. What the pages need, and the policy allows:

- participant pages and the experimenter pages: own scripts and styles; inline ``<style>`` blocks
  and ``style`` attributes ('unsafe-inline' for styles only: no script runs from a style);
- the virtual Pepper: ES modules from ``static/``, a module worker (``worker-src 'self'``) drawing
  with WebGL on an OffscreenCanvas (no CSP directive governs WebGL), ``blob:``/``data:`` images;
- the admin: Django's admin has no inline scripts since 4.1; its styles are files.

``CSP_REPORT_ONLY = True`` sends the policy as ``Content-Security-Policy-Report-Only`` (to try a
change of the pages first).
"""
from __future__ import annotations

import secrets

from django.conf import settings
from django.http import HttpRequest, HttpResponse
from django.utils.functional import SimpleLazyObject

POLICY = (
    "default-src 'self'; script-src 'self' 'nonce-{nonce}'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; font-src 'self' data:; connect-src 'self'; worker-src 'self'; "
    "object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'"
)


class ContentSecurityPolicyMiddleware:
    """Sets ``request.csp_nonce`` and the policy header of every response that has none."""

    def __init__(self, get_response) -> None:
        self.get_response = get_response

    def __call__(self, request: HttpRequest) -> HttpResponse:
        request.csp_nonce = secrets.token_urlsafe(16)
        response = self.get_response(request)
        header = ("Content-Security-Policy-Report-Only" if getattr(settings, "CSP_REPORT_ONLY", False)
                  else "Content-Security-Policy")
        if header not in response:
            response[header] = POLICY.format(nonce=request.csp_nonce)
        return response


def nonce(request: HttpRequest) -> dict:
    """Template context: ``csp_nonce``, the nonce of this response's inline scripts."""
    return {"csp_nonce": SimpleLazyObject(lambda: getattr(request, "csp_nonce", ""))}
