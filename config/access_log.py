"""gunicorn's access log without the recruiting platforms' ids (issue 21).

An open-link arrival's URL carries the participant's platform id (``PROLIFIC_PID``, SONA's
``id``, MTurk's ``workerId``) and the platform's per-session value (``SESSION_ID``,
``assignmentId``): personal data, and the session value is what lets a returning id resume.
``RedactingLogger`` (``bin/serve`` runs gunicorn with ``config/gunicorn.conf.py``, which names
it) writes every query value of the open link (``/s/NAME/join/``, whatever parameters a study
names) and these parameters' values anywhere else as ``REDACTED``, in every atom of the log line
(request line, query string, Referer, headers). gunicorn has no redaction of its own, so this
is hand-written: gunicorn's wrapper of the atoms, redacting each one the line formats.
"""
from __future__ import annotations

import re

from gunicorn.glogging import Logger, SafeAtoms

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


class RedactedAtoms(SafeAtoms):
    """gunicorn's atoms of one access line, each redacted (``redact``) as the log format reads it.
    gunicorn makes an atom of every request and response header and every environ variable
    (about fifty); a line of the default format reads nine, so redacting them all up front cost
    about 40 us of every request (``bench/participant_requests.py --access-log``)."""

    def __getitem__(self, key: str):
        value = super().__getitem__(key)
        if not isinstance(value, str) or "=" not in value:
            return value
        if key == "q" or key.lower() == "{query_string}e":
            return redact_query_string(value, dict.get(self, "U") or "/")
        return redact(value)


class RedactingLogger(Logger):
    """gunicorn's logger, the atoms its access lines read redacted (``RedactedAtoms``)."""

    atoms_wrapper_class = RedactedAtoms
