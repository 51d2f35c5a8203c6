"""The participant's pages swapped in place (Turbo Drive) in headless Chromium, with the virtual
Pepper built once per visit and kept on its stage from page to page (issue 24): a whole run, Back,
a reload mid-trial, a double submit, a server error during a swap, a keyboard-only run, the phone
Likert page, the lab robot's server-side play, the heartbeat and the visibility beacon after many
swaps. Every test fails on a page error, a console error, a failed request or an unexpected
4xx/5xx response (the ``swap_page`` fixture)."""
from __future__ import annotations

import pytest
from django.test import Client

from study.models import Participant, Play, Trial
from study.participant.plan import create_participants, start_participant
from tests.study.conftest import SMALL
from tests.study.factories import create_stimuli, create_study
from tests.study.test_participant_browser import DESKTOP, PHONE, advance_until, drag, in_viewport, kind, next_page

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


class Watched:
    """What a page did that a test must see: errors, failed requests, bad responses, robots built
    (renderer workers started), full page loads."""

    def __init__(self, page) -> None:
        self.errors: list[str] = []
        self.bad: list[str] = []
        self.expected_status: set[int] = set()
        self.workers = 0
        self.loads = 0
        page.on("pageerror", lambda e: self.errors.append(f"page error: {e}"))
        page.on("console", lambda m: self.errors.append(f"console {m.type}: {m.text}") if m.type in ("error", "warning") else None)
        page.on("requestfailed", lambda r: self.bad.append(f"failed: {r.method} {r.url} {r.failure}"))
        page.on("response", lambda r: self.bad.append(f"{r.status}: {r.request.method} {r.url}")
                if r.status >= 400 and r.status not in self.expected_status else None)
        page.on("worker", lambda w: setattr(self, "workers", self.workers + 1) if "pepper_worker" in w.url else None)
        page.on("load", lambda _: setattr(self, "loads", self.loads + 1))


@pytest.fixture
def swap_page(browser, live_server):
    """Open a page at a viewport; returns (page, Watched). At the end nothing unexpected may have happened."""
    opened = []

    def open_page(viewport: dict = DESKTOP):
        page = browser.new_page(viewport=viewport)
        watched = Watched(page)
        opened.append((page, watched))
        return page, watched

    yield open_page
    for page, watched in opened:
        errors, bad = list(watched.errors), list(watched.bad)  # before leaving (which aborts what is in flight)
        page.goto("about:blank")
        page.wait_for_timeout(300)  # the last requests (the beacon) before the test database is flushed
        page.close()
        # Chromium logs a response with an error status to the console: expected ones are no error.
        errors = [e for e in errors if not any(f"status of {s} " in e for s in watched.expected_status)]
        assert errors == [], errors
        assert bad == [], bad


# Waits through locators, never element handles: Playwright keeps a handle's element alive
# until the handle is disposed, and the listener counts would count the pages it holds.
def wait_for(page, selector: str, timeout: float = 30000) -> None:
    page.locator(selector).first.wait_for(timeout=timeout)


def play_and_wait(page) -> None:
    """Press Play and wait until the page says the animation(s) finished."""
    page.click("#play-button")
    wait_for(page, "#robot-status.finished", timeout=20000)


def submit(page, selector: str = "button[type=submit]") -> None:
    """Press a submit button and take the page that comes (swapped in)."""
    page.click(selector)
    next_page(page)


def answer(page, participant: Participant | None = None) -> str:
    """Answer the page shown as a participant would (plays to the end, sliders, radios), submit it
    and take the next page; the kind answered."""
    k = kind(page)
    if k == "consent":
        page.check("input[name=agree]")
    elif k == "demographics":
        page.fill("input[name=age]", "31")
        page.check("input[name=sex][value=F]")
        page.check("input[name=robot_experience][value='4']")
    elif k == "godspeed":
        for row in page.locator("table.differential tr").all():
            row.locator("input").nth(3).check()
    elif k in ("watch", "rate"):
        play_and_wait(page)
        if k == "rate":
            for slider, at in zip(page.locator(".slider-input").all(), (0.2, 0.7, 0.5)):
                drag(page, slider, at)
    elif k == "likert":
        page.check("input[name=attention][value='4']")
        page.check("input[name=emotion][value='2']")
    submit(page)
    return k


