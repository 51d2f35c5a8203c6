"""The participant pages' details in Chromium (issue 24): demographics targets, Play beside
Continue, sliders kept across a reload, validation bubbles in the study's language, and the phone
Likert page with "Watch again" collapsed. Screenshots go to artifacts/ (details-*.png)."""
from __future__ import annotations

import pytest
from django.test import Client

from study.models import Trial
from study.participant.plan import create_participants, start_participant
from tests.study.conftest import SMALL
from tests.study.factories import create_stimuli, create_study
from tests.study.test_participant_browser import (DESKTOP, PHONE, advance_until, drag, in_viewport, open_step,  # noqa: F401
                                                 participant_at, play_and_wait, sized_page)

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


def test_demographics_radios_are_large_and_their_whole_label_clicks(sized_page, live_server, artifacts_dir):
    """Every sex and experience radio is at least 24 x 24 px, its label (the hit area) larger
    still, and a click on the label's words selects the answer; "Other" and "Prefer not to say"
    are two answers."""
    page = sized_page(PHONE)
    open_step(page, live_server, participant_at("demographics"))
    radios = page.query_selector_all("input[name=sex], input[name=robot_experience]")
    assert len(radios) == 4 + 11
    for radio in radios:
        box = radio.bounding_box()
        label = radio.evaluate_handle("r => r.closest('label')").as_element().bounding_box()
        assert box["width"] >= 24 and box["height"] >= 24, box
        assert label["width"] >= 24 and label["height"] >= 24, label
    labels = page.locator("input[name=sex]").evaluate_all("rs => rs.map(r => r.closest('label').innerText.trim())")
    assert labels == ["Female", "Male", "Other", "Prefer not to say"]
    page.click("text=Prefer not to say")
    assert page.is_checked("input[name=sex][value=N]")
    page.screenshot(path=str(artifacts_dir / "details-demographics-phone.png"), full_page=True)


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["desktop", "phone"])
def test_play_and_continue_sit_together(sized_page, live_server, artifacts_dir, viewport):
    """On the watch page Play and "Continue to the questions" share one row (on a phone, too
    narrow for both, Continue sits right under Play, both on the first screen); Continue opens
    after the series has played and submits the step."""
    page = sized_page(viewport)
    participant = participant_at("watch")
    open_step(page, live_server, participant)
    play, cont = page.locator("#play-button").bounding_box(), page.locator("#continue-button").bounding_box()
    if viewport is DESKTOP:
        assert abs((play["y"] + play["height"] / 2) - (cont["y"] + cont["height"] / 2)) < 4, (play, cont)
    else:
        assert 0 <= cont["y"] - (play["y"] + play["height"]) < 24, (play, cont)
        assert in_viewport(page, "#play-button") and in_viewport(page, "#continue-button")
    assert page.is_disabled("#continue-button")
    play_and_wait(page)
    page.screenshot(path=str(artifacts_dir / f"details-watch-{viewport['width']}.png"))
    step = participant.step
    page.click("#continue-button")
    page.wait_for_selector("main.step-godspeed, main.step-rate")
    participant.refresh_from_db()
    assert participant.step == step + 1


def test_slider_values_survive_a_reload_and_still_need_a_replay(sized_page, live_server, artifacts_dir):
    """Sliders set, then the page reloaded: the same values come back at once, locked until the
    animation has been replayed to its end; then Continue is open without touching them again,
    and the stored answer is what was set before the reload. Another trial starts afresh."""
    page = sized_page(DESKTOP)
    participant = participant_at("rate", "B", 1)
    open_step(page, live_server, participant)
    play_and_wait(page)
    for slider, at in zip(page.query_selector_all(".slider-input"), (0.2, 0.7, 0.5)):
        drag(page, slider, at)
    before = page.locator(".slider-input").evaluate_all("s => s.map(x => x.value)")
    page.reload()
    page.wait_for_selector("#play-button:not([disabled])", timeout=30000)
    assert page.locator(".slider-input").evaluate_all("s => s.map(x => x.value)") == before
    assert all(s.is_disabled() for s in page.query_selector_all(".slider-input"))
    assert page.is_disabled("#submit-button")
    play_and_wait(page)
    assert page.is_enabled("#submit-button")
    page.screenshot(path=str(artifacts_dir / "details-rate-after-reload.png"))
    trial_pk = int(page.get_attribute("main#step", "data-trial"))
    page.click("#submit-button")
    page.wait_for_selector("main.step-likert")
    trial = Trial.objects.get(pk=trial_pk)
    assert 0.1 < trial.valence < 0.35 and 0.6 < trial.arousal < 0.85
    advance_until(Client(), participant, "rate")  # the next rating trial
    open_step(page, live_server, participant)
    assert all("untouched" in (s.get_attribute("class") or "") for s in page.query_selector_all(".slider-input"))


