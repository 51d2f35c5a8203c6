"""Owner scoping of every experimenter page: a study is found among the logged-in experimenter's
own, so another experimenter's study is a 404, the same as one that does not exist."""
from __future__ import annotations

from django.http import HttpRequest
from django.shortcuts import get_object_or_404

from study.models import Study


def owned_study(request: HttpRequest, name: str) -> Study:
    """The study ``name`` if the logged-in experimenter owns it, else 404."""
    return get_object_or_404(Study, name=name, owner=request.user)