def started(counts=SMALL, **study) -> Participant:
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))  # 0.32 s animations
    return start_participant(create_participants(create_study(counts=counts, **study), 1)[0])


def open_at(page, live_server, participant) -> None:
    page.goto(f"{live_server.url}/p/{participant.code}/")
    next_page(page)


def listeners(page) -> int:
    """The page's event listeners after a garbage collection (Chrome DevTools Protocol)."""
    cdp = page.context.new_cdp_session(page)
    cdp.send("HeapProfiler.collectGarbage")
    cdp.send("Performance.enable")
    metrics = {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}
    cdp.detach()
    return int(metrics["JSEventListeners"])


def test_a_whole_run_is_one_page_load_and_one_robot(swap_page, live_server):
    """Welcome to debrief in Chromium with every page swapped in: one full page load, one robot
    built (on the first trial page) and kept on every later one, where Play is disabled until
    it can play and then plays; one history entry per submit; no listener left behind by the
    pages gone (the same count on every rating page of Part B after the first); every answer and play
    stored as in a run of full page loads."""
    page, watched = swap_page(DESKTOP)
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    participant = create_participants(create_study(counts=SMALL), 1)[0]
    open_at(page, live_server, participant)
    start_length = page.evaluate("history.length")
    submits, rate_listeners, trial_pages = 0, [], 0
    submit(page, "#start-button")
    submits += 1
    while kind(page) != "debrief":
        if kind(page) in ("watch", "rate"):
            trial_pages += 1
            wait_for(page, "#play-button:not([disabled])")
            if trial_pages > 1:  # the kept robot: no new one, and it stands as a new one does
                assert watched.workers == 1
                assert page.evaluate("window.studyPepper.animation") is None
            if kind(page) == "rate":
                rate_listeners.append(listeners(page))
        answer(page)
        submits += 1
    assert watched.loads == 1 and watched.workers == 1
    assert page.evaluate("window.studyParticipantPages.builds") == 1
    assert page.evaluate("history.length") == min(50, start_length + submits)  # (Chromium keeps 50)
    # From Part B's second rating page on (each after a Likert page) the count stays the same: the
    # pages gone are let go (Turbo holds the one page before, its last render, until the next).
    assert len(rate_listeners) == 10 and len(set(rate_listeners[2:])) == 1, rate_listeners
    participant.refresh_from_db()
    assert participant.status == "completed"
    assert page.inner_text("[data-testid=completion-code]") == participant.completion_code
    rated = Trial.objects.filter(participant=participant, kind="rating")
    assert rated.count() == 10 and all(t.answered_at and t.valence is not None and t.plays_rating == 1 for t in rated)
    assert Play.objects.filter(participant=participant, phase="watch", completed=True).count() == 8
    assert not Play.objects.filter(participant=participant, completed=False).exists()


def test_back_asks_the_server_and_each_submit_is_one_history_entry(swap_page, live_server):
    """On swapped pages Back shows what the server shows now, the current step, never the page
    answered (one answer per step), however often it is pressed within the visit; each submit
    added one history entry, as full page loads do, and Forward returns to the current step."""
    page, watched = swap_page(DESKTOP)
    participant = started()
    advance_until(Client(), participant, "intro", "practice")
    open_at(page, live_server, participant)
    length = page.evaluate("history.length")
    answer(page)  # the intro
    answer(page)  # the practice rating
    assert kind(page) == "likert" and page.evaluate("history.length") == length + 2
    participant.refresh_from_db()
    step = participant.step
    page.go_back()
    next_page(page)
    assert kind(page) == "likert" and page.get_attribute("main#step", "data-step") == str(step)
    page.go_back()
    next_page(page)
    assert kind(page) == "likert"
    page.go_forward()
    next_page(page)
    assert kind(page) == "likert" and page.evaluate("history.length") == length + 2
    answer(page)
    assert kind(page) == "intro"
    trial = Trial.objects.get(participant=participant, part="practice", position=1)
    assert trial.rated_at is not None and trial.answered_at is not None and trial.plays_rating == 1
    assert watched.workers == 1


