"""Login throttling for ``/experimenter/login/`` and ``/admin/login/`` (issue 13), by django-axes.

Failed logins are counted per account and per client address (``AXES_LOCKOUT_PARAMETERS``); when
either reaches ``LOGIN_FAILURE_LIMIT`` failures the login answers 429 with a lockout page, even for
the right password, until ``LOGIN_LOCKOUT_MINUTES`` have passed (or ``manage.py axes_reset``). A
successful login clears that account's and address's count. Each lockout is logged on
``study.security`` with the address and the username tried.

The client's address is ``study.security.ratelimit.client_ip`` (``client_address``): ``REMOTE_ADDR``, or the proxy's
``X-Forwarded-For`` entry only when ``CODE_GUESS_PROXY_HOPS`` says how many trusted proxies set it.
"""
from __future__ import annotations

import ipaddress
import logging

from axes.backends import AxesStandaloneBackend
from axes.signals import user_locked_out
from django.dispatch import receiver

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
        return super().authenticate(request, username=username, password=password, **kwargs)


@receiver(user_locked_out)
def log_lockout(sender, request, username, ip_address, **kwargs) -> None:
    path = getattr(request, "path", "")
    logger.warning("login locked out: username %r from %s at %s (too many failed logins)", username, ip_address, path)
