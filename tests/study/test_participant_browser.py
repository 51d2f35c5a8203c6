"""One participant through every view of the real pages in headless Chromium, with the virtual
Pepper: plays, drags sliders, answers, refreshes mid-trial and resumes. A screenshot of each kind
of view goes to artifacts/ (study-*.png)."""
from __future__ import annotations


import pytest

from django.test import Client

from study.models import Play, Trial
from study.participant.plan import create_participants, start_participant
from tests.study.conftest import SMALL
from tests.study.factories import create_stimuli, create_study
from tests.study.helpers import run_to

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


@pytest.fixture
def page(browser, live_server):
    page = browser.new_page(viewport={"width": 1000, "height": 900})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    yield page
    # Leave the page and let its last requests (the visibility beacon) finish before the
    # test database is flushed.
    page.goto("about:blank")
    page.wait_for_timeout(500)
    assert errors == [], errors
    page.close()


def skip_rest_of_part_b(page, live_server, client: Client, participant) -> bool:
    """At Part B's second rating trial (every kind of view has been taken in the browser by then):
    the other Part B trials go through the same views with the test client, then the browser
    resumes at Part C; True when it did so. The page leaves first: its last requests (beacon,
    animation) must not write to the in-memory test database while the test client does
    (SQLite: "table is locked")."""
    participant.refresh_from_db()
    step = participant.current_step
    if not (step["kind"] == "rate" and step["part"] == "B" and step["position"] == 2):
        return False
    page.goto("about:blank")
    page.wait_for_timeout(500)
    run_to(client, participant, "intro", "C")
    page.goto(f"{live_server.url}/p/{participant.code}/")
    return True


def next_page(page, timeout: float = 30000) -> None:
    """Wait for a participant page not taken yet, and take it: the pages of a visit are swapped in
    without a navigation (Turbo Drive), so the page before stays until the next one is in; and
    until Turbo has finished the visit (``aria-busy`` off the document; a submit in the few
    milliseconds between the render and the visit's end would cancel the visit)."""
    page.wait_for_function("() => { const m = document.getElementById('step');"
                           " return m && !m.__taken && !document.documentElement.hasAttribute('aria-busy'); }",
                           timeout=timeout)
    page.evaluate("() => { document.getElementById('step').__taken = true; }")


def untake(page) -> None:
    """Let the page shown be taken again by ``next_page``."""
    page.evaluate("() => { document.getElementById('step').__taken = false; }")


def browser_steps(page, live_server, participant, limit: int = 80):
    """The kind of each step the browser shows, at most ``limit``; Part B after its second rating
    trial is answered by the test client (``skip_rest_of_part_b``)."""
    client = Client()
    for _ in range(limit):
        next_page(page)
        k = kind(page)
        if not skip_rest_of_part_b(page, live_server, client, participant):
            yield k


def kind(page) -> str:
    return page.get_attribute("main#step", "data-kind")


def play_and_wait(page) -> None:
    """Press Play and wait until the page says the animation(s) finished."""
    page.click("#play-button")
    page.wait_for_selector("#robot-status.finished", timeout=20000)


def drag(page, slider, fraction: float) -> None:
    """Press the slider's track at ``fraction`` of its width and drag a little, as a hand does."""
    slider.scroll_into_view_if_needed()
    box = slider.bounding_box()
    x, y = box["x"] + box["width"] * fraction, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 12, y, steps=3)
    page.mouse.up()


def shot(page, artifacts_dir, name: str, taken: set) -> None:
    if name not in taken:
        taken.add(name)
        page.screenshot(path=str(artifacts_dir / f"study-{name}.png"), full_page=True)