def test_a_reload_mid_trial_is_a_full_page_that_resumes(swap_page, live_server):
    """A reload in the middle of a swapped-in rating trial loads the whole page: the same trial,
    the slider set before the reload kept but locked until the animation is replayed (the replay
    rule), a robot built for the new page; the pages after it swap again with that robot."""
    page, watched = swap_page(DESKTOP)
    participant = started()
    advance_until(Client(), participant, "intro", "practice")
    open_at(page, live_server, participant)
    answer(page)  # the intro: the rating page is swapped in
    assert kind(page) == "rate"
    play_and_wait(page)
    drag(page, page.locator(".slider-input").first, 0.2)
    step = page.get_attribute("main#step", "data-step")
    loads = watched.loads
    page.reload()
    next_page(page)
    assert watched.loads == loads + 1 and page.get_attribute("main#step", "data-step") == step
    wait_for(page, "#play-button:not([disabled])")
    assert watched.workers == 2  # the reloaded page's own robot
    assert all(s.is_disabled() for s in page.locator(".slider-input").all())
    assert "untouched" not in page.locator(".slider-input").first.get_attribute("class")
    play_and_wait(page)
    for slider, at in zip(page.locator(".slider-input").all()[1:], (0.7, 0.5)):
        drag(page, slider, at)
    submit(page, "#submit-button")
    assert kind(page) == "likert"
    answer(page)
    assert kind(page) == "intro" and watched.workers == 2
    trial = Trial.objects.get(participant=participant, part="practice", position=1)
    assert 0.1 < trial.valence < 0.35 and trial.plays_rating == 2


def test_a_double_submit_stores_one_answer(swap_page, live_server):
    """Two submits of one swapped-in form in a row (a double click before the button is
    disabled, then a second request): one answer is stored, the flow moves on by one step, and
    no request is aborted for the second."""
    page, watched = swap_page(DESKTOP)
    participant = started()
    advance_until(Client(), participant, "likert", "practice")
    open_at(page, live_server, participant)
    page.check("input[name=attention][value='4']")
    page.check("input[name=emotion][value='2']")
    step = int(page.get_attribute("main#step", "data-step"))
    posts = []
    page.on("request", lambda r: posts.append(r.url) if r.method == "POST" and r.url.endswith(f"/p/{participant.code}/") else None)
    page.evaluate("() => { const f = document.querySelector('form.answer-form'); f.requestSubmit(); f.requestSubmit(); }")
    next_page(page)
    assert kind(page) == "intro" and page.get_attribute("main#step", "data-step") == str(step + 1)
    page.wait_for_timeout(500)
    assert len(posts) == 1, posts
    participant.refresh_from_db()
    assert participant.step == step + 1
    trial = Trial.objects.get(participant=participant, part="practice", position=1)
    assert (trial.attention, trial.emotion) == (4, 2)
    # A double click on Continue: one submit, one step on.
    page.dblclick("button[type=submit]")
    next_page(page)
    participant.refresh_from_db()
    assert participant.step == step + 2 and kind(page) == "rate"


def test_a_server_error_during_a_swap_shows_the_studys_error_page(swap_page, live_server, monkeypatch):
    """The page after a submit fails with a 500: the study's own error page is swapped in (styled,
    no technical page, no blocked script), the robot is let go; a reload then shows the current
    step, with the answer stored once."""
    from study.participant import views

    page, watched = swap_page(DESKTOP)
    participant = started()
    advance_until(Client(), participant, "rate", "practice")
    open_at(page, live_server, participant)
    play_and_wait(page)
    for slider, at in zip(page.locator(".slider-input").all(), (0.2, 0.7, 0.5)):
        drag(page, slider, at)
    real_show = views._show

    def broken(request, p):
        raise RuntimeError("the server broke")

    monkeypatch.setattr(views, "_show", broken)
    watched.expected_status.add(500)
    submit(page, "#submit-button")
    assert page.get_attribute("main#step", "data-status") == "500"
    assert "participant.css" in page.content() and "Traceback" not in page.content()
    page.wait_for_function("() => window.studyPepper === undefined")  # disposed with its stage
    monkeypatch.setattr(views, "_show", real_show)
    page.reload()
    next_page(page)
    assert kind(page) == "likert"
    trial = Trial.objects.get(participant=participant, part="practice", position=1)
    assert trial.rated_at is not None and 0.1 < trial.valence < 0.35


