"""A platform id alone never opens a session (issue 21): the resume cookie of the arriving
browser, Prolific's SESSION_ID, the "started already" page, the per-address count of id
lookups, the personal link, and the completion code shown only to the participant's browser."""
from __future__ import annotations

import pytest
from django.core import signing
from django.test import Client

from study import protocol
from study.models import ExternalId, Participant
from study.online import resume
from study.security import ratelimit
from tests.study.helpers import run_to, url
from tests.study.test_online import BROWSER, PASSING, PID, arrive, client, code_of, join_url

pytestmark = pytest.mark.django_db


@pytest.fixture(autouse=True)
def fresh_limits():
    """Each test counts from zero and leaves no count behind (the test cache is per process)."""
    from django.core.cache import cache

    cache.clear()
    yield
    cache.clear()


@pytest.fixture
def open_study(study):
    study.open_link, study.participant_cap = True, 10
    study.save()
    return study


def assert_started_page(response, participant: Participant) -> None:
    """The "started already" answer: 409, no redirect, nothing of the participant's session."""
    body = response.content.decode()
    assert response.status_code == 409, body[:500]
    assert "Location" not in response.headers
    assert participant.code not in body and participant.completion_code not in body
    assert resume.cookie_name(participant.study_id) not in response.cookies


def test_the_first_arrival_gets_a_signed_httponly_samesite_cookie_naming_its_participant(open_study, settings):
    """The browser that arrives first with an id gets a resume cookie: HttpOnly, SameSite=Lax,
    Secure when session cookies are, signed for this study, naming its participant."""
    settings.SESSION_COOKIE_SECURE = True
    response = arrive(client(), open_study, PROLIFIC_PID=PID)
    code = code_of(response)
    morsel = response.cookies[resume.cookie_name(open_study.pk)]
    assert morsel["httponly"] and morsel["samesite"] == "Lax" and morsel["secure"]
    assert int(morsel["max-age"]) == resume.MAX_AGE_S
    assert morsel.value != code  # signed, not the bare code
    name, salt = resume.cookie_name(open_study.pk), f"{resume.SALT}:{open_study.pk}"
    assert signing.get_cookie_signer(salt=signing._cookie_signer_salt(name, salt)).unsign(
        morsel.value, max_age=resume.MAX_AGE_S) == code


def test_the_id_alone_from_another_browser_is_told_it_has_started_and_never_redirected(open_study):
    """An attacker who knows only the PID (another browser, another or no SESSION_ID) gets the
    "started already" page on GET and POST, with the way to continue, and no redirect to the
    session; the victim's participant is unchanged."""
    victim = client()
    code = code_of(arrive(victim, open_study, PROLIFIC_PID=PID, SESSION_ID="victim-session"))
    victim.post(f"/p/{code}/start/")
    participant = Participant.objects.get(code=code)
    attacker = client()
    for params in ({"PROLIFIC_PID": PID}, {"PROLIFIC_PID": PID, "SESSION_ID": "guessed-session"}):
        assert_started_page(attacker.get(join_url(open_study, **params)), participant)
        response = attacker.post(join_url(open_study, **params), PASSING)
        assert_started_page(response, participant)
        assert "has started the study already" in response.content.decode() and "/p/" in response.content.decode()
    assert Participant.objects.count() == 1 and ExternalId.objects.count() == 1
    assert code_of(victim.get(join_url(open_study, PROLIFIC_PID=PID))) == code  # the victim's browser still resumes


