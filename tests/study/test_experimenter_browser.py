"""The landing page and the experimenter's pages in headless Chromium: what a newcomer and an
experimenter see, with screenshots in artifacts/ (experimenter-*.png)."""
from __future__ import annotations

import pytest
from django.conf import settings
from django.test import Client

from study.experimenter.plots import MIN_INTERIM_N
from study.participant.plan import create_participants, start_participant
from tests.study.experimenter_helpers import answered_participant
from tests.study.factories import create_stimuli, create_study

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


def open_page(browser, live_server, viewport: dict, user=None):
    """A page (logged in as ``user`` when given) that records page errors and every 404."""
    context = browser.new_context(viewport=viewport)
    if user is not None:
        client = Client()
        client.force_login(user)
        host = live_server.url.split("//")[1].split(":")[0]
        context.add_cookies([{"name": settings.SESSION_COOKIE_NAME, "domain": host, "path": "/",
                              "value": client.cookies[settings.SESSION_COOKIE_NAME].value}])
    page = context.new_page()
    page.problems = []
    page.on("pageerror", lambda e: page.problems.append(f"error: {e}"))
    page.on("response", lambda r: r.status == 404 and page.problems.append(f"404: {r.url}"))
    return context, page


def test_landing_page_and_favicon_for_a_newcomer(browser, live_server, artifacts_dir):
    """/ shows what this is, the experimenter login and the participants' note; neither it nor a
    participant's page logs a 404 (the favicon is there)."""
    create_stimuli(n_frames=3, n_designed=6, longitudes=range(1))
    participant = create_participants(create_study(counts={"godspeed_animations": 2, "practice_trials": 1,
                                                           "trials_per_cell": 1}), 1)[0]
    context, page = open_page(browser, live_server, {"width": 1280, "height": 800})
    page.goto(f"{live_server.url}/")
    page.wait_for_load_state("networkidle")
    page.screenshot(path=str(artifacts_dir / "experimenter-landing.png"), full_page=True)
    assert page.locator("h1").text_content() == "Pepper emotional body language study"
    assert page.get_by_role("link", name="Experimenter login").get_attribute("href") == "/experimenter/login/"
    assert "use the link you were given" in page.locator("#participants").text_content()
    page.goto(f"{live_server.url}/p/{participant.code}/")
    page.wait_for_load_state("networkidle")
    page.goto(f"{live_server.url}/favicon.ico")
    assert "<svg" in page.content()
    assert page.problems == [], page.problems
    context.close()


@pytest.fixture
def study_with_participants(django_user_model):
    create_stimuli(n_frames=25, n_designed=18, longitudes=range(2))
    owner = django_user_model.objects.create_user("alice")
    study = create_study("lab-study", owner_name="alice")
    for _ in range(MIN_INTERIM_N):
        answered_participant(study)
    start_participant(create_participants(study, 1)[0])
    create_participants(study, 2)
    return owner, study


def test_dashboard_shows_plots_and_one_vocabulary(browser, live_server, artifacts_dir, study_with_participants):
    """The dashboard at 1366 px: the three summary plots load (the interim one with its label),
    the table says "completed"/"in progress"/"not started" and "finished", as the counts do, and
    the menu links the animation viewer."""
    owner, study = study_with_participants
    context, page = open_page(browser, live_server, {"width": 1366, "height": 900}, owner)
    page.goto(f"{live_server.url}/experimenter/{study.name}/")
    page.wait_for_selector("body[data-dashboard-ready='1']")
    page.wait_for_function("[...document.querySelectorAll('img[data-plot]')].every(i => i.complete && i.naturalWidth > 0)")
    page.screenshot(path=str(artifacts_dir / "experimenter-dashboard.png"), full_page=True)
    statuses = page.locator("#participants tr td:nth-child(2)").all_text_contents()
    assert sorted(set(statuses)) == ["completed", "in progress", "not started"]
    wheres = page.locator("#participants tr td:nth-child(3)").all_text_contents()
    assert wheres.count("finished") == MIN_INTERIM_N
    assert "consent (step 1 of" in " ".join(wheres)
    counts = page.locator("#counts").text_content()
    assert "1 in progress" in counts and f"{MIN_INTERIM_N} completed" in counts and "2 not started" in counts
    assert page.locator("header nav a", has_text="Animation viewer").get_attribute("href") == "/robot/viewer/"
    assert page.problems == [], page.problems
    context.close()


