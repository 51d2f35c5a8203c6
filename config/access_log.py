"""gunicorn's access log without the recruiting platforms' ids (issue 21).

An open-link arrival's URL carries the participant's platform id (``PROLIFIC_PID``, SONA's
``id``, MTurk's ``workerId``) and the platform's per-session value (``SESSION_ID``,
``assignmentId``): personal data, and the session value is what lets a returning id resume.
``RedactingLogger`` (``bin/serve`` runs gunicorn with ``config/gunicorn.conf.py``, which names
it) writes every query value of the open link (``/s/NAME/join/``, whatever parameters a study
names) and these parameters' values anywhere else as ``REDACTED``, in every atom of the log line
(request line, query string, Referer, headers). gunicorn has no redaction of its own, so this
is hand-written: a subclass that rewrites the atoms gunicorn formats.
"""
from __future__ import annotations

import re

from gunicorn.glogging import Logger

REDACTED = "REDACTED"
# The presets' parameters (study.protocol.RECRUITMENT_PRESETS; tests/test_access_log.py checks
# that every one is here) and the recruiting platforms' other id parameters.
PLATFORM_PARAMETERS = ("PROLIFIC_PID", "STUDY_ID", "SESSION_ID", "id", "workerId", "assignmentId", "hitId",
                       "survey_code")
_JOIN_QUERY = re.compile(r"(/s/[^/?\s]+/join/?\?)([^\s\"#]*)")
_NAMED = re.compile(r"([?&;](?:%s)=)[^&;\s\"#]*" % "|".join(map(re.escape, PLATFORM_PARAMETERS)))
_VALUE = re.compile(r"=[^&;]*")


def redact(text: str) -> str:
    """``text`` (a request line, URL or query string) with the platform ids' values redacted:
    every value in an open link's query, and the platform parameters' values anywhere."""
    text = _JOIN_QUERY.sub(lambda m: m[1] + _VALUE.sub("=" + REDACTED, m[2]), text)
    text = _NAMED.sub(lambda m: m[1] + REDACTED, text)
    return text


def redact_query_string(query: str, path: str) -> str:
    """A bare query string (no ``?``): all values on the open link's path, else the named ones."""
    return redact(f"{path}?{query}")[len(path) + 1:] if query else query


class RedactingLogger(Logger):
    """gunicorn's logger, its access log atoms redacted (``redact``)."""

    def atoms(self, resp, req, environ, request_time):
        atoms = super().atoms(resp, req, environ, request_time)
        path = environ.get("PATH_INFO") or "/"
        for key, value in atoms.items():
            if not isinstance(value, str) or "=" not in value:
                continue
            if key in ("q", "{query_string}e"):
                atoms[key] = redact_query_string(value, path)
            else:
                atoms[key] = redact(value)
        return atoms