def test_one_participant_through_every_view(page, live_server, artifacts_dir):
    """Welcome to debrief in Chromium: the sliders stay locked until the animation has ended and
    submit stays off until every slider is touched; a refresh mid-trial resumes the same trial with
    the sliders locked again (it replays first); every answer and play is stored. (Part B's trials
after the first go through the same views with the test client, to keep the test short.)"""
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))  # 0.32 s animations
    study = create_study(counts=SMALL)
    participant = create_participants(study, 1)[0]
    taken: set[str] = set()
    page.goto(f"{live_server.url}/p/{participant.code}/")
    next_page(page)  # the welcome page, taken: the steps after it are swapped in
    shot(page, artifacts_dir, "welcome", taken)
    page.click("#start-button")
    refreshed = False
    for k in browser_steps(page, live_server, participant):
        if k == "debrief":
            shot(page, artifacts_dir, "debrief", taken)
            break
        if k == "consent":
            shot(page, artifacts_dir, "consent", taken)
            page.check("input[name=agree]")
            page.click("button[type=submit]")
            next_page(page)
            assert kind(page) == "demographics"
            page.go_back()  # the back button shows the current step, not the answered one
            next_page(page)  # the page Back brings, from the server
            assert kind(page) == "demographics"
            untake(page)
            continue
        elif k == "demographics":
            page.fill("input[name=age]", "31")
            page.check("input[name=sex][value=O]")
            page.check("input[name=robot_experience][value='6']")
            shot(page, artifacts_dir, "demographics", taken)
        elif k == "intro":
            shot(page, artifacts_dir, f"intro-{page.get_attribute('main#step', 'data-step')}", taken) if not taken & {"intro"} else None
            taken.add("intro")
        elif k == "watch":
            page.wait_for_selector("#pepper canvas")
            assert page.is_disabled("#continue-button")
            play_and_wait(page)
            shot(page, artifacts_dir, "watch", taken)
            assert page.is_enabled("#continue-button")
        elif k == "godspeed":
            for row in page.query_selector_all("table.differential tr"):
                row.query_selector_all("input")[3].check()
            shot(page, artifacts_dir, "godspeed", taken)
        elif k == "rate":
            sliders = page.query_selector_all(".slider-input")
            assert len(sliders) == 3 and all(s.is_disabled() for s in sliders)
            assert page.is_disabled("#submit-button")
            shot(page, artifacts_dir, "rate-locked", taken)
            play_and_wait(page)
            drag(page, sliders[0], 0.2)
            assert page.is_disabled("#submit-button")  # two sliders untouched
            shot(page, artifacts_dir, "rate-one-touched", taken)
            if not refreshed:
                refreshed = True
                step = page.get_attribute("main#step", "data-step")
                page.reload()
                next_page(page)
                assert page.get_attribute("main#step", "data-step") == step
                assert all(s.is_disabled() for s in page.query_selector_all(".slider-input"))
                play_and_wait(page)
                sliders = page.query_selector_all(".slider-input")
                drag(page, sliders[0], 0.2)
            drag(page, sliders[1], 0.7)
            drag(page, sliders[2], 0.5)
            assert page.is_enabled("#submit-button")
            shot(page, artifacts_dir, "rate-done", taken)
        elif k == "likert":
            page.click("#watch-again-button")  # the robot panel opens collapsed
            play_and_wait(page)
            page.check("input[name=attention][value='4']")
            page.check("input[name=emotion][value='2']")
            shot(page, artifacts_dir, "likert", taken)
        page.click("button[type=submit]")
    else:
        pytest.fail("never reached the debrief")

    participant.refresh_from_db()
    assert participant.status == "completed"
    assert page.inner_text("[data-testid=completion-code]") == participant.completion_code
    rated = Trial.objects.filter(participant=participant, kind="rating")
    assert rated.count() == 10 and all(t.answered_at and 0 <= t.valence <= 1 and t.valence_touch_ms for t in rated)
    first = rated.get(part="practice", position=1)
    assert first.plays_rating == 2 and first.plays_likert == 1  # played, refreshed, played again
    assert 0.15 < first.valence < 0.35 and first.valence_first is not None
    assert not Play.objects.filter(participant=participant, robot="virtual", completed=False).exists()
    assert Play.objects.filter(participant=participant, phase="watch").count() == 8  # 4 series of 2
    assert {"welcome", "consent", "demographics", "watch", "godspeed", "rate-locked", "rate-done", "likert", "debrief"} <= taken


class FlakyRobot:
    """A lab robot whose first play fails and whose next ones take ``seconds``."""

    def __init__(self, seconds: float) -> None:
        self.seconds, self.calls = seconds, 0

    def play(self, animation):
        import time

        from django.utils import timezone
        from robot import PlaybackReport

        self.calls += 1
        if self.calls == 1:
            raise ConnectionError("connection to the robot lost")
        start = timezone.now()
        time.sleep(self.seconds)
        return PlaybackReport(animation.id, "tcp://127.0.0.1:9559", start, timezone.now(), True)