def test_a_refused_answer_is_swapped_in_with_its_reasons_and_the_robot_kept(swap_page, live_server):
    """A rating forced through with its sliders untouched comes back (400) as a swapped page with
    one reason per slider; the robot is the same one, and the trial can be answered."""
    page, watched = swap_page(DESKTOP)
    participant = started()
    advance_until(Client(), participant, "intro", "practice")
    open_at(page, live_server, participant)
    answer(page)
    wait_for(page, "#play-button:not([disabled])")
    watched.expected_status.add(400)
    page.evaluate("document.getElementById('submit-button').disabled = false")
    submit(page, "#submit-button")
    assert page.locator("[data-testid=errors]").count() == 1 and kind(page) == "rate"
    answer(page)
    assert kind(page) == "likert" and watched.workers == 1 and watched.loads == 1


def tab_to_new_group(page, done: set, limit: int = 40) -> None:
    """Press Tab until a radio group not in ``done`` has the focus (one Tab stop per group), and
    choose with an arrow key; the group is added to ``done``."""
    for _ in range(limit):
        page.keyboard.press("Tab")
        name = page.evaluate("() => document.activeElement.type === 'radio' ? document.activeElement.name : null")
        if name and name not in done:
            done.add(name)
            page.keyboard.press("ArrowRight")
            return
    raise AssertionError("Tab never reached a radio group left to answer")


def tab_to(page, selector: str, limit: int = 40) -> None:
    """Press Tab until the element of ``selector`` has the focus."""
    for _ in range(limit):
        page.keyboard.press("Tab")
        if page.evaluate("(s) => document.activeElement && document.activeElement.matches(s)", selector):
            return
    raise AssertionError(f"Tab never reached {selector}")


def test_a_keyboard_only_run_through_swapped_pages(swap_page, live_server):
    """Part A's series, the practice trial and its Likert page with the keyboard alone, each page
    swapped in: Tab reaches Play and the answers from the top of each new page, Enter plays,
    arrow keys set the sliders and choose the radios (docs/sliders.md), Enter submits."""
    page, watched = swap_page(DESKTOP)
    participant = started()
    advance_until(Client(), participant, "intro", "A")
    open_at(page, live_server, participant)
    for _ in range(20):
        k = kind(page)
        if k == "intro" and participant.current_step.get("part") == "B":
            break
        if k in ("watch", "rate"):
            wait_for(page, "#play-button:not([disabled])")
            tab_to(page, "#play-button")
            page.keyboard.press("Enter")
            wait_for(page, "#robot-status.finished", timeout=20000)
        if k == "watch":
            tab_to(page, "#continue-button")
        elif k == "godspeed":
            done: set = set()
            for _group in range(page.locator("table.differential tr").count()):
                tab_to_new_group(page, done)
            tab_to(page, "button[type=submit]")
        elif k == "rate":
            for _slider in range(3):
                tab_to(page, ".slider-input")
                page.keyboard.press("ArrowRight")
            tab_to(page, "#submit-button")
        elif k == "likert":
            done = set()
            for _group in range(2):
                tab_to_new_group(page, done)
            assert done == {"attention", "emotion"}
            tab_to(page, "#submit-button")
        else:
            tab_to(page, "button[type=submit]")
        page.keyboard.press("Enter")
        next_page(page)
        participant.refresh_from_db()
    else:
        pytest.fail("never reached Part B")
    assert watched.loads == 1 and watched.workers == 1
    trial = Trial.objects.get(participant=participant, part="practice", position=1)
    assert trial.rated_at is not None and all(getattr(trial, n) is not None for n in ("valence", "arousal", "dominance"))
    assert trial.attention is not None and trial.emotion is not None


def test_the_phone_likert_page_swapped_in_fits_with_watch_again_collapsed(swap_page, live_server, artifacts_dir):
    """At 390 x 844, the Likert page swapped in after its rating keeps the robot (built) inside the
    collapsed "Watch again": both statements and Continue fit the screen; opening it shows the
    same robot, whose Play works at once, and the next rating page gets it back."""
    page, watched = swap_page(PHONE)
    participant = started()
    advance_until(Client(), participant, "rate", "practice")
    open_at(page, live_server, participant)
    answer(page)
    assert kind(page) == "likert"
    assert not page.is_visible("#pepper") and page.evaluate("window.studyPepper !== undefined")
    assert page.evaluate("window.scrollY") == 0
    assert in_viewport(page, "fieldset.likert") and in_viewport(page, "#submit-button") and in_viewport(page, "#watch-again-button")
    page.screenshot(path=str(artifacts_dir / "swap-likert-phone.png"))
    page.click("#watch-again-button")
    wait_for(page, "#play-button:not([disabled])", timeout=5000)
    assert page.is_visible("#pepper canvas")
    play_and_wait(page)
    answer(page)  # Continue
    answer(page)  # Part B's intro
    assert kind(page) == "rate"
    wait_for(page, "#play-button:not([disabled])")
    assert page.is_visible("#pepper canvas") and watched.workers == 1


