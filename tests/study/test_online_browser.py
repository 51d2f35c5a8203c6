"""The open link's device check in headless Chromium: a capable browser is enrolled and lands on
its participant page; one without WebGL 2 (getContext overridden in an init script) or with a
small window gets a page naming what failed and no participant; an attention check shows its
instruction. Screenshots go to artifacts/ (online-*.png)."""
from __future__ import annotations

import pytest

from study.models import ExternalId, Participant
from tests.study.conftest import SMALL
from tests.study.factories import create_stimuli, create_study

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]

PID = "65aa00bb11cc22dd33ee44ff"
NO_WEBGL2 = """
const original = HTMLCanvasElement.prototype.getContext;
HTMLCanvasElement.prototype.getContext = function (kind, ...rest) {
  return kind === "webgl2" ? null : original.call(this, kind, ...rest);
};
"""


@pytest.fixture
def open_study(db):
    create_stimuli(n_frames=3, n_designed=6, longitudes=range(1))
    return create_study(counts=SMALL, open_link=True, participant_cap=3)


# Headless Chromium says "HeadlessChrome" in its user agent, which the server refuses as
# automation (study.protocol.CRAWLER_AGENT); the participant's desktop Chrome says this.
DESKTOP_CHROME = "Mozilla/5.0 (X11; Linux x86_64) AppleWebKit/537.36 (KHTML, like Gecko) Chrome/131.0.0.0 Safari/537.36"


def new_page(browser, width=1000, height=900, init_script=None, user_agent=DESKTOP_CHROME):
    context = browser.new_context(viewport={"width": width, "height": height}, user_agent=user_agent)
    if init_script:
        context.add_init_script(init_script)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    return context, page, errors


def test_a_capable_browser_passes_the_check_and_is_enrolled(browser, live_server, open_study, artifacts_dir):
    """Chromium with WebGL 2 and module workers in a 1000 x 900 window: the check posts itself,
    the arrival gets a participant (its id stored) and lands on the welcome page."""
    context, page, errors = new_page(browser)
    page.goto(f"{live_server.url}/s/{open_study.name}/join/?PROLIFIC_PID={PID}&STUDY_ID=s1&SESSION_ID=x1")
    page.wait_for_selector("#start-button", timeout=20000)
    page.screenshot(path=str(artifacts_dir / "online-enrolled.png"), full_page=True)
    participant = Participant.objects.get(study=open_study)
    assert page.url.endswith(f"/p/{participant.code}/")
    assert ExternalId.objects.get(participant=participant).external_id == PID
    assert errors == []
    context.close()


@pytest.mark.parametrize("width,height,script,problem", [
    (1000, 900, NO_WEBGL2, "webgl2"),
    (340, 900, None, "window"),
])
def test_a_failing_browser_sees_why_and_gets_no_participant(browser, live_server, open_study, artifacts_dir,
                                                            width, height, script, problem):
    """Without WebGL 2, or in a window under 360 x 600, the page names what failed (and only
    that), and no participant is created."""
    context, page, errors = new_page(browser, width, height, script)
    page.goto(f"{live_server.url}/s/{open_study.name}/join/?PROLIFIC_PID={PID}")
    page.wait_for_selector("[data-testid=device-problems]", timeout=20000)
    page.screenshot(path=str(artifacts_dir / f"online-device-{problem}.png"), full_page=True)
    assert [li.get_attribute("data-problem") for li in page.query_selector_all("[data-problem]")] == [problem]
    assert not Participant.objects.exists() and not ExternalId.objects.exists()
    assert errors == []
    context.close()


def test_headless_chrome_is_refused_as_automation(browser, live_server, open_study):
    """Chromium's own headless user agent is refused on the server before any check runs."""
    context, page, errors = new_page(browser, user_agent=None)
    page.goto(f"{live_server.url}/s/{open_study.name}/join/?PROLIFIC_PID={PID}")
    assert "automated visitors" in page.inner_text("main")
    assert not Participant.objects.exists()
    context.close()


def test_a_participant_links_welcome_page_warns_a_failing_browser(browser, live_server, open_study, artifacts_dir):
    """On a link made beforehand, the welcome page runs the same check: without WebGL 2 it
    shows why (that problem only) and Start is disabled; a capable browser sees no notice."""
    from study.participant.plan import create_participants

    participant = create_participants(open_study, 1)[0]
    context, page, errors = new_page(browser, init_script=NO_WEBGL2)
    page.goto(f"{live_server.url}/p/{participant.code}/")
    page.wait_for_selector("[data-testid=device-notice]", timeout=20000)
    page.screenshot(path=str(artifacts_dir / "online-welcome-no-webgl2.png"), full_page=True)
    visible = [li.get_attribute("data-problem") for li in page.query_selector_all("[data-problem]") if li.is_visible()]
    assert visible == ["webgl2"] and page.is_disabled("#start-button")
    context.close()
    context, page, errors = new_page(browser)
    page.goto(f"{live_server.url}/p/{participant.code}/")
    page.wait_for_timeout(1500)  # the module worker answers within a moment
    assert not page.is_visible("[data-testid=device-notice]") and page.is_enabled("#start-button")
    assert errors == []
    context.close()