def test_lab_robot_trial_shows_playing_failure_and_replay(page, live_server, artifacts_dir, monkeypatch):
    """With a lab robot the Play button asks the server: the page says the robot is playing, a
    failure reads "please wait for the experimenter", Play works again and the sliders unlock."""
    from study.lab import plays as lab_plays
    from study.participant.plan import start_participant

    robot = FlakyRobot(seconds=1.5)
    monkeypatch.setattr(lab_plays, "robot_for", lambda address: robot)
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    study = create_study(name="lab", counts=SMALL, robot_address="tcp://127.0.0.1:9559")
    participant = start_participant(create_participants(study, 1)[0])
    run_to(Client(), participant, "rate")
    page.goto(f"{live_server.url}/p/{participant.code}/")
    assert page.inner_text(".lab-robot").startswith("Please watch the robot")
    page.click("#play-button")
    page.wait_for_selector("#robot-status.failed")
    assert "wait for the experimenter" in page.inner_text("#robot-status")
    assert all(s.is_disabled() for s in page.query_selector_all(".slider-input"))
    shot(page, artifacts_dir, "lab-robot-failure", set())
    page.click("#play-button")
    page.wait_for_selector("#robot-status.playing")
    assert "The robot is playing" in page.inner_text("#robot-status")
    shot(page, artifacts_dir, "lab-robot-playing", set())
    page.wait_for_selector("#robot-status.finished", timeout=20000)
    assert "finished" in page.inner_text("#robot-status")
    assert all(s.is_enabled() for s in page.query_selector_all(".slider-input"))
    plays = list(Play.objects.filter(participant=participant, phase="rating").order_by("id"))
    assert [p.completed for p in plays] == [False, True] and "connection to the robot lost" in plays[0].reason


def test_the_page_sends_its_heartbeat_only_when_it_has_not_reported_a_play(page, live_server):
    """participant.js, on the page's own (faked) clock: an idle page sends a heartbeat every 20 s;
    at the tick after a play report it sends none (the dashboard has heard from it), and at the
    next one it beats again."""
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))  # 0.32 s animations
    participant = start_participant(create_participants(create_study(counts=SMALL), 1)[0])
    run_to(Client(), participant, "watch")
    beats: list[str] = []
    page.on("request", lambda r: beats.append(r.url) if r.url.endswith("/heartbeat/") else None)
    page.clock.install()
    page.goto(f"{live_server.url}/p/{participant.code}/")
    page.wait_for_selector("#pepper canvas")

    def run_for(ms: int, expected: int) -> None:
        page.clock.run_for(ms)
        for _ in range(50):  # the request leaves the page asynchronously
            if len(beats) >= expected:
                break
            page.wait_for_timeout(100)
        page.wait_for_timeout(300)  # and no further one follows
        assert len(beats) == expected, beats

    run_for(20_100, 1)  # idle: a beat at 20 s
    page.click("#play-button")
    for _ in range(100):  # the series plays on the faked clock
        if page.is_visible("#robot-status.finished"):
            break
        page.clock.run_for(100)
        page.wait_for_timeout(20)
    assert page.is_visible("#robot-status.finished")
    assert Play.objects.filter(participant=participant, completed=True).count() == 2
    run_for(20_000, 1)  # the tick at 40 s follows the play reports: no beat
    run_for(20_000, 2)  # the page has been idle since: a beat at 60 s


# --- the trial page's layout, progress, errors and framing (issue 14) ------------------------

PHONE, DESKTOP = {"width": 390, "height": 844}, {"width": 1280, "height": 800}


def advance_until(client: Client, participant, kind: str, part: str | None = None, position: int | None = None) -> None:
    """Answer steps with the test client until the current one is ``kind`` (``part``, ``position``)."""
    from tests.study.helpers import advance

    for _ in range(500):
        participant.refresh_from_db()
        step = participant.current_step
        if step["kind"] == kind and part in (None, step.get("part")) and position in (None, step.get("position")):
            return
        assert advance(client, participant).status_code == 302
    raise AssertionError(f"never reached {kind} {part} {position}")


