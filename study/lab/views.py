"""The twin view: a virtual Pepper mirroring the posture and eye LEDs of one of the logged-in
experimenter's robots, live. It lives in the study app because which robots one may see depends on
the studies one owns; the robot layer's own pages (``robot.views``) know nothing of studies.

Only the virtual robot and the robots of the experimenter's own studies are listed or polled;
another address, whoever uses it, is a 404. Every connection is checked against
``ROBOT_ALLOWED_NETWORKS`` first (``study.lab.addresses``), and a robot that cannot be reached is
reported with one generic text (``study.lab.plays.UNREACHABLE``), whatever the network said.
"""
from __future__ import annotations

import logging
import threading

from django.contrib.auth.decorators import login_required
from django.http import Http404, HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import render
from django.urls import reverse
from django.views.decorators.cache import never_cache

from robot import connect
from robot.base import Robot, RobotError
from study.lab.addresses import RobotAddressRefused, resolve_in_time
from study.lab.plays import failure_reason
from study.models import Study

logger = logging.getLogger("study.robot")
TWIN_TIMEOUT = 1.0  # seconds: the twin view polls often, a slow robot must not hold a worker
_twins: dict[str, tuple[str, Robot]] = {}  # address -> (the checked address dialled, the robot)
_twins_lock = threading.Lock()


def twin_addresses(user) -> list[str]:
    """The robots ``user`` may watch: the virtual one and their own studies' robots."""
    own = set(Study.objects.filter(owner=user).values_list("robot_address", flat=True)) - {"virtual"}
    return ["virtual", *sorted(own)]


def _twin_robot(address: str) -> Robot:
    # RobotAddressRefused before any connection, as late as a connect that fails
    target = resolve_in_time(address, TWIN_TIMEOUT)
    with _twins_lock:
        if address not in _twins or _twins[address][0] != target:
            options = {} if target == "virtual" else {"connect_timeout": TWIN_TIMEOUT, "call_timeout": TWIN_TIMEOUT}
            _twins[address] = (target, connect(target, **options))
        return _twins[address][1]


def _owned_address(request: HttpRequest, address: str) -> str:
    if address not in twin_addresses(request.user):
        raise Http404("none of your studies uses this robot")
    return address


@login_required
def twin(request: HttpRequest) -> HttpResponse:
    """The digital twin page: pick one of one's robots, watch it."""
    addresses = twin_addresses(request.user)
    address = _owned_address(request, request.GET.get("robot") or addresses[-1])
    return render(request, "robot/twin.html", {"addresses": addresses, "address": address,
                                               "state_url": reverse("lab_robot:twin_state")})


@never_cache
@login_required
def twin_state(request: HttpRequest) -> JsonResponse:
    """``{"robot", "connected", "playing", "detail", "posture", "leds"}`` of one of one's robots, now."""
    address = _owned_address(request, request.GET.get("robot", "virtual"))
    try:
        status = _twin_robot(address).status()
    except (RobotError, RobotAddressRefused) as exc:
        logger.info("twin view: robot %s not reachable: %s", address, exc)
        return JsonResponse({"robot": address, "connected": False, "detail": failure_reason(exc)})
    if not status.connected:
        logger.info("twin view: robot %s not connected: %s", address, status.detail)
        return JsonResponse({"robot": address, "connected": False, "playing": False, "detail": failure_reason(RobotError())})
    return JsonResponse({**status.to_dict(), "robot": address})