def test_participant_page_shows_plan_and_answers(browser, live_server, artifacts_dir, study_with_participants):
    """A finished participant's page: "finished", the plan as a table, the Godspeed and rating
    answers, and the CSV link."""
    owner, study = study_with_participants
    done = study.participants.filter(status="completed").first()
    context, page = open_page(browser, live_server, {"width": 1366, "height": 900}, owner)
    page.goto(f"{live_server.url}/experimenter/{study.name}/participant/{done.code}/")
    page.screenshot(path=str(artifacts_dir / "experimenter-participant.png"), full_page=True)
    assert page.locator("#summary tr", has_text="Position").locator("td").text_content() == "finished"
    assert page.locator("#plan tbody tr").count() == done.presentations.count()
    assert page.locator("#godspeed-answers tbody tr").count() == 11
    assert page.locator("#rating-answers tbody tr").count() == 3 + 18
    assert page.locator("#participant-csv").get_attribute("href") == "?format=csv"
    assert page.problems == [], page.problems
    context.close()


def test_viewer_table_fits_at_1366_px(browser, live_server, artifacts_dir, django_user_model):
    """At 1366 x 768 the viewer's list shows every column: no animation name wraps, the list has
    no horizontal overflow, and the duration and the A/B buttons are inside the visible list."""
    create_stimuli(n_frames=3, n_designed=36)  # the library's 216 names, e.g. gen_positive_medium_LD3_7
    user = django_user_model.objects.create_user("viewer-exp")
    context, page = open_page(browser, live_server, {"width": 1366, "height": 768}, user)
    page.goto(f"{live_server.url}/robot/viewer/")
    page.wait_for_selector("body[data-ready='1']", timeout=30000)
    page.screenshot(path=str(artifacts_dir / "experimenter-viewer-1366.png"))
    layout = page.evaluate("""() => {
        const list = document.querySelector('.list');
        const box = list.getBoundingClientRect();
        const rows = [...list.querySelectorAll('tbody tr')];
        const lineHeight = rows[0].querySelector('td.name').getBoundingClientRect().height;
        return {overflow: list.scrollWidth - list.clientWidth, rows: rows.length,
                tallest: Math.max(...rows.map(r => r.querySelector('td.name').getBoundingClientRect().height)),
                lineHeight,
                clipped: rows.slice(0, 20).filter(r => [...r.querySelectorAll('td.num, td.show button')]
                   .some(el => el.getBoundingClientRect().right > box.left + list.clientWidth + 0.5)).length};
    }""")
    assert layout["rows"] == 36 + 216
    assert layout["overflow"] <= 0, layout
    assert layout["tallest"] <= layout["lineHeight"] + 0.5 and layout["lineHeight"] < 40, layout
    assert layout["clipped"] == 0, layout
    assert page.problems == [], page.problems
    context.close()


def test_new_study_form_names_the_library_limit(browser, live_server, artifacts_dir, django_user_model):
    """The new-study page has one field per count (the paper's by default); counts the library
    cannot satisfy are refused next to the field with the limit, and no study is made."""
    from study.models import Study

    create_stimuli(n_frames=3, n_designed=18, longitudes=range(2))
    user = django_user_model.objects.create_user("alice")
    context, page = open_page(browser, live_server, {"width": 1280, "height": 800}, user)
    page.goto(f"{live_server.url}/experimenter/new/")
    assert page.input_value("#id_trials_per_cell") == "2" and page.input_value("#id_godspeed_animations") == "9"
    page.fill("#id_name", "too-big")
    page.fill("#id_trials_per_cell", "100")  # the field's own bound (issue 20); the library's is lower
    page.get_by_role("button", name="Create study").click()
    page.wait_for_selector(".errorlist")
    page.screenshot(path=str(artifacts_dir / "experimenter-new-study-refused.png"), full_page=True)
    errors = page.locator(".errorlist").all_text_contents()
    assert errors == ["100 is too many for the stored library: at most 5 (Part B draws this many distinct "
                      "generated animations from each of the 9 v_cond x a_cond cells; the smallest, "
                      "v_cond=negative, a_cond=high, holds 6)"], errors
    assert not Study.objects.exists()
    assert page.problems == [], page.problems
    context.close()