@pytest.fixture
def sized_page(browser, live_server):
    """Open pages at a given viewport; page errors fail the test."""
    opened = []

    def open_page(viewport: dict):
        page = browser.new_page(viewport=viewport)
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        opened.append((page, errors))
        return page

    yield open_page
    for page, errors in opened:
        page.goto("about:blank")
        page.wait_for_timeout(300)
        assert errors == [], errors
        page.close()


def participant_at(kind: str, part: str | None = None, position: int | None = None):
    """A started participant (virtual Pepper, SMALL counts) answered up to the given step."""
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    participant = start_participant(create_participants(create_study(counts=SMALL), 1)[0])
    advance_until(Client(), participant, kind, part, position)
    return participant


def open_step(page, live_server, participant) -> None:
    page.goto(f"{live_server.url}/p/{participant.code}/")
    page.wait_for_selector("main#step")
    if page.is_visible("#pepper"):  # (the Likert page's is collapsed: no robot until asked)
        page.wait_for_selector("#play-button:not([disabled])", timeout=30000)  # the robot is drawn
        page.evaluate("window.studyPepper.drawn()")


def in_viewport(page, selector: str) -> bool:
    """Whether every element of ``selector`` lies wholly inside the viewport as the page opens."""
    size = page.viewport_size
    boxes = [e.bounding_box() for e in page.query_selector_all(selector)]
    return bool(boxes) and all(b and b["x"] >= 0 and b["y"] >= 0 and b["x"] + b["width"] <= size["width"] + 0.5
                               and b["y"] + b["height"] <= size["height"] + 0.5 for b in boxes)


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["1280x800", "390x844"])
def test_the_rating_page_fits_one_screen(sized_page, live_server, artifacts_dir, viewport):
    """At 1280x800 and at 390x844 the rating page shows the robot, the slider instruction, the
    three sliders and Continue without scrolling (side by side on the desktop, stacked on the
    phone): the page is no taller and no wider than the screen."""
    page = sized_page(viewport)
    participant = participant_at("rate", "B", 1)
    open_step(page, live_server, participant)
    assert page.evaluate("window.scrollY") == 0
    for selector in ("#pepper", "#play-button", "[data-testid=slider-instruction]", ".slider-input", "#submit-button"):
        assert in_viewport(page, selector), selector
    assert len(page.query_selector_all(".slider-input")) == 3
    assert page.is_visible("[data-testid=slider-instruction]")
    assert "Click on each line" in page.inner_text("[data-testid=slider-instruction]")
    assert page.evaluate("document.documentElement.scrollWidth") <= viewport["width"]
    assert page.evaluate("document.documentElement.scrollHeight") <= viewport["height"]  # nothing to scroll to
    robot = page.locator("#pepper").bounding_box()
    first = page.locator(".slider-input").first.bounding_box()
    if viewport is DESKTOP:
        assert robot["x"] + robot["width"] <= first["x"]  # beside
    else:
        assert robot["y"] + robot["height"] <= first["y"]  # above
    page.screenshot(path=str(artifacts_dir / f"study-rate-{viewport['width']}x{viewport['height']}.png"))


def test_untouched_sliders_forced_show_each_error_once(sized_page, live_server, artifacts_dir):
    """Continue forced with the three sliders untouched: the page comes back with one message per
    slider, each once, and no "This field is required."; Continue stays on the 1280x800 screen."""
    from study import protocol

    page = sized_page(DESKTOP)
    participant = participant_at("rate", "B", 1)
    open_step(page, live_server, participant)
    page.evaluate("document.getElementById('submit-button').disabled = false")
    page.click("#submit-button")
    page.wait_for_selector("[data-testid=errors]")
    text = page.inner_text("[data-testid=errors]")
    for _, left, right in protocol.SLIDERS:
        assert text.count(f"Please set the {left} – {right} slider.") == 1, text
    assert "required" not in text
    assert in_viewport(page, "#submit-button")  # the errors do not push Continue off the screen
    page.wait_for_selector("#play-button:not([disabled])", timeout=30000)
    page.screenshot(path=str(artifacts_dir / "study-rate-errors.png"))


