"""The Content-Security-Policy (study.security.csp) in headless Chromium: the participant pages with the
virtual Pepper (ES modules, a module worker drawing with WebGL), the experimenter's dashboard and
robot pages, and the admin all work under it with no violation; a script without the nonce is
blocked (so the listener that finds violations does find them)."""
from __future__ import annotations

import pytest
from django.conf import settings
from django.contrib.auth import get_user_model
from django.test import Client

from study.participant.plan import create_participants, start_participant
from tests.study.conftest import SMALL
from tests.study.experimenter_helpers import answered_participant
from tests.study.factories import create_stimuli, create_study
from tests.study.helpers import run_to

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]

# Collects every CSP violation the page reports, from the first script on.
COLLECT = """
window.__csp = [];
document.addEventListener("securitypolicyviolation",
  e => window.__csp.push(`${e.violatedDirective} blocked ${e.blockedURI || "inline"} at ${e.sourceFile}:${e.lineNumber}`));
"""


@pytest.fixture
def context(browser, live_server):
    context = browser.new_context(viewport={"width": 1100, "height": 900})
    context.add_init_script(COLLECT)
    yield context
    context.close()


def open_page(context, live_server, path: str, errors: list, headers: list):
    page = context.new_page()
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if "Content Security Policy" in m.text else None)
    response = page.goto(f"{live_server.url}{path}")
    headers.append(response.headers.get("content-security-policy", ""))
    return page


def login(context, live_server, user) -> None:
    client = Client()
    client.force_login(user)
    host = live_server.url.split("//")[1].split(":")[0]
    context.add_cookies([{"name": settings.SESSION_COOKIE_NAME, "value": client.cookies[settings.SESSION_COOKIE_NAME].value,
                          "domain": host, "path": "/"}])


def violations(page) -> list[str]:
    return page.evaluate("window.__csp")


def test_participant_pages_and_the_virtual_pepper_work_under_the_policy(context, live_server):
    """A participant's welcome page, a Godspeed series played on the virtual Pepper (its module
    worker draws with WebGL) and a rating trial played to its end: the policy is on every page and
    nothing is blocked."""
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    study = create_study(counts=SMALL)
    participant = create_participants(study, 1)[0]
    errors, headers = [], []
    page = open_page(context, live_server, f"/p/{participant.code}/", errors, headers)
    page.click("#start-button")
    page.wait_for_selector("main#step")
    participant.refresh_from_db()
    run_to(Client(), participant, "watch")
    page.reload()
    page.wait_for_selector("#pepper canvas")
    page.click("#play-button")
    page.wait_for_selector("#robot-status.finished", timeout=20000)
    run_to(Client(), participant, "rate")
    page.reload()
    page.click("#play-button")
    page.wait_for_selector("#robot-status.finished", timeout=20000)
    assert violations(page) == [] and errors == []
    assert all("script-src 'self' 'nonce-" in h for h in headers), headers
    page.goto("about:blank")
    page.wait_for_timeout(300)  # the beacon's last request, before the database is flushed


def test_experimenter_robot_and_admin_pages_work_under_the_policy(context, live_server, fake_pepper, tmp_path):
    """The dashboard (its inline script carries the nonce and fills the table), the robot viewer,
    the bare virtual Pepper, the twin view of a lab robot and the admin raise no violation; an
    inline script without the nonce, injected into a page, is blocked and reported."""
    settings.VAR_DIR = tmp_path
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    user = get_user_model().objects.create_superuser("alice", password=None)
    study = create_study("csp", owner_name="alice", robot_address=fake_pepper.endpoint, counts=SMALL)
    participant = answered_participant(study)
    login(context, live_server, user)
    errors, headers = [], []
    page = open_page(context, live_server, "/experimenter/csp/", errors, headers)
    page.wait_for_selector(f"#participants a:has-text('{participant.code}')")
    for path, ready in [("/robot/viewer/", "body"), ("/robot/virtual/", "body[data-ready='1']"),
                        (f"/robot/twin/?robot={fake_pepper.endpoint}", "body[data-ready='1']"),
                        ("/admin/", "#content"), ("/admin/study/study/", "#result_list")]:
        page = open_page(context, live_server, path, errors, headers)
        page.wait_for_selector(ready, timeout=20000)
        if "twin" in path:
            page.wait_for_function("() => window.pepper && document.getElementById('twin-state').textContent.includes('idle')",
                                   timeout=15000)
        assert violations(page) == [], (path, violations(page))
    assert errors == [] and len(headers) == 6 and all("'nonce-" in h for h in headers)
    page.evaluate("""() => { const s = document.createElement("script");
                             s.textContent = "window.injected = true;"; document.body.append(s); }""")
    page.wait_for_function("() => window.__csp.length > 0")
    assert page.evaluate("window.injected === undefined") and "script-src" in violations(page)[0]
