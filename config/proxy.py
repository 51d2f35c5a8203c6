"""How many trusted proxies stand in front of the server, from the environment (issue 21).

The client address of the code-guess limit, the id-lookup count and the login throttle is
``REMOTE_ADDR``, or behind proxies the address the outermost trusted proxy saw in
``X-Forwarded-For`` (``study.security.ratelimit.client_ip``). Behind a proxy ``REMOTE_ADDR`` is
the proxy's, the same for every client, so one client over a limit would block everyone.
So ``BEHIND_PROXY=true`` without ``CODE_GUESS_PROXY_HOPS`` takes one hop (the README's
deployment: one nginx in front of gunicorn) and says so in the log when the server starts
(``config/gunicorn.conf.py``). Plain Python, no Django: gunicorn's master reads it too.
"""
from __future__ import annotations

from collections.abc import Mapping

HOPS_VARIABLE = "CODE_GUESS_PROXY_HOPS"
TRUE = {"1", "true", "yes", "on"}


def proxy_hops(environ: Mapping[str, str]) -> tuple[int, str | None]:
    """(trusted proxy hops, a note for the start-up log or None) from ``environ``. Raises
    ValueError naming the variable when its value is not a whole number from 0 to 10."""
    raw = environ.get(HOPS_VARIABLE)
    behind = (environ.get("BEHIND_PROXY") or "").strip().lower() in TRUE
    if raw is None or not raw.strip():
        if behind:
            return 1, (f"BEHIND_PROXY=true and {HOPS_VARIABLE} unset: trusting 1 proxy hop, so the client address "
                       f"is the last X-Forwarded-For entry (the address your proxy saw); set {HOPS_VARIABLE}=N "
                       f"for N proxies in a row, or {HOPS_VARIABLE}=0 to use REMOTE_ADDR")
        return 0, None
    try:
        hops = int(raw.strip())
    except ValueError:
        hops = -1
    if not 0 <= hops <= 10:
        raise ValueError(f"{HOPS_VARIABLE} must be a whole number of trusted proxies from 0 to 10, got {raw!r}")
    return hops, None
