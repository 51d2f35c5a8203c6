"""Pages of the robot layer: the bare virtual Pepper, the experimenter's viewer, the twin view."""
from __future__ import annotations

from django.http import HttpRequest, HttpResponse
from django.shortcuts import render


def virtual(request: HttpRequest) -> HttpResponse:
    """One virtual Pepper (``?view=free`` for the orbit view, ``?animation=ID`` to load one)."""
    view = "free" if request.GET.get("view") == "free" else "participant"
    return render(request, "robot/virtual.html", {"view": view, "animation_url": None})
