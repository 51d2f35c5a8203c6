"""Exit 0 when a PostgreSQL server answers at the URL given, 1 (with the reason on stderr) when
none does. bin/test asks it whether to run its PostgreSQL pass."""
from __future__ import annotations

import sys

import psycopg

CONNECT_TIMEOUT_S = 3


def reachable(url: str) -> str | None:
    """None when a server at ``url`` accepts a connection, else why not."""
    try:
        psycopg.connect(url.replace("postgres://", "postgresql://", 1), connect_timeout=CONNECT_TIMEOUT_S).close()
    except Exception as exc:  # any failure means: no pass on PostgreSQL here
        return str(exc).strip() or type(exc).__name__
    return None


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python bin/pg_reachable.py postgres://USER@HOST:PORT/DB")
    reason = reachable(sys.argv[1])
    if reason is not None:
        print(f"PostgreSQL not reachable at {sys.argv[1]}: {reason}", file=sys.stderr)
        sys.exit(1)
