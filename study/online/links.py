"""The open link as each recruiting platform wants it pasted, and filled in as it fills it in.

Each platform has its own placeholder syntax for the values it puts into a study's link:
- Prolific: ``{{%PROLIFIC_PID%}}``, ``{{%STUDY_ID%}}``, ``{{%SESSION_ID%}}`` (its study URL field);
- SONA: ``%SURVEY_CODE%`` (the participant's survey code, the study's ``id`` parameter);
- MTurk (an ExternalQuestion): no placeholders; MTurk appends ``assignmentId``, ``hitId``,
  ``turkSubmitTo`` and ``workerId`` to the link itself.
A custom platform's syntax is unknown: its link shows ``NAME=VALUE`` for the experimenter to
replace with that platform's placeholder.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from urllib.parse import urlencode

from study import protocol

SONA_PLACEHOLDERS = {"id": "%SURVEY_CODE%"}
MTURK_APPENDS = ("assignmentId", "hitId", "turkSubmitTo", "workerId")


@dataclass(frozen=True)
class PlatformLink:
    platform: str  # a key of protocol.RECRUITMENT_PRESETS, or "custom"
    url: str       # the link to paste into the platform
    note: str      # where to paste it, in the platform's own terms


def platform_of(id_parameters: list[str]) -> str:
    """The preset whose parameters these are, else ``"custom"``."""
    return next((name for name, names in protocol.RECRUITMENT_PRESETS.items() if list(names) == list(id_parameters)),
                "custom")


def platform_link(join_url: str, id_parameters: list[str]) -> PlatformLink:
    """The open link ``join_url`` with the placeholders of the platform named by ``id_parameters``."""
    platform = platform_of(id_parameters)
    if platform == "prolific":
        query = "&".join(f"{p}={{{{%{p}%}}}}" for p in id_parameters)
        return PlatformLink(platform, f"{join_url}?{query}",
                            "Prolific: paste it as the study URL, with 'URL parameters' chosen; Prolific fills in "
                            "the {{%...%}} values.")
    if platform == "sona":
        query = "&".join(f"{p}={SONA_PLACEHOLDERS[p]}" for p in id_parameters)
        return PlatformLink(platform, f"{join_url}?{query}",
                            "SONA: paste it as the study URL of an online external study; SONA replaces "
                            "%SURVEY_CODE% with the participant's code.")
    if platform == "mturk":
        return PlatformLink(platform, join_url,
                            "MTurk: use it as the ExternalQuestion's URL; MTurk adds workerId and assignmentId "
                            "(a HIT preview has no workerId and is asked to accept the HIT first).")
    query = "&".join(f"{p}={p.upper()}_VALUE" for p in id_parameters)
    return PlatformLink(platform, f"{join_url}?{query}",
                        "Replace each ..._VALUE with your platform's placeholder for that value.")


def fill_in(link: PlatformLink, values: dict[str, str]) -> str:
    """The URL a participant opens: ``link`` with ``values`` put in as its platform does."""
    url = link.url
    if link.platform == "prolific":
        return re.sub(r"\{\{%(\w+)%\}\}", lambda m: values[m.group(1)], url)
    if link.platform == "sona":
        return url.replace("%SURVEY_CODE%", values["id"])
    if link.platform == "mturk":
        appended = {name: values.get(name, "") for name in MTURK_APPENDS}
        return f"{url}{'&' if '?' in url else '?'}{urlencode(appended)}"
    return re.sub(r"(\w+)=\w+_VALUE", lambda m: f"{m.group(1)}={values[m.group(1)]}", url)
