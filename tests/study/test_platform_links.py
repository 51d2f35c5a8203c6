"""The online page prints the open link in each platform's own placeholder syntax, and that link,
filled in as the platform fills it in, joins the study."""
from __future__ import annotations

import html
import re
from urllib.parse import urlsplit

import pytest

from study import protocol
from study.models import ExternalId
from study.online.links import fill_in, platform_link
from tests.study.experimenter_helpers import login_client
from tests.study.test_online import BROWSER, PASSING

pytestmark = pytest.mark.django_db

VALUES = {
    "prolific": {"PROLIFIC_PID": "60f1e2d3c4b5a69788776655", "STUDY_ID": "64a0aa11", "SESSION_ID": "abc123sess"},
    "sona": {"id": "48213"},
    "mturk": {"workerId": "A1B2C3D4E5F6G7", "assignmentId": "3XYZASSIGN", "hitId": "3HIT", "turkSubmitTo": "https://www.mturk.com"},
    "custom": {"pid": "p-0042", "wave": "2"},
}
PRINTED = {
    "prolific": "?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}&SESSION_ID={{%SESSION_ID%}}",
    "sona": "?id=%SURVEY_CODE%",
    "mturk": "",
    "custom": "?pid=PID_VALUE&wave=WAVE_VALUE",
}


def printed_link(client, study) -> str:
    page = client.get(f"/experimenter/{study.name}/online/").content.decode()
    match = re.search(r'<input id="join-url"[^>]* value="([^"]*)"', page)
    assert match, "the online page shows no link to copy"
    assert 'data-copy-target="join-url"' in page  # with its copy button
    return html.unescape(match.group(1))


@pytest.mark.parametrize("platform", sorted(VALUES))
def test_the_printed_link_filled_in_as_the_platform_does_joins_the_study(study, platform):
    """For each platform the page prints its own placeholders (never Python's {NAME}); filled in
    as the platform does, the link passes the device check and gets a participant with that id."""
    study.open_link, study.participant_cap = True, 5
    study.id_parameters = list(protocol.RECRUITMENT_PRESETS.get(platform, ("pid", "wave")))
    study.save()
    experimenter = login_client(study.owner.username)
    printed = printed_link(experimenter, study)
    assert printed.endswith(f"/s/{study.name}/join/{PRINTED[platform]}")
    assert not re.search(r"(?<!\{)\{[A-Za-z_]+\}(?!\})", printed)  # no {NAME} that no platform fills in
    url = fill_in(platform_link(printed.split("?")[0], study.id_parameters), VALUES[platform])
    parts = urlsplit(url)
    from django.test import Client

    participant_browser = Client(HTTP_USER_AGENT=BROWSER)
    path = f"{parts.path}?{parts.query}"
    assert participant_browser.get(path).status_code == 200
    joined = participant_browser.post(path, PASSING)
    assert joined.status_code == 302 and joined["Location"].startswith("/p/")
    first = study.id_parameters[0]
    stored = ExternalId.objects.get(study=study)
    assert (stored.parameter, stored.external_id) == (first, VALUES[platform][first])


def test_fill_in_puts_values_where_the_platform_does():
    """Prolific replaces {{%NAME%}}, SONA %SURVEY_CODE%, MTurk appends its four parameters."""
    base = "https://study.example.org/s/x/join/"
    assert fill_in(platform_link(base, ["PROLIFIC_PID", "STUDY_ID", "SESSION_ID"]), VALUES["prolific"]) == (
        base + "?PROLIFIC_PID=60f1e2d3c4b5a69788776655&STUDY_ID=64a0aa11&SESSION_ID=abc123sess")
    assert fill_in(platform_link(base, ["id"]), {"id": "7"}) == base + "?id=7"
    mturk = fill_in(platform_link(base, ["workerId", "assignmentId"]), VALUES["mturk"])
    assert mturk.startswith(base + "?assignmentId=3XYZASSIGN&hitId=3HIT&turkSubmitTo=") and mturk.endswith("&workerId=A1B2C3D4E5F6G7")