def test_a_tampered_or_foreign_cookie_does_not_resume(open_study):
    """A resume cookie resumes only the participant it was signed for, in the study it was
    signed for: a forged value, another participant's cookie, or one signed for another study
    gets the "started already" page."""
    from tests.study.factories import create_study

    first = client()
    code = code_of(arrive(first, open_study, PROLIFIC_PID=PID))
    other_id = f"{7:024x}"
    other = client()
    other_code = code_of(arrive(other, open_study, PROLIFIC_PID=other_id))
    participant = Participant.objects.get(code=code)
    name = resume.cookie_name(open_study.pk)

    forged = client()
    forged.cookies[name] = code  # unsigned: the bare code
    assert_started_page(forged.get(join_url(open_study, PROLIFIC_PID=PID)), participant)
    forged.cookies[name] = first.cookies[name].value[:-2] + "xx"  # a broken signature
    assert_started_page(forged.get(join_url(open_study, PROLIFIC_PID=PID)), participant)

    swapped = client()
    swapped.cookies[name] = other.cookies[name].value  # another participant's valid cookie
    assert_started_page(swapped.get(join_url(open_study, PROLIFIC_PID=PID)), participant)
    assert code_of(swapped.get(join_url(open_study, PROLIFIC_PID=other_id))) == other_code

    second_study = create_study(name="second-study", open_link=True, participant_cap=5)
    elsewhere = client()
    elsewhere_code = code_of(arrive(elsewhere, second_study, PROLIFIC_PID=f"{9:024x}"))
    cross = client()
    # a valid cookie of the second study, replayed under the first study's name
    cross.cookies[name] = elsewhere.cookies[resume.cookie_name(second_study.pk)].value
    assert elsewhere_code != code
    assert_started_page(cross.get(join_url(open_study, PROLIFIC_PID=PID)), participant)


def test_the_platforms_session_value_resumes_in_another_browser_only_when_it_matches(open_study):
    """Prolific's SESSION_ID as it came the first time resumes the id in a browser without the
    cookie (and binds that browser); a different or missing one does not. MTurk's assignmentId
    is checked the same way."""
    code = code_of(arrive(client(), open_study, PROLIFIC_PID=PID, STUDY_ID="s1", SESSION_ID="abc123"))
    participant = Participant.objects.get(code=code)
    assert_started_page(client().get(join_url(open_study, PROLIFIC_PID=PID, SESSION_ID="abc124")), participant)
    assert_started_page(client().get(join_url(open_study, PROLIFIC_PID=PID, STUDY_ID="s1")), participant)
    other = client()
    assert code_of(other.get(join_url(open_study, PROLIFIC_PID=PID, SESSION_ID="abc123"))) == code
    assert code_of(other.get(join_url(open_study, PROLIFIC_PID=PID))) == code  # bound now

    open_study.id_parameters = list(protocol.RECRUITMENT_PRESETS["mturk"])
    open_study.save()
    worker = "A1B2C3D4E5F6G7"
    mturk_code = code_of(arrive(client(), open_study, workerId=worker, assignmentId="ASSIGN1"))
    mturk = Participant.objects.get(code=mturk_code)
    assert_started_page(client().get(join_url(open_study, workerId=worker, assignmentId="ASSIGN2")), mturk)
    assert code_of(client().get(join_url(open_study, workerId=worker, assignmentId="ASSIGN1"))) == mturk_code


def test_a_sona_id_without_a_session_value_resumes_only_with_the_cookie(open_study):
    """SONA sends only its id: a returning id resumes in the browser that arrived with it, never
    in another one, whatever else the link carries."""
    open_study.id_parameters = list(protocol.RECRUITMENT_PRESETS["sona"])
    open_study.save()
    mine = client()
    code = code_of(arrive(mine, open_study, id="1042"))
    participant = Participant.objects.get(code=code)
    assert_started_page(client().get(join_url(open_study, id="1042", SESSION_ID="x")), participant)
    assert code_of(mine.get(join_url(open_study, id="1042"))) == code


def test_counting_through_sona_ids_finds_no_session_and_is_stopped_by_the_address_limit(open_study, settings):
    """The issue's attack: five real SONA participants, then ?id=1000..1099 from one address.
    No answer is a redirect or carries a participant's code; each started id found counts
    against the address, and past CODE_GUESS_LIMIT the address gets 429 before any lookup."""
    settings.CODE_GUESS_LIMIT = 3
    open_study.id_parameters = ["id"]
    open_study.save()
    real = {}
    for i, sona_id in enumerate(("1003", "1017", "1042", "1077", "1090")):
        c = Client(HTTP_USER_AGENT=BROWSER, REMOTE_ADDR=f"127.0.0.{10 + i}")
        real[sona_id] = code_of(arrive(c, open_study, id=sona_id))
    attacker = Client(HTTP_USER_AGENT=BROWSER, REMOTE_ADDR="127.0.0.2")
    answers = {}
    for n in range(1000, 1100):
        response = attacker.get(join_url(open_study, id=str(n)))
        answers[n] = response.status_code
        assert response.status_code in (200, 409, 429)
        assert not any(code in response.content.decode() for code in real.values())
    assert list(answers.values()).count(409) == 3  # 1003, 1017, 1042; then blocked
    assert answers[1043] == 429 and answers[1090] == 429
    assert ratelimit.guesses("127.0.0.2") == 3
    assert ratelimit.guesses("127.0.0.10") == 0  # the real participants' own arrivals count nothing
    assert Participant.objects.count() == 5


