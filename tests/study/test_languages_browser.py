"""The participant's language in headless Chromium: a whole run of a German study, checked page by
page for English left over (the pages' text and what participant.js writes on them), with
screenshots (artifacts/de-*.png); and a trial page laid out right to left (dir="rtl")."""
from __future__ import annotations

import pytest
from django.test import Client

from study.models import Trial
from study.participant.plan import create_participants, start_participant
from tests.study.conftest import SMALL
from tests.study.factories import create_stimuli, create_study
from tests.study.helpers import run_to
from tests.study.language_helpers import compiled_catalogues, english_left, german_catalogue, page_text
from tests.study.test_participant_browser import browser_steps, drag, next_page, page, play_and_wait

__all__ = ["compiled_catalogues", "page"]  # fixtures, used by being imported (page: fails on a page error)
pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


def no_english(page, catalogue, where: str) -> None:
    """The page as it stands (after its script ran) shows no English msgid whose German differs."""
    assert page.get_attribute("html", "lang") == "de", where
    left = english_left(page_text(page.content()), catalogue)
    assert left == [], f"{where}: English left on the page: {left}"


def test_a_whole_participant_run_in_german(page, live_server, artifacts_dir):
    """A German study from welcome to debrief in Chromium: every page, and every state the script
    puts it in (loading, playing, finished, the sliders' hints), reads German with no English
    msgid left; the answers are stored as in English. (Part B's trials after the first go
    through the same views with the test client.)"""
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))  # 0.32 s animations
    study = create_study(name="de-run", counts=SMALL, language="de")
    participant = create_participants(study, 1)[0]
    catalogue = german_catalogue()
    taken: set[str] = set()

    def shot(name: str) -> None:
        if name not in taken:
            taken.add(name)
            page.screenshot(path=str(artifacts_dir / f"de-{name}.png"), full_page=True)

    page.goto(f"{live_server.url}/p/{participant.code}/")
    next_page(page)  # the welcome page, taken: the steps after it are swapped in
    assert page.inner_text("#start-button") == "Starten"
    no_english(page, catalogue, "welcome")
    shot("welcome")
    page.click("#start-button")
    for k in browser_steps(page, live_server, participant):
        step = participant.current_step
        no_english(page, catalogue, f"{k} (step {participant.step})")
        if k == "debrief":
            assert "Vielen Dank!" in page.inner_text("h1")
            shot("debrief")
            break
        if k == "consent":
            assert "Wir laden Sie ein" in page.inner_text(".consent-text")
            # Without the tick (the browser's own check lifted): the server refuses, in German.
            page.evaluate("document.querySelector('input[name=agree]').required = false")
            page.click("button[type=submit]")
            next_page(page)  # the refused page, swapped in
            assert "Bitte setzen Sie das Häkchen" in page.inner_text("[data-testid=errors]")
            no_english(page, catalogue, "consent refused")
            shot("consent-refused")
            page.check("input[name=agree]")
        elif k == "demographics":
            page.fill("input[name=age]", "31")
            page.check("input[name=sex][value=N]")
            page.check("input[name=robot_experience][value='6']")
            shot("demographics")
        elif k == "intro":
            shot(f"intro-{step['part']}")
        elif k == "watch":
            page.wait_for_selector("#pepper canvas")
            play_and_wait(page)
            assert page.inner_text("#robot-status") == "Fertig."
            assert page.inner_text("#play-button") == "▶ Animationen noch einmal abspielen"
            no_english(page, catalogue, "watch played")
            shot("watch")
        elif k == "godspeed":
            for row in page.query_selector_all("table.differential tr"):
                row.query_selector_all("input")[3].check()
            shot("godspeed")
        elif k == "rate":
            assert page.inner_text("h1") == "Wie fühlt sich der Roboter?"
            assert page.inner_text("#submit-hint") == "Spielen Sie die Animation bis zum Ende ab, um die Schieberegler freizugeben."
            play_and_wait(page)
            sliders = page.query_selector_all(".slider-input")
            drag(page, sliders[0], 0.2)
            assert page.inner_text("#submit-hint") == "Bitte stellen Sie jeden Schieberegler ein (noch 2)."
            no_english(page, catalogue, "rate, one slider set")
            shot("rate-one-touched")
            drag(page, sliders[1], 0.7)
            drag(page, sliders[2], 0.5)
            assert page.inner_text("#submit-hint") == "Sie können die Schieberegler ändern, bis Sie auf Weiter drücken."
            shot("rate-done")
        elif k == "likert":
            page.click("#watch-again-button")  # the robot panel opens collapsed
            play_and_wait(page)
            page.check("input[name=attention][value='4']")
            page.check("input[name=emotion][value='2']")
            shot("likert")
        page.click("button[type=submit]")
    else:
        pytest.fail("never reached the debrief")
    participant.refresh_from_db()
    assert participant.status == "completed" and participant.language == "de"
    rated = Trial.objects.filter(participant=participant, kind="rating", answered_at__isnull=False)
    assert rated.count() == 10
    assert {"welcome", "consent-refused", "demographics", "watch", "godspeed", "rate-done", "likert", "debrief"} <= taken


