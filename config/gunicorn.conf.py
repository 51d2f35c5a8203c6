"""gunicorn's settings beyond bin/serve's command line (``gunicorn -c config/gunicorn.conf.py``):
the access log without platform ids (``config.access_log``) and, at start, what the server takes
the client's address to be behind a proxy (``config.proxy``)."""
import os

from config.proxy import proxy_hops

logger_class = "config.access_log.RedactingLogger"


def on_starting(server) -> None:
    """Log, once in the master, the proxy hops taken by default (BEHIND_PROXY without a count)."""
    _hops, note = proxy_hops(os.environ)
    if note:
        server.log.warning(note)