def test_the_started_page_speaks_the_study_language(open_study):
    """A returning id without its credential is told in the study's language (German here)."""
    open_study.language = "de"
    open_study.save()
    code = code_of(arrive(client(), open_study, PROLIFIC_PID=PID))
    response = Client(HTTP_USER_AGENT=BROWSER, HTTP_ACCEPT_LANGUAGE="en").get(join_url(open_study, PROLIFIC_PID=PID))
    text = response.content.decode()
    assert_started_page(response, Participant.objects.get(code=code))
    assert 'lang="de"' in text and "Sie haben diese Studie bereits begonnen" in text
    assert "Mit dieser Teilnehmer-ID wurde die Studie bereits begonnen" in text


def test_the_welcome_page_shows_an_open_link_participant_their_personal_link(open_study, participant):
    """The first page of an open-link participant shows their own /p/CODE/ link (the way back
    that needs more than the id); a participant link made by the experimenter shows none."""
    c = client()
    code = code_of(arrive(c, open_study, PROLIFIC_PID=PID))
    page = c.get(f"/p/{code}/").content.decode()
    assert f"http://testserver/p/{code}/" in page and 'data-testid="personal-link"' in page
    lab = Participant.objects.create(study=open_study)
    assert 'data-testid="personal-link"' not in client().get(url(lab)).content.decode()


def test_a_completed_participants_code_is_shown_only_in_a_browser_bound_before_completion(open_study):
    """The completion code (and the completion URL that carries it) is on the debrief page only
    in a browser bound to the participant: the arriving one, or one that opened the personal
    link before the end. Another browser opening the link afterwards sees neither."""
    open_study.completion_url = "https://app.prolific.com/submissions/complete?cc={code}"
    open_study.completion_code = "C1A2B3XY"
    open_study.save()
    mine = client()
    code = code_of(arrive(mine, open_study, PROLIFIC_PID=PID))
    second_device = client()
    assert second_device.get(f"/p/{code}/").status_code == 200  # opened with the personal link: bound
    mine.post(f"/p/{code}/start/")
    p = Participant.objects.get(code=code)
    run_to(mine, p, "debrief")
    p.refresh_from_db()
    assert p.status == Participant.Status.COMPLETED
    for bound in (mine, second_device):
        page = bound.get(url(p)).content.decode()
        assert "C1A2B3XY" in page and 'data-testid="completion-link"' in page
    stranger = client()
    response = stranger.get(url(p))
    page = response.content.decode()
    assert response.status_code == 200 and 'data-testid="completion-hidden"' in page
    assert "C1A2B3XY" not in page and p.completion_code not in page and "http-equiv" not in page
    assert resume.cookie_name(open_study.pk) not in response.cookies  # a finished study binds no new browser
    assert "C1A2B3XY" not in stranger.get(url(p)).content.decode()


def test_a_lab_participants_debrief_still_shows_the_code(participant):
    """A participant link made by the experimenter (no platform id) shows its completion code at
    the debrief as before, in any browser."""
    c = client()
    run_to(c, participant, "debrief")
    assert participant.completion_code in client().get(url(participant)).content.decode()


def test_a_link_previewer_with_a_known_id_is_refused_before_any_lookup(open_study):
    """A crawler or link previewer arriving with a started id (and its SESSION_ID) is refused as
    a crawler (403), not sent to the participant's page, and counts nothing against the address."""
    code = code_of(arrive(client(), open_study, PROLIFIC_PID=PID, SESSION_ID="s-1"))
    previewer = Client(HTTP_USER_AGENT="Slackbot-LinkExpanding 1.0 (+https://api.slack.com/robots)")
    response = previewer.get(join_url(open_study, PROLIFIC_PID=PID, SESSION_ID="s-1"))
    assert response.status_code == 403 and 'data-problem="crawler"' in response.content.decode()
    assert code not in response.content.decode() and "Location" not in response.headers
    assert ratelimit.guesses("127.0.0.1") == 0
