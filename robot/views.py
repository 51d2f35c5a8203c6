"""Pages of the robot layer: the bare virtual Pepper and the experimenter's viewer (designed and
generated animations, filtered, played, looped, two side by side). The twin view needs to know
whose studies use which robot, so it lives in the study app (``study.lab.views``)."""
from __future__ import annotations

from django.contrib.auth.decorators import login_required
from django.http import Http404, HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import render
from django.urls import reverse

from robot.animation import AnimationError
from robot.catalogue import FILTERS, CatalogueError, filter_choices, find_animation, library_choices, list_animations
from robot.safety import UnsafeAnimationError, play_times


def virtual(request: HttpRequest) -> HttpResponse:
    """One virtual Pepper (``?view=free`` for the orbit view); pages and tests drive it as
    ``window.pepper``. ``?animation=ID`` (experimenters only) loads that animation."""
    view = "free" if request.GET.get("view") == "free" else "participant"
    animation = request.GET.get("animation", "")
    url = reverse("robot:animation_json", args=[animation]) if animation and request.user.is_authenticated else None
    return render(request, "robot/virtual.html", {"view": view, "animation_url": url})


def _library(request: HttpRequest) -> int | None:
    """``?library=PK``: the library version whose generated animations to show (default: the one a
    new study gets)."""
    value = request.GET.get("library", "")
    if not value:
        return None
    if not value.isdigit():
        raise Http404(f"library {value!r}: expected a library version number")
    return int(value)


@login_required
def viewer(request: HttpRequest) -> HttpResponse:
    """The experimenter's viewer: the catalogue filtered by kind, v_cond, a_cond and axis."""
    selected = {k: request.GET.get(k, "") for k in FILTERS}
    library = _library(request)
    choices = filter_choices(library)
    json_url = reverse("robot:animation_json", args=["ID"])
    return render(request, "robot/viewer.html", {
        "animations": list_animations(library, **selected),
        "filters": [(k, choices[k], selected[k]) for k in FILTERS],
        "libraries": library_choices(), "library": library,
        "json_url": json_url + (f"?library={library}" if library is not None else ""),
    })


@login_required
def animation_json(request: HttpRequest, animation_id: str) -> JsonResponse:
    """One animation in the generator's JSON format (what VirtualPepper.load takes), with ``times``:
    the robot's timeline (``robot.safety.play_times``), so the viewer shows what a robot plays."""
    try:
        animation = find_animation(animation_id, _library(request))
        data = animation.to_dict()
        data["times"] = [round(float(t), 6) for t in play_times(animation)]
        return JsonResponse(data)
    except (CatalogueError, AnimationError, UnsafeAnimationError) as exc:
        raise Http404(str(exc)) from None
