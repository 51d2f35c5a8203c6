"""The rating sliders in headless Chromium: only a choice sets a slider (a pointer on the line or
a key that moves it), never focus, Tab or Shift+Tab; the thumb stays hidden until then; what is
stored is what was chosen, with each slider's first-touch time and value."""
from __future__ import annotations

import pytest
from django.test import Client

from study.models import Trial
from study.participant.plan import create_participants, start_participant
from tests.study.conftest import SMALL
from tests.study.factories import create_stimuli, create_study
from tests.study.helpers import run_to
from tests.study.test_participant_browser import page, play_and_wait  # noqa: F401  (the page fixture)

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]
NAMES = ("valence", "arousal", "dominance")


def open_rating(page, live_server):
    """A participant on their first rating trial in the browser, its animation played to the end;
    returns the trial."""
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))  # 0.32 s animations
    participant = start_participant(create_participants(create_study(counts=SMALL), 1)[0])
    run_to(Client(), participant, "rate")
    page.goto(f"{live_server.url}/p/{participant.code}/")
    play_and_wait(page)
    page.wait_for_function("!document.querySelector('.slider-input').disabled")
    return Trial.objects.get(participant=participant, part="practice", position=1)


def hidden_fields(page) -> dict[str, str]:
    """The values the form would post for the sliders (value, first value, first-touch time)."""
    return page.evaluate("""() => Object.fromEntries(
        Array.from(document.querySelectorAll('#sliders input[type=hidden]')).map((i) => [i.name, i.value]))""")


def untouched(page) -> list[bool]:
    """Per slider: whether its thumb is still hidden (the "untouched" class)."""
    return page.evaluate("() => Array.from(document.querySelectorAll('.slider-input')).map((s) => s.classList.contains('untouched'))")


def focused_slider(page) -> int | None:
    """Which slider has the keyboard focus (0-2), None when none has."""
    return page.evaluate("() => { const i = Array.from(document.querySelectorAll('.slider-input')).indexOf(document.activeElement); return i < 0 ? null : i; }")


def test_tabbing_through_the_sliders_sets_nothing(page, live_server):
    """Tab onto each slider, past the last and back with Shift+Tab, and press Enter on one: no
    slider is set (the hidden fields stay empty, the thumbs hidden), Continue stays disabled and
    nothing is stored for the trial."""
    trial = open_rating(page, live_server)
    page.focus("#play-button")
    visited = set()
    for _ in range(6):  # onto the three sliders and beyond
        page.keyboard.press("Tab")
        visited.add(focused_slider(page))
    for _ in range(6):
        page.keyboard.press("Shift+Tab")
        visited.add(focused_slider(page))
    assert {0, 1, 2} <= visited  # the keyboard really went over every slider
    page.focus(".affective-slider[data-name=arousal] .slider-input")
    page.keyboard.press("Enter")  # implicit submission: the disabled Continue keeps it off
    page.keyboard.press("Space")
    page.wait_for_timeout(300)
    assert all(v == "" for v in hidden_fields(page).values()), hidden_fields(page)
    assert untouched(page) == [True, True, True]
    assert page.is_disabled("#submit-button")
    trial.refresh_from_db()
    assert trial.rated_at is None and trial.valence is None and trial.valence_touch_ms is None


def test_keys_and_pointer_set_the_sliders_and_store_what_was_chosen(page, live_server):
    """Arrow keys set valence, End (pressed twice: the second changes nothing) sets arousal, a
    click exactly at the middle of the line (where the hidden thumb sits, so the value does not
    change) sets dominance: each thumb appears at its own choice, Continue unlocks only after the
    third, and the stored values, first values and first-touch times are those choices."""
    trial = open_rating(page, live_server)
    sliders = page.query_selector_all(".slider-input")
    page.focus("#play-button")
    page.keyboard.press("Tab")
    assert focused_slider(page) == 0
    for _ in range(3):
        page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowLeft")
    assert untouched(page) == [False, True, True]
    page.keyboard.press("Tab")
    page.keyboard.press("End")
    page.keyboard.press("End")
    assert untouched(page) == [False, False, True]
    assert page.is_disabled("#submit-button")  # one left
    box = sliders[2].bounding_box()
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    assert untouched(page) == [False, False, False]
    fields = hidden_fields(page)
    assert (fields["valence"], fields["valence_first"]) == ("0.52", "0.51")
    assert (fields["arousal"], fields["arousal_first"]) == ("1.00", "1.00")
    assert (fields["dominance"], fields["dominance_first"]) == ("0.50", "0.50")
    assert page.is_enabled("#submit-button")
    page.click("#submit-button")
    page.wait_for_selector("main.step-likert")
    trial.refresh_from_db()
    assert (trial.valence, trial.arousal, trial.dominance) == (0.52, 1.0, 0.5)
    assert (trial.valence_first, trial.arousal_first, trial.dominance_first) == (0.51, 1.0, 0.5)
    touches = [trial.valence_touch_ms, trial.arousal_touch_ms, trial.dominance_touch_ms]
    assert all(t is not None and t > 0 for t in touches) and touches == sorted(touches)


def test_dragging_sets_the_value_where_the_pointer_is_let_go(page, live_server):
    """A drag on the line (press at a quarter, let go at three quarters) stores the value where it
    was let go, and the value where it was first pressed as the first value."""
    trial = open_rating(page, live_server)
    sliders = page.query_selector_all(".slider-input")
    for s, (start, end) in zip(sliders, [(0.25, 0.75), (0.8, 0.8), (0.6, 0.1)]):
        box = s.bounding_box()
        y = box["y"] + box["height"] / 2
        page.mouse.move(box["x"] + box["width"] * start, y)
        page.mouse.down()
        page.mouse.move(box["x"] + box["width"] * end, y, steps=5)
        page.mouse.up()
    fields = hidden_fields(page)
    page.click("#submit-button")
    page.wait_for_selector("main.step-likert")
    trial.refresh_from_db()
    for name, (start, end) in zip(NAMES, [(0.25, 0.75), (0.8, 0.8), (0.6, 0.1)]):
        assert abs(getattr(trial, name) - end) < 0.06, (name, fields)
        assert abs(getattr(trial, f"{name}_first") - start) < 0.06, (name, fields)
        assert str(getattr(trial, name)) == str(float(fields[name]))