STEPS_WITH_PROGRESS = [
    ("consent", None, None, "Information and consent"),
    ("demographics", None, None, "About you"),
    ("intro", "A", None, "Part A"),
    ("watch", "A", 1, "Part A, series 1 of 2"),
    ("godspeed", "A", 1, "Part A, series 1 of 2"),
    ("intro", "practice", None, "Part B: practice"),
    ("rate", "practice", 1, "Part B: practice, trial 1 of 1"),
    ("intro", "B", None, "Part B"),
    ("rate", "B", 4, "Part B, trial 4 of 9"),
    ("likert", "B", 4, "Part B, trial 4 of 9"),
    ("godspeed", "C", 2, "Part C, series 2 of 2"),
    ("debrief", None, None, "Finished"),
]


def test_every_page_shows_a_progress_bar_and_line(sized_page, live_server, artifacts_dir):
    """Consent, demographics, the intros, the Godspeed, rating and Likert pages and the debrief
    each show the thin progress bar at its step (counted from 1, full on the debrief) and the
    line in the protocol's words ("Part B, trial 4 of 9")."""
    page = sized_page(DESKTOP)
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    participant = start_participant(create_participants(create_study(counts=SMALL), 1)[0])
    client = Client()
    total = len(participant.steps)
    for kind_, part, position, label in STEPS_WITH_PROGRESS:
        advance_until(client, participant, kind_, part, position)
        open_step(page, live_server, participant)
        assert page.is_visible("[data-testid=progress-bar]") and in_viewport(page, "[data-testid=progress-bar]")
        assert page.inner_text("[data-testid=progress]") == label
        value = int(page.get_attribute("[data-testid=progress-bar]", "value"))
        assert (value, int(page.get_attribute("[data-testid=progress-bar]", "max"))) == (participant.step + 1, total)
        bar = page.locator("[data-testid=progress-bar]").bounding_box()
        assert bar["height"] <= 8 and bar["width"] >= 0.9 * DESKTOP["width"]  # thin, the page's width
        name = "-".join(str(x) for x in (kind_, part, position) if x is not None)
        page.screenshot(path=str(artifacts_dir / f"study-progress-{name}.png"))
    assert value == total


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["1280x800", "390x844"])
def test_godspeed_radio_columns_line_up(sized_page, live_server, artifacts_dir, viewport):
    """The Godspeed page's two tables (anthropomorphism, animacy) put their five radio columns at
    the same x positions, row for row, and list the items in the published order (with
    Artificial - Lifelike in both)."""
    from study import protocol

    page = sized_page(viewport)
    participant = participant_at("godspeed")
    open_step(page, live_server, participant)
    tables = page.query_selector_all("table.differential")
    assert len(tables) == 2
    columns = []
    for table, (scale, items) in zip(tables, protocol.GODSPEED_SCALES.items()):
        rows = table.query_selector_all("tr")
        assert [r.query_selector("th.left").inner_text() for r in rows] == [left for _, left, _ in items]
        for row in rows:
            boxes = [i.bounding_box() for i in row.query_selector_all("input[type=radio]")]
            columns.append([b["x"] + b["width"] / 2 for b in boxes])
    assert all(len(c) == protocol.GODSPEED_POINTS for c in columns)
    for c in columns[1:]:
        assert max(abs(a - b) for a, b in zip(c, columns[0])) <= 1.0, (c, columns[0])
    assert page.evaluate("document.documentElement.scrollWidth") <= viewport["width"]
    page.screenshot(path=str(artifacts_dir / f"study-godspeed-{viewport['width']}x{viewport['height']}.png"), full_page=True)


def test_the_experience_scale_is_one_line_on_a_phone(sized_page, live_server, artifacts_dir):
    """At 390 px the 0-10 robot-experience scale keeps its eleven points on one line, inside the
    screen, with its end words under the ends."""
    page = sized_page(PHONE)
    participant = participant_at("demographics")
    open_step(page, live_server, participant)
    points = [e.bounding_box() for e in page.query_selector_all("input[name=robot_experience]")]
    assert len(points) == 11
    assert max(b["y"] for b in points) - min(b["y"] for b in points) <= 1.0
    assert min(b["x"] for b in points) >= 0 and max(b["x"] + b["width"] for b in points) <= PHONE["width"]
    assert [b["x"] for b in points] == sorted(b["x"] for b in points)
    ends = page.locator(".scale-0-10 .ends").bounding_box()
    assert ends["y"] >= max(b["y"] + b["height"] for b in points)
    page.locator("[data-testid=experience-scale]").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts_dir / "study-demographics-390x844.png"), full_page=True)


