"""Closing recruitment (issue 21): an open link closed to new arrivals lets the ids that have
arrived carry on through it and tells a new id, politely and in the study's language, that
recruitment has ended; the experimenter closes and reopens it on the online settings page."""
from __future__ import annotations

import pytest
from django.test import Client

from study.models import ExternalId, Participant
from study.online import recruitment

pytestmark = pytest.mark.django_db

BROWSER = "Mozilla/5.0 (X11; Linux x86_64) AppleWebKit/537.36 (KHTML, like Gecko) Chrome/131.0 Safari/537.36"
PASSING = {"checked": "1", "webgl2": "true", "module_worker": "true", "width": "1280", "height": "800"}
EARLY, LATE = "5f1e2d3c4b5a697887766554", "0a1b2c3d4e5f60718293a4b5"
SETTINGS = {"participant_cap": 30, "preset": "prolific", "id_parameters": "", "abandon_after_minutes": 120,
            "completion_url": "", "completion_code": "", "attention_checks": 0}


def join(study, pid: str) -> str:
    return f"/s/{study.name}/join/?PROLIFIC_PID={pid}&STUDY_ID=s1&SESSION_ID=x{pid[:6]}"


def enrol(c: Client, study, pid: str):
    """The browser's way in: the device check page, then its posted result."""
    page = c.get(join(study, pid))
    return page if page.status_code != 200 else c.post(join(study, pid), PASSING)


@pytest.fixture
def open_study(study):
    study.open_link, study.participant_cap = True, 30
    study.save()
    return study


def close(study) -> None:
    study.open_link_closed = True
    study.save()


def test_a_closed_link_lets_arrived_participants_carry_on(open_study):
    """An id that arrived before the link was closed comes back through the same link and
    lands on its own participant's page, as before closing."""
    browser = Client(HTTP_USER_AGENT=BROWSER)
    first = enrol(browser, open_study, EARLY)
    assert first.status_code == 302
    close(open_study)
    again = browser.get(join(open_study, EARLY))
    assert again.status_code == 302 and again["Location"] == first["Location"]
    code = first["Location"].split("/")[2]
    assert browser.get(f"/p/{code}/").status_code == 200


def test_a_closed_link_tells_a_new_arrival_politely_and_enrols_nobody(open_study):
    """A new id at a closed link gets the "recruitment has ended" page (403, no device check),
    also when it posts a passing device check directly; no participant and no id are stored."""
    close(open_study)
    browser = Client(HTTP_USER_AGENT=BROWSER)
    page = browser.get(join(open_study, LATE))
    text = page.content.decode()
    assert page.status_code == 403 and 'data-testid="recruitment-closed"' in text
    assert "Recruitment has ended" in text and "device" not in page.templates[0].name
    posted = browser.post(join(open_study, LATE), PASSING)
    assert posted.status_code == 403 and b"Recruitment has ended" in posted.content
    assert not Participant.objects.filter(study=open_study).exists()
    assert not ExternalId.objects.filter(study=open_study).exists()
    with pytest.raises(recruitment.JoinRefused) as refused:
        recruitment.arrive(open_study, recruitment.Arrival("PROLIFIC_PID", LATE, {}))
    assert refused.value.reason == "closed"


def test_the_closed_page_speaks_the_study_language(open_study):
    """A German study's closed link answers in German whatever the browser asks for."""
    open_study.language = "de"
    close(open_study)
    page = Client(HTTP_USER_AGENT=BROWSER, HTTP_ACCEPT_LANGUAGE="en").get(join(open_study, LATE))
    text = page.content.decode()
    assert page.status_code == 403 and 'lang="de"' in text
    assert "Die Rekrutierung ist beendet" in text and "keine neuen Teilnehmenden" in text


def test_the_experimenter_closes_and_reopens_the_link_on_the_online_page(open_study):
    """The online settings page saves "closed to new arrivals" and says the link is closed;
    unticking it reopens the link to new ids."""
    from tests.study.experimenter_helpers import login_client

    owner = login_client(open_study.owner.username)
    url = f"/experimenter/{open_study.name}/online/"
    assert b'name="open_link_closed"' in owner.get(url).content
    assert owner.post(url, {**SETTINGS, "open_link": "on", "open_link_closed": "on"}).status_code == 302
    open_study.refresh_from_db()
    assert open_study.open_link and open_study.open_link_closed
    assert b'id="open-link-closed"' in owner.get(url).content
    assert Client(HTTP_USER_AGENT=BROWSER).get(join(open_study, LATE)).status_code == 403
    assert owner.post(url, {**SETTINGS, "open_link": "on"}).status_code == 302
    open_study.refresh_from_db()
    assert not open_study.open_link_closed
    assert enrol(Client(HTTP_USER_AGENT=BROWSER), open_study, LATE).status_code == 302
    assert Participant.objects.filter(study=open_study).count() == 1


def test_the_archive_records_whether_the_link_was_closed(open_study):
    """The experimenter's archive (its protocol document) says the open link was closed to new
    arrivals."""
    from study.export.archive import protocol_document

    close(open_study)
    assert protocol_document(open_study)["open_link"]["closed_to_new_arrivals"] is True