def test_validation_bubbles_speak_the_studys_language(sized_page, live_server):
    """In a German study an English browser's bubbles are German: the unticked consent box, an
    age out of range, an unanswered choice."""
    page = sized_page(DESKTOP)
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    participant = start_participant(create_participants(create_study(counts=SMALL, language="de"), 1)[0])
    open_step(page, live_server, participant)
    page.click("button[type=submit]")
    assert page.eval_on_selector("input[name=agree]", "e => e.validationMessage") == \
        "Bitte setzen Sie hier ein Häkchen, um fortzufahren."
    page.check("input[name=agree]")
    assert page.eval_on_selector("input[name=agree]", "e => e.validationMessage") == ""
    page.click("button[type=submit]")
    page.wait_for_selector("main.step-demographics")
    page.fill("input[name=age]", "7")
    page.click("button[type=submit]")
    assert page.eval_on_selector("input[name=age]", "e => e.validationMessage") == \
        "Bitte geben Sie eine ganze Zahl von 18 bis 120 ein."
    page.fill("input[name=age]", "30")
    page.click("button[type=submit]")
    assert page.eval_on_selector("input[name=sex]", "e => e.validationMessage") == "Bitte wählen Sie eine dieser Antworten."
    assert page.get_attribute("main#step", "data-kind") == "demographics"


def test_the_phone_likert_page_fits_with_watch_again_collapsed(sized_page, live_server, artifacts_dir):
    """At 390 x 844 the Likert page shows both statements and Continue in one screen with no
    robot built; "Watch again" opens the robot panel, which plays."""
    page = sized_page(PHONE)
    open_step(page, live_server, participant_at("likert", "B", 1))
    assert not page.is_visible("#pepper") and page.evaluate("() => window.studyPepper === undefined")
    assert in_viewport(page, "fieldset.likert") and in_viewport(page, "#submit-button")
    assert in_viewport(page, "#watch-again-button")
    page.screenshot(path=str(artifacts_dir / "details-likert-phone.png"))
    page.click("#watch-again-button")
    page.wait_for_selector("#play-button:not([disabled])", timeout=30000)
    assert page.is_visible("#pepper canvas")
    play_and_wait(page)
    page.screenshot(path=str(artifacts_dir / "details-likert-phone-watch-again.png"), full_page=True)


def test_a_later_trial_page_shows_the_robot_at_once_as_a_poster_frame(sized_page, live_server, artifacts_dir):
    """The first trial page's drawn robot is kept as a poster frame; the next trial page at the
    same size shows it on the stage from its first script run, before its own robot is drawn,
    and a poster of the robot (not a blank image) is what it shows."""
    page = sized_page(DESKTOP)
    participant = participant_at("rate", "B", 1)
    open_step(page, live_server, participant)
    page.wait_for_function("() => Object.keys(localStorage).some(k => k.startsWith('rebl-poster|'))", timeout=20000)
    poster = page.evaluate("() => localStorage.getItem(Object.keys(localStorage).find(k => k.startsWith('rebl-poster|')))")
    assert poster.startswith("data:image/webp") and len(poster) > 3000  # an image with a robot in it
    advance_until(Client(), participant, "rate", "B", 2)
    page.goto(f"{live_server.url}/p/{participant.code}/", wait_until="domcontentloaded")
    assert page.eval_on_selector("#pepper", "e => getComputedStyle(e).backgroundImage").startswith('url("data:image/webp')
    page.screenshot(path=str(artifacts_dir / "details-poster-frame.png"))
    page.wait_for_selector("#play-button:not([disabled])", timeout=30000)