def robot_box(png: bytes) -> tuple[int, int, int, int, int, int]:
    """(top, bottom, left, right, height, width) in pixels of the robot drawn in a screenshot of
    the stage: what is neither the wall, nor the floor, nor the robot's shadow (the shadow is the
    floor under an 18 % black disc), nor a blend of two of them (anti-aliased edges), nor the
    page's white in the stage's rounded corners."""
    import io

    import numpy as np
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(float)
    h, w, _ = img.shape
    wall, floor = img[3, w // 2], img[h - 4, 12]
    shadow, white = np.round(floor * 0.82), np.array([255.0, 255.0, 255.0])

    def blend_of(a, b, tol=4.0):
        d = b - a
        t = np.clip(((img - a) @ d) / max(float(d @ d), 1e-9), 0, 1)
        return np.abs(img - (a + t[..., None] * d)).max(axis=2) <= tol

    robot = ~(blend_of(wall, floor) | blend_of(floor, shadow) | blend_of(wall, white) | blend_of(floor, white))
    rows = np.nonzero(robot.sum(axis=1) >= 3)[0]
    cols = np.nonzero(robot.sum(axis=0) >= 3)[0]
    return rows.min(), rows.max() + 1, cols.min(), cols.max() + 1, h, w


# Both arms forward and out, the wrists 0.36 m to the sides and 0.25 m forward (robot.kinematics):
# a little wider than any REBL animation reaches (0.33 m).
REACH_POSE = {"LShoulderPitch": 0.2, "RShoulderPitch": 0.2, "LShoulderRoll": 0.6, "RShoulderRoll": -0.6,
              "LElbowRoll": -0.05, "RElbowRoll": 0.05, "LElbowYaw": 0.0, "RElbowYaw": 0.0}
NARROW = {"width": 780, "height": 800}  # the narrowest side-by-side layout: a tall, narrow stage


def test_the_virtual_pepper_is_framed_large(sized_page, live_server, artifacts_dir):
    """On the 1280x800 rating page the drawn robot is over 400 px tall (274 px in the old 330 px
    stage) and its bounding box covers a fifth of the stage (a tenth before)."""
    page = sized_page(DESKTOP)
    open_step(page, live_server, participant_at("rate", "B", 1))
    png = page.locator("#pepper").screenshot(path=str(artifacts_dir / "study-pepper-1280x800.png"))
    top, bottom, left, right, h, w = robot_box(png)
    assert bottom - top >= 400 and (bottom - top) >= 0.8 * h, (top, bottom, h)
    assert (bottom - top) * (right - left) >= 0.2 * h * w, (top, bottom, left, right, h, w)


@pytest.mark.parametrize("viewport", [DESKTOP, NARROW, PHONE], ids=["1280x800", "780x800", "390x844"])
def test_the_virtual_pepper_is_never_cut_off(sized_page, live_server, artifacts_dir, viewport):
    """Whatever the stage's shape, the robot's reach stays in the picture: with the arms
    forward and out (wider than any REBL animation) the drawn robot keeps clear of every edge
    of the stage, on a tall and narrow stage too (where the view widens to the reach)."""
    import json

    page = sized_page(viewport)
    open_step(page, live_server, participant_at("rate", "B", 1))
    page.evaluate(f"window.studyPepper.setPosture({json.dumps(REACH_POSE)}); window.studyPepper.drawn()")
    png = page.locator("#pepper").screenshot(
        path=str(artifacts_dir / f"study-pepper-reach-{viewport['width']}x{viewport['height']}.png"))
    top, bottom, left, right, h, w = robot_box(png)
    assert top >= 3 and left >= 3 and right <= w - 3 and bottom <= h - 3, (top, bottom, left, right, h, w)
    assert bottom - top >= 0.6 * h  # and still large
