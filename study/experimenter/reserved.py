"""Study names that would shadow a route: a study's pages live at /experimenter/<name>/, so a
study named like a fixed segment there (``new``, ``login``, ``logout``) could never be reached.

The names are read from the URL configuration itself, so a route added later is covered too.
"""
from __future__ import annotations

from functools import cache

from django.urls import URLPattern, URLResolver, get_resolver

EXPERIMENTER_PREFIX = "experimenter/"


def _walk(patterns, prefix: str = ""):
    """Every route's full pattern text (regex or path syntax), depth first."""
    for p in patterns:
        text = prefix + str(p.pattern)
        if isinstance(p, URLResolver):
            yield from _walk(p.url_patterns, text)
        elif isinstance(p, URLPattern):
            yield text


@cache
def reserved_study_names() -> frozenset[str]:
    """The first path segments under /experimenter/ that are literal (not ``<name>``)."""
    names = set()
    for route in _walk(get_resolver().url_patterns):
        route = route.lstrip("^")
        if not route.startswith(EXPERIMENTER_PREFIX):
            continue
        segment = route[len(EXPERIMENTER_PREFIX):].split("/", 1)[0]
        if segment and "<" not in segment and "(" not in segment:
            names.add(segment.rstrip("$"))
    return frozenset(names)