def test_a_trial_page_laid_out_right_to_left(page, live_server, artifacts_dir, settings):
    """A study in a right-to-left language (Hebrew here: Django marks it bidi) renders
    <html dir="rtl">, and the rating page does not break: the robot, the three sliders and
    Continue are all on the screen and none overlaps another; each slider's end words and icons
    sit at the ends its values run to (the left word where 0 is)."""
    settings.LANGUAGES = [*settings.LANGUAGES, ("he", "עברית")]
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    study = create_study(name="rtl", counts=SMALL, language="he")
    participant = start_participant(create_participants(study, 1)[0])
    run_to(Client(), participant, "rate")
    page.goto(f"{live_server.url}/p/{participant.code}/")
    assert page.get_attribute("html", "dir") == "rtl" and page.get_attribute("html", "lang") == "he"
    assert page.evaluate("getComputedStyle(document.querySelector('.trial-layout')).direction") == "rtl"
    page.wait_for_selector("#pepper canvas")
    play_and_wait(page)
    sliders = page.query_selector_all(".slider-input")
    drag(page, sliders[0], 0.9)  # near the right end: in RTL the low end
    for s, fraction in zip(sliders[1:], (0.3, 0.5)):
        drag(page, s, fraction)
    assert page.is_enabled("#submit-button")
    page.screenshot(path=str(artifacts_dir / "rtl-rate.png"), full_page=True)

    width = page.viewport_size["width"]
    boxes = {"robot": page.query_selector(".robot-panel").bounding_box(),
             "continue": page.query_selector("#submit-button").bounding_box()}
    for i, box in enumerate(page.query_selector_all(".affective-slider")):
        boxes[f"slider{i}"] = box.bounding_box()
    for name, b in boxes.items():
        assert b["width"] > 40 and b["height"] > 20, name
        assert b["x"] >= 0 and b["x"] + b["width"] <= width + 1, f"{name} runs off the screen: {b}"
    names = list(boxes)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            A, B = boxes[a], boxes[b]
            overlap = (min(A["x"] + A["width"], B["x"] + B["width"]) - max(A["x"], B["x"]) > 1 and
                       min(A["y"] + A["height"], B["y"] + B["height"]) - max(A["y"], B["y"]) > 1)
            assert not overlap, f"{a} overlaps {b}: {A} {B}"
    # The valence slider pressed near its right end reads low (Displeased), and its Displeased
    # icon and end word are on the right.
    valence = float(page.input_value("input[name=valence]"))
    assert valence < 0.3, valence
    first = page.query_selector(".affective-slider")
    icons = first.query_selector_all(".slider-icon")
    ends = first.query_selector_all(".slider-ends span")
    assert icons[0].bounding_box()["x"] > icons[1].bounding_box()["x"]
    assert ends[0].bounding_box()["x"] > ends[1].bounding_box()["x"]
    page.click("#submit-button")
    page.wait_for_selector("main.step-likert")
    trial = Trial.objects.get(participant=participant, part="practice", position=1)
    assert trial.valence < 0.3
