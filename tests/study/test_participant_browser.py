"""One participant through every view of the real pages in headless Chromium, with the virtual
Pepper: plays, drags sliders, answers, refreshes mid-trial and resumes. A screenshot of each kind
of view goes to artifacts/ (study-*.png)."""
from __future__ import annotations


import pytest

from django.test import Client

from study.models import Play, Trial
from study.plan import create_participants, start_participant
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
    shot(page, artifacts_dir, "welcome", taken)
    page.click("#start-button")
    refreshed = False
    client = Client()
    for _ in range(80):
        page.wait_for_selector("main#step")
        k = kind(page)
        participant.refresh_from_db()
        step = participant.current_step
        if step["kind"] == "rate" and step["part"] == "B" and step["position"] == 2:
            # Every kind of view has been taken in the browser: the other Part B trials go through
            # the same views with the test client, then the browser resumes at Part C.
            run_to(client, participant, "intro", "C")
            page.reload()
            continue
        if k == "debrief":
            shot(page, artifacts_dir, "debrief", taken)
            break
        if k == "consent":
            shot(page, artifacts_dir, "consent", taken)
            page.check("input[name=agree]")
            page.click("button[type=submit]")
            page.wait_for_selector("main.step-demographics")
            page.go_back()  # the back button shows the current step, not the answered one
            page.wait_for_selector("main#step")
            assert kind(page) == "demographics"
            continue
        elif k == "demographics":
            page.fill("input[name=age]", "31")
            page.check("input[name=sex][value=X]")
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
                page.wait_for_selector("main#step")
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
    from study import robot_play
    from study.plan import start_participant

    robot = FlakyRobot(seconds=1.5)
    monkeypatch.setattr(robot_play, "robot_for", lambda address: robot)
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