def test_german_pages_swapped_in_speak_german(swap_page, live_server):
    """A German study's pages swapped in read German (title, the script's words, the validation
    bubbles), with the German robot status after a play."""
    page, watched = swap_page(DESKTOP)
    participant = started(language="de", name="de-swap")
    open_at(page, live_server, participant)
    assert page.get_attribute("html", "lang") == "de"
    page.click("button[type=submit]")  # the consent box unticked: the browser's bubble, in German
    assert page.eval_on_selector("input[name=agree]", "e => e.validationMessage") == \
        "Bitte setzen Sie hier ein Häkchen, um fortzufahren."
    answer(page)
    assert kind(page) == "demographics" and page.get_attribute("html", "lang") == "de"
    page.fill("input[name=age]", "7")
    page.click("button[type=submit]")
    assert page.eval_on_selector("input[name=age]", "e => e.validationMessage") == \
        "Bitte geben Sie eine ganze Zahl von 18 bis 120 ein."
    answer(page)
    answer(page)  # Part A's intro
    assert kind(page) == "watch"
    play_and_wait(page)
    assert page.inner_text("#robot-status") == "Fertig."


def test_the_lab_robot_plays_on_the_server_through_swapped_pages(swap_page, live_server, monkeypatch):
    """With a lab robot the swapped pages build no virtual Pepper; Play asks the server
    (``/play/``), which plays, and unlocks the sliders; the next trial's Play does the same."""
    from robot import PlaybackReport
    from study.lab import plays as lab_plays

    class Robot:
        def play(self, animation):
            from django.utils import timezone

            now = timezone.now()
            return PlaybackReport(animation.id, "tcp://127.0.0.1:9559", now, timezone.now(), True)

    monkeypatch.setattr(lab_plays, "robot_for", lambda address: Robot())
    page, watched = swap_page(DESKTOP)
    participant = started(name="lab", robot_address="tcp://127.0.0.1:9559")
    advance_until(Client(), participant, "intro", "practice")
    open_at(page, live_server, participant)
    plays = []
    page.on("request", lambda r: plays.append(r.url) if r.url.endswith("/play/") else None)
    answer(page)
    assert kind(page) == "rate" and page.locator("#pepper").count() == 0
    assert page.inner_text(".lab-robot").startswith("Please watch the robot")
    answer(page)  # played on the server, sliders set
    assert kind(page) == "likert"
    assert len(plays) == 1 and watched.workers == 0
    assert Play.objects.filter(participant=participant, phase="rating", robot="tcp://127.0.0.1:9559", completed=True).count() == 1


def test_heartbeat_and_beacon_are_one_each_after_many_swaps(swap_page, live_server):
    """After several swapped pages one heartbeat per 20 s reaches the server (each page's
    interval ends with it) and hiding the tab sends one visibility beacon, with the current
    page's CSRF token, that the server takes (204)."""
    page, watched = swap_page(DESKTOP)
    participant = started()
    beats, beacons = [], []
    page.on("request", lambda r: beats.append(r.url) if r.url.endswith("/heartbeat/") else None)
    page.on("response", lambda r: beacons.append(r.status) if r.url.endswith("/visibility/") else None)
    page.clock.install()
    open_at(page, live_server, participant)
    for _ in range(4):  # consent, demographics, Part A's intro: a watch page
        answer(page) if kind(page) != "watch" else None
    assert kind(page) == "watch"
    page.clock.run_for(20_100)
    for _ in range(50):
        if beats:
            break
        page.wait_for_timeout(100)
    page.wait_for_timeout(500)
    assert len(beats) == 1, beats
    page.evaluate("""() => { Object.defineProperty(document, "visibilityState", { value: "hidden", configurable: true });
                             document.dispatchEvent(new Event("visibilitychange")); }""")
    for _ in range(50):
        if beacons:
            break
        page.wait_for_timeout(100)
    page.wait_for_timeout(300)
    assert beacons == [204]
