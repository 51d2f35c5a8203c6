"""Login throttling for ``/experimenter/login/`` and ``/admin/login/`` (issues 13 and 21), by django-axes.

Two limits, so that a person at a new address can still log in while an attacker hammers the
name (issue 21: 10 wrong passwords from anywhere used to lock the account out for everyone):

- **a (username, address) pair** (axes' combined ``AXES_LOCKOUT_PARAMETERS``): after
  ``LOGIN_FAILURE_LIMIT`` failures of one username from one address, that pair answers 429 with
  a lockout page, even for the right password, for ``LOGIN_LOCKOUT_MINUTES`` (not renewed by
  attempts during the lockout; ``manage.py axes_reset`` lifts it). The same name from another
  address, and other names from this address, are not locked;
- **a slower back-off per username**: once a username has ``LOGIN_USERNAME_FAILURE_LIMIT``
  failures within the lockout window from all addresses together (a guesser spread over many
  addresses), it is checked at most once per ``LOGIN_USERNAME_BACKOFF_SECONDS``; an attempt sooner
  answers 429 saying how long to wait, and its password is not checked. Nothing is locked: the
  right password gets in at the next free moment. An address with ``LOGIN_ADDRESS_FAILURE_LIMIT``
  failures over all usernames (spraying names from one address) gets the same back-off.

A successful login clears that pair's count. Each lockout is logged on ``study.security`` with
the address and the username tried.

The client's address is ``study.security.ratelimit.client_ip`` (``client_address``): ``REMOTE_ADDR``, or the proxy's
``X-Forwarded-For`` entry when ``CODE_GUESS_PROXY_HOPS`` (or ``BEHIND_PROXY``, ``config.proxy``) says
how many trusted proxies set it.
"""
from __future__ import annotations

import hashlib
import ipaddress
import logging
from datetime import timedelta

from axes.backends import AxesStandaloneBackend
from axes.exceptions import AxesBackendPermissionDenied
from axes.helpers import get_cool_off
from axes.models import AccessAttempt
from axes.signals import user_locked_out
from django.conf import settings
from django.core.cache import cache
from django.db.models import Sum
from django.dispatch import receiver
from django.utils import timezone

from study.security.ratelimit import client_ip

logger = logging.getLogger("study.security")


def client_address(request) -> str | None:
    """The client's IP address as ``study.security.ratelimit.client_ip`` finds it, or None when that is not
    an IP address (no REMOTE_ADDR, as in a test's ``force_login``): axes stores it in an IP column,
    which PostgreSQL checks."""
    ip = client_ip(request)
    try:
        return str(ipaddress.ip_address(ip))
    except ValueError:
        return None


class LoginThrottleBackend(AxesStandaloneBackend):
    """Axes' check before the password backend, for logins that come with a request (every web
    login does). ``authenticate()`` without a request (a script, a test) is not a login attempt
    from a client and is passed on to the next backend unthrottled."""

    def authenticate(self, request, username=None, password=None, **kwargs):
        if request is None:
            return None
        super().authenticate(request, username=username, password=password, **kwargs)  # the pair's lockout
        wait = backoff(request, username)
        if wait:
            # As axes does for a lockout: the flag makes AxesMiddleware answer with the lockout
            # page (which says how long to wait), and keeps the refused attempt from counting.
            request.axes_locked_out = True
            request.login_backoff_seconds = wait
            logger.warning("login back-off: username %r from %s refused for %d s", username, client_address(request), wait)
            raise AxesBackendPermissionDenied("the username or the address is in its back-off")
        return None


def failures(**match) -> int:
    """Failed logins within the lockout window of the axes rows matching ``match``
    (``username=...`` from every address, or ``ip_address=...`` for every username)."""
    since = timezone.now() - (get_cool_off() or timedelta(0))
    total = AccessAttempt.objects.filter(attempt_time__gte=since, **match).aggregate(n=Sum("failures_since_start"))["n"]
    return int(total or 0)


def _slot(kind: str, value: str, spacing: int) -> int:
    """0 when the back-off slot of ``value`` was free (it is taken now, for ``spacing`` s), else ``spacing``."""
    key = f"study:login-backoff:{kind}:" + hashlib.sha256(value.encode()).hexdigest()
    # cache.add is atomic: of simultaneous attempts one takes the slot, the others wait.
    return 0 if cache.add(key, 1, timeout=spacing) else spacing


def backoff(request, username: str | None) -> int:
    """0 when this attempt may be checked now; else the seconds to wait. A username with
    ``LOGIN_USERNAME_FAILURE_LIMIT`` failures from all addresses, or an address with
    ``LOGIN_ADDRESS_FAILURE_LIMIT`` failures over all usernames (a guesser spraying names), is
    checked at most once per ``LOGIN_USERNAME_BACKOFF_SECONDS``; below those nothing is slowed."""
    spacing = int(settings.LOGIN_USERNAME_BACKOFF_SECONDS)
    if username and failures(username=username) >= int(settings.LOGIN_USERNAME_FAILURE_LIMIT):
        if _slot("username", username, spacing):
            return spacing
    address = client_address(request)
    if address and failures(ip_address=address) >= int(settings.LOGIN_ADDRESS_FAILURE_LIMIT):
        if _slot("address", address, spacing):
            return spacing
    return 0


@receiver(user_locked_out)
def log_lockout(sender, request, username, ip_address, **kwargs) -> None:
    path = getattr(request, "path", "")
    logger.warning("login locked out: username %r from %s at %s (too many failed logins)", username, ip_address, path)
