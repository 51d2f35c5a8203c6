"""The experimenter's pages look like the participant pages and behave as a table user expects,
in headless Chromium, with screenshots in artifacts/ (look-*.png)."""
from __future__ import annotations

import pytest

from study.participant.plan import create_participants, start_participant
from tests.study.experimenter_helpers import answered_participant
from tests.study.factories import create_stimuli, create_study
from tests.study.test_experimenter_browser import open_page

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


def test_the_login_page_shares_the_participant_pages_style(browser, live_server, artifacts_dir):
    """The login is a card with the participant pages' font, accent-coloured button and bordered
    fields, not the browser's default controls."""
    context, page = open_page(browser, live_server, {"width": 1280, "height": 800})
    page.goto(f"{live_server.url}/experimenter/login/")
    page.screenshot(path=str(artifacts_dir / "look-login.png"), full_page=True)
    button = page.get_by_role("button", name="Log in")
    style = button.evaluate("b => { const s = getComputedStyle(b); return [s.backgroundColor, s.borderRadius, s.color]; }")
    assert style == ["rgb(37, 99, 235)", "8px", "rgb(255, 255, 255)"]
    field = page.locator("input[name=username]").evaluate("i => getComputedStyle(i).borderRadius")
    assert field == "6px"
    assert page.locator("main").evaluate("m => getComputedStyle(m).borderRadius") == "12px"
    assert page.problems == [], page.problems
    context.close()


def test_the_dashboard_table_sorts_by_a_column_and_shows_local_times(browser, live_server, django_user_model, artifacts_dir):
    """A click on "Plays" sorts the participants by their plays, a second click reverses; the
    footer's update time is in the browser's locale, not ISO 8601."""
    create_stimuli(n_frames=5, n_designed=18, longitudes=range(2))
    owner = django_user_model.objects.create_user("alice")
    study = create_study("sorting", owner_name="alice")
    answered_participant(study)
    start_participant(create_participants(study, 1)[0])
    create_participants(study, 2)
    context, page = open_page(browser, live_server, {"width": 1280, "height": 900}, user=owner)
    page.goto(f"{live_server.url}/experimenter/{study.name}/")
    page.wait_for_selector("body[data-dashboard-ready]")
    plays_header = page.locator("#participant-table th", has_text="Plays")

    def plays() -> list[int]:
        return [int(t) for t in page.locator("#participants tr td:nth-child(4)").all_text_contents()]

    plays_header.click()
    ascending = plays()
    assert ascending == sorted(ascending) and len(set(ascending)) > 1
    assert plays_header.get_attribute("aria-sort") == "ascending"
    plays_header.click()
    assert plays() == sorted(ascending, reverse=True)
    page.wait_for_timeout(3500)  # a poll re-renders the rows: the order holds
    assert plays() == sorted(ascending, reverse=True)
    updated = page.locator("#updated").text_content()
    assert updated.startswith("Last update ") and "T" not in updated.split("Last update ")[1][:11]
    page.screenshot(path=str(artifacts_dir / "look-dashboard.png"), full_page=True)
    assert page.problems == [], page.problems
    context.close()


def test_the_wording_page_previews_an_override_as_it_is_typed(browser, live_server, django_user_model, artifacts_dir):
    """Typing an override of the Part B progress line updates "Participants read" under it at once,
    placeholders filled in; emptying it previews the default again."""
    create_stimuli(n_frames=3, n_designed=6, longitudes=range(1))
    owner = django_user_model.objects.create_user("alice")
    study = create_study("wording", owner_name="alice")
    context, page = open_page(browser, live_server, {"width": 1280, "height": 900}, user=owner)
    page.goto(f"{live_server.url}/experimenter/{study.name}/wording/")
    field = page.locator("#id_w__progress__B")
    page.locator("summary", has_text="Progress line").click()
    preview = page.locator('[data-preview-for="id_w__progress__B"] span')
    assert preview.text_content() == "Part B, trial 4 of 18"
    field.fill("Durchgang {position} von {total}")
    assert preview.text_content() == "Durchgang 4 von 18"
    page.screenshot(path=str(artifacts_dir / "look-wording.png"), full_page=False)
    field.fill("")
    assert preview.text_content() == "Part B, trial 4 of 18"
    assert page.problems == [], page.problems
    context.close()
