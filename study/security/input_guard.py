"""Input no page can store or look up: NUL bytes and deeply nested JSON, refused with 400.

PostgreSQL cannot hold a NUL character in text (psycopg raises on a query that carries one), so a
NUL in a path, a query or form parameter, a cookie or a JSON body would reach the database as a
500 there and as a 404 on SQLite. JSON nested deeper than any request of the site makes
``json.loads`` recurse (a 100,000-deep array raises RecursionError). The middleware refuses
both before any view runs, the same on every database, with a message naming what was wrong.
"""
from __future__ import annotations

import json
from collections.abc import Callable

from django.http import HttpRequest, HttpResponse, JsonResponse

# The site's JSON bodies are flat objects with one nested object (a play's "ended"): depth 2.
MAX_JSON_DEPTH = 8
NUL = "\x00"
FORM_TYPES = ("application/x-www-form-urlencoded", "multipart/form-data")


class InputRefused(ValueError):
    """What was wrong with a request's input, in words for the client."""


def json_depth(value) -> int:
    """How deeply ``value`` (parsed JSON) nests arrays and objects; without recursion."""
    depth, stack = 0, [(value, 1)]
    while stack:
        node, level = stack.pop()
        if isinstance(node, (list, dict)):
            depth = max(depth, level)
            stack.extend((child, level + 1) for child in (node.values() if isinstance(node, dict) else node))
    return depth


def _nul_in_json(value) -> str | None:
    """The first string (key or value) of parsed JSON holding a NUL, as a path like ``reason``."""
    stack = [(value, "")]
    while stack:
        node, where = stack.pop()
        if isinstance(node, str) and NUL in node:
            return where or "(the body)"
        if isinstance(node, dict):
            for key, child in node.items():
                if NUL in key:
                    return f"a key of {where or 'the body'}"
                stack.append((child, f"{where}.{key}" if where else key))
        elif isinstance(node, list):
            stack.extend((child, f"{where}[{i}]") for i, child in enumerate(node))
    return None


def check_json_body(body: bytes) -> None:
    """Refuse a JSON body nested deeper than MAX_JSON_DEPTH or holding a NUL; a body that is not
    JSON at all is left to the view (which says so)."""
    try:
        value = json.loads(body)
    except RecursionError:
        raise InputRefused(f"the JSON body is nested too deeply (at most {MAX_JSON_DEPTH} levels)") from None
    except ValueError:  # not JSON (or not UTF-8): the view answers that
        return
    if json_depth(value) > MAX_JSON_DEPTH:
        raise InputRefused(f"the JSON body is nested too deeply (at most {MAX_JSON_DEPTH} levels)")
    where = _nul_in_json(value)
    if where is not None:
        raise InputRefused(f"the JSON body holds a NUL character in {where}")


def _shown(name: str) -> str:
    return name.replace(NUL, "\\0")


def check_request(request: HttpRequest) -> None:
    """Raise InputRefused naming the first NUL or over-deep JSON in ``request``."""
    if NUL in request.path:
        raise InputRefused("the address holds a NUL character")
    for kind, data in (("query parameter", request.GET), ("cookie", request.COOKIES)):
        for key, values in (data.lists() if hasattr(data, "lists") else ((k, [v]) for k, v in data.items())):
            if NUL in key or any(NUL in v for v in values):
                raise InputRefused(f"the {kind} {_shown(key)!r} holds a NUL character")
    if request.method in ("GET", "HEAD", "OPTIONS"):
        return
    content_type = request.content_type or ""
    if content_type in FORM_TYPES:
        for key, values in request.POST.lists():
            if NUL in key or any(NUL in v for v in values):
                raise InputRefused(f"the field {_shown(key)!r} holds a NUL character")
    elif request.body:
        if b"\x00" in request.body:
            raise InputRefused("the request body holds a NUL byte")
        check_json_body(request.body)


class InputGuardMiddleware:
    """Answers 400 with the reason (JSON for a JSON request, else plain text) to a request
    ``check_request`` refuses, and gives a wrong method's 405 its reason."""

    def __init__(self, get_response: Callable[[HttpRequest], HttpResponse]) -> None:
        self.get_response = get_response

    def __call__(self, request: HttpRequest) -> HttpResponse:
        try:
            check_request(request)
        except InputRefused as exc:
            message = f"Refused: {exc}."
            if (request.content_type or "").endswith("json") or request.path.endswith(".json"):
                return JsonResponse({"error": message}, status=400)
            return HttpResponse(message, status=400, content_type="text/plain; charset=utf-8")
        response = self.get_response(request)
        if response.status_code == 405 and not response.content:
            # Django's require_http_methods answers a wrong method with an empty body: say why.
            response.content = (f"Refused: {request.method} is not accepted here "
                                f"(allowed: {response.get('Allow', 'none')}).").encode()
            response["Content-Type"] = "text/plain; charset=utf-8"
        return response
