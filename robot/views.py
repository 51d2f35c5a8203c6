"""Pages of the robot layer: the bare virtual Pepper, the experimenter's viewer (designed and
generated animations, filtered, played, looped, two side by side) and the twin view (the lab
robot's posture and eyes, live)."""
from __future__ import annotations

import threading

from django.contrib.auth.decorators import login_required
from django.http import Http404, HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import render
from django.urls import reverse
from django.views.decorators.cache import never_cache

from generator.animation import AnimationError
from robot import connect
from robot.base import Robot, RobotError
from robot.catalogue import FILTERS, CatalogueError, filter_choices, find_animation, library_choices, list_animations

TWIN_TIMEOUT = 1.0  # seconds: the twin view polls often, a slow robot must not hold a worker
_twins: dict[str, Robot] = {}
_twins_lock = threading.Lock()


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
    """One animation in the generator's JSON format (what VirtualPepper.load takes)."""
    try:
        return JsonResponse(find_animation(animation_id, _library(request)).to_dict())
    except (CatalogueError, AnimationError) as exc:
        raise Http404(str(exc)) from None


def _twin_addresses() -> list[str]:
    """The robots the twin view may show: the virtual one and every study's robot (the server
    connects only to addresses an experimenter configured)."""
    addresses = ["virtual"]
    try:
        from study.models import Study

        addresses += sorted(set(Study.objects.values_list("robot_address", flat=True)) - {"virtual"})
    except Exception:  # the study app or its table is not there yet
        pass
    return addresses


def _twin_robot(address: str) -> Robot:
    with _twins_lock:
        if address not in _twins:
            options = {} if address == "virtual" else {"connect_timeout": TWIN_TIMEOUT, "call_timeout": TWIN_TIMEOUT}
            _twins[address] = connect(address, **options)
        return _twins[address]


@login_required
def twin(request: HttpRequest) -> HttpResponse:
    """The digital twin: a virtual Pepper mirroring a robot's posture and eye LEDs."""
    addresses = _twin_addresses()
    address = request.GET.get("robot") or (addresses[-1] if addresses else "virtual")
    if address not in addresses:
        raise Http404(f"no study uses the robot {address!r}")
    return render(request, "robot/twin.html", {"addresses": addresses, "address": address,
                                               "state_url": reverse("robot:twin_state")})


@never_cache
@login_required
def twin_state(request: HttpRequest) -> JsonResponse:
    """``{"robot", "connected", "playing", "detail", "posture", "leds"}`` of one robot, now."""
    address = request.GET.get("robot", "virtual")
    if address not in _twin_addresses():
        raise Http404(f"no study uses the robot {address!r}")
    try:
        status = _twin_robot(address).status()
    except RobotError as exc:
        return JsonResponse({"robot": address, "connected": False, "detail": str(exc)})
    return JsonResponse(status.to_dict())
