"""The virtual Pepper in headless Chromium (Playwright): drawn, posable, on time."""
from __future__ import annotations

import io
import json

import numpy as np
import pytest

from robot.kinematics import positions
from robot.pepper import JOINT_NAMES, LED_COLUMNS, NEUTRAL_FADE_S, STAND_INIT

from .conftest import wave_animation

pytestmark = pytest.mark.browser


@pytest.fixture
def page(browser, live_server):
    """The bare virtual Pepper page, loaded, with page errors collected."""
    page = browser.new_page(viewport={"width": 800, "height": 700})
    errors: list[str] = []
    external: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: external.append(r.url) if not r.url.startswith(live_server.url) else None)
    page.goto(f"{live_server.url}/robot/virtual/")
    page.wait_for_selector("body[data-ready='1']", timeout=30000)  # the robot has been drawn
    page.evaluate("pepper.drawn()")  # ... and redrawn after any change of the layout
    yield page
    assert errors == [], errors
    assert [u for u in external if not u.startswith("data:")] == [], "the page fetched from outside the server"
    page.close()


def _pixels(page) -> np.ndarray:
    from PIL import Image

    png = page.locator("#pepper").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def test_page_renders_a_pepper(page, artifacts_dir):
    """The canvas shows a robot: white body, the dark tablet on its chest, not a blank canvas."""
    page.locator("#pepper").screenshot(path=str(artifacts_dir / "virtual_pepper_standinit.png"))
    img = _pixels(page)
    background = img[2, 2]
    differs = np.abs(img - background).sum(axis=2) > 30
    assert differs.mean() > 0.08  # the robot and the floor cover a good part of the view
    white = (img.min(axis=2) > 225).mean()
    assert white > 0.03  # the white shell
    h, w, _ = img.shape
    chest = img[int(h * 0.3):int(h * 0.37), int(w * 0.46):int(w * 0.54)]
    assert (chest.max(axis=2) < 70).mean() > 0.5  # the tablet's dark screen, centred on the chest


def test_changing_a_joint_moves_the_arm(page, artifacts_dir):
    """Raising the left shoulder changes the robot's left side of the picture (the viewer's
    right), not the other side."""
    page.evaluate("pepper.drawn()")
    before = _pixels(page)
    page.evaluate("pepper.setJoint('LShoulderPitch', -1.2); pepper.drawn()")
    page.locator("#pepper").screenshot(path=str(artifacts_dir / "virtual_pepper_left_arm_up.png"))
    after = _pixels(page)
    changed = np.abs(after - before).sum(axis=2) > 40
    w = changed.shape[1]
    assert changed[:, w // 2:].sum() > 2000
    assert changed[:, : int(w * 0.4)].sum() < changed[:, w // 2:].sum() * 0.05


def test_joint_chain_matches_the_python_kinematics(page):
    """The drawn hands and head are where robot.kinematics puts them (1 mm), for a posture."""
    posture = dict(STAND_INIT, LShoulderPitch=0.3, LShoulderRoll=0.6, LElbowYaw=-0.5, LElbowRoll=-1.0,
                   HipPitch=-0.3, HipRoll=0.2, KneePitch=0.2, HeadYaw=0.5, HeadPitch=0.3, RWristYaw=1.0)
    page.evaluate(f"pepper.setPosture({json.dumps(posture)})")
    ref = positions(posture)
    for link in ("l_gripper", "r_gripper", "CameraTop_frame", "Tablet_frame"):
        drawn = np.array(page.evaluate(f"pepper.linkPosition('{link}')"))
        assert np.linalg.norm(drawn - ref[link]) < 1e-3, link


def test_eye_leds_show_the_animation_colours(page, artifacts_dir):
    """Setting the 48 LED values lights the eye rings: all-red eyes put red pixels on the face."""
    red = [1.0 if c.endswith("R") else 0.0 for c in LED_COLUMNS]
    page.evaluate(f"pepper.setLeds({json.dumps(red)}); pepper.drawn()")
    page.locator("#pepper").screenshot(path=str(artifacts_dir / "virtual_pepper_red_eyes.png"))
    img = _pixels(page)
    h = img.shape[0]
    face = img[: int(h * 0.3)]
    reds = (face[..., 0] > 180) & (face[..., 1] < 80) & (face[..., 2] < 80)
    assert reds.sum() > 40
    assert page.evaluate("pepper.ledColour('L', 3)") == [1, 0, 0]
    # LED 2 of the right eye (90 degrees on from the top) sits on the nose side: towards the
    # middle of the picture from the right eye's centre (the right eye is on the viewer's left).
    w = img.shape[1]
    right_eye_x = np.nonzero(reds[:, : w // 2])[1].mean()
    green = [1.0 if c == "R2G" else 0.0 for c in LED_COLUMNS]
    page.evaluate(f"pepper.setLeds({json.dumps(green)}); pepper.drawn()")
    face = _pixels(page)[: int(h * 0.3)]
    greens = (face[..., 1] > 150) & (face[..., 0] < 90) & (face[..., 2] < 90)
    assert greens.sum() > 5
    assert np.nonzero(greens)[1].mean() > right_eye_x + 2


def test_eyes_are_neutral_at_rest_and_fade_to_neutral_after_a_play(page, artifacts_dir):
    """The eyes show the neutral colour (white) before anything is played, and after a play whose
    eyes are red to its last frame they fade back to it within NEUTRAL_FADE_S, on screen too."""
    assert page.evaluate("[0, 3, 7].map((k) => pepper.ledColour('R', k).concat(pepper.ledColour('L', k)))") == [[1, 1, 1] * 2] * 3
    anim = wave_animation(10)
    anim.leds[:] = [1.0 if c.endswith("R") else 0.0 for c in LED_COLUMNS]
    page.evaluate("(a) => pepper.load(a)", anim.to_dict())
    result = page.evaluate("async () => { const r = await pepper.play(); r.eyes = pepper.ledColour('R', 0); return r; }")
    assert result["completed"] is True
    assert result["eyes"][1] < 0.5  # still red-ish as the play ends: the fade starts there
    page.wait_for_timeout(int(NEUTRAL_FADE_S * 1000) + 200)
    assert page.evaluate("pepper.ledColour('L', 5)") == [1, 1, 1]
    page.evaluate("pepper.drawn()")
    page.locator("#pepper").screenshot(path=str(artifacts_dir / "virtual_pepper_neutral_eyes_after_play.png"))
    face = _pixels(page)[: int(_pixels(page).shape[0] * 0.3)]
    reds = (face[..., 0] > 180) & (face[..., 1] < 80) & (face[..., 2] < 80)
    assert reds.sum() < 5


def test_285_frames_play_in_11_4_s_within_one_frame(page):
    """A 285-frame animation at 25 fps plays in 11.4 s (within 40 ms), with start and end events."""
    anim = wave_animation(285)
    page.evaluate("(a) => { window.events = []; pepper.load(a);"
                  " pepper.events.addEventListener('start', () => events.push(['start', performance.now()]));"
                  " pepper.events.addEventListener('end', (e) => events.push(['end', performance.now(), e.detail.completed])); }",
                  anim.to_dict())
    result = page.evaluate("async () => await pepper.play()")
    assert result["completed"] is True
    assert abs(result["elapsed"] - 11.4) < 0.04
    (start, t0), (end, t1, completed) = page.evaluate("window.events")
    assert (start, end, completed) == ("start", "end", True)
    assert abs((t1 - t0) / 1000 - 11.4) < 0.04
    # Frames were drawn while playing (how many depends on the machine: bench/playback.py).
    stats = page.evaluate("pepper.renderStats()")
    assert stats["frames"] > 10
    # The last frame holds after the end.
    last = anim.joints[-1, JOINT_NAMES.index("LShoulderPitch")]
    assert page.evaluate("pepper.angles.LShoulderPitch") == pytest.approx(last, abs=1e-9)
    assert page.evaluate("pepper.mode") == "worker"  # drawn off the page's thread


def test_stop_ends_playback_early(page):
    """stop() ends a play: play() resolves with completed = false."""
    page.evaluate("(a) => pepper.load(a)", wave_animation(100).to_dict())
    result = page.evaluate("async () => { const p = pepper.play(); setTimeout(() => pepper.stop(), 300); return await p; }")
    assert result["completed"] is False and result["elapsed"] < 1.0


@pytest.fixture
def logged_in_page(browser, live_server, django_user_model):
    """A browser page with an experimenter's session cookie."""
    from django.conf import settings
    from django.test import Client

    user = django_user_model.objects.create_user("viewer-exp")
    client = Client()
    client.force_login(user)
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    host = live_server.url.split("//")[1].split(":")[0]
    context.add_cookies([{"name": settings.SESSION_COOKIE_NAME, "value": client.cookies[settings.SESSION_COOKIE_NAME].value,
                          "domain": host, "path": "/"}])
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    yield page
    assert errors == [], errors
    context.close()


@pytest.mark.django_db(transaction=True)
def test_viewer_plays_two_animations_side_by_side(logged_in_page, live_server, artifacts_dir):
    """In the viewer, an experimenter loads a generated animation into A and another into B and
    plays both together; each ends on its own."""
    from study.models import Stimulus
    from tests.study.factories import test_library

    library = test_library()
    Stimulus.from_animation(wave_animation(20, id="gen_negative_low_LD1_0"), "generated", library=library,
                            v_cond="negative", a_cond="low", axis="LD1").save()
    Stimulus.from_animation(wave_animation(30, amplitude=1.0, id="gen_positive_high_LD2_3"), "generated", library=library,
                            v_cond="positive", a_cond="high", axis="LD2").save()
    page = logged_in_page
    page.goto(f"{live_server.url}/robot/viewer/")
    page.wait_for_selector("body[data-ready='1']", timeout=30000)
    page.click("button[data-load='A'][data-animation='gen_negative_low_LD1_0']")
    page.click("button[data-load='B'][data-animation='gen_positive_high_LD2_3']")
    page.wait_for_function("() => document.querySelectorAll('.stage .state')[1].textContent === 'loaded'"
                           " && document.querySelectorAll('.stage .state')[0].textContent === 'loaded'", timeout=10000)
    page.evaluate("Promise.all([stages.A.pepper.ready, stages.B.pepper.ready])")
    page.click("#play-both")
    page.wait_for_function("() => [...document.querySelectorAll('.stage .state')].every(s => s.textContent.startsWith('ended'))",
                           timeout=15000)
    page.screenshot(path=str(artifacts_dir / "robot_viewer_side_by_side.png"))
    assert page.locator(".stage .name").all_text_contents() == ["gen_negative_low_LD1_0", "gen_positive_high_LD2_3"]


@pytest.mark.django_db(transaction=True)
def test_twin_view_mirrors_the_fake_pepper(logged_in_page, live_server, fake_pepper, django_user_model):
    """The twin view shows the posture the lab robot reports: moving the fake Pepper's head
    turns the virtual one's."""
    from study.models import Study

    owner = django_user_model.objects.get(username="viewer-exp")  # the twin shows one's own robots only
    Study.objects.create(name="lab", owner=owner, robot_address=fake_pepper.endpoint)
    fake_pepper.joints[JOINT_NAMES.index("HeadYaw")] = 0.5
    page = logged_in_page
    page.goto(f"{live_server.url}/robot/twin/?robot={fake_pepper.endpoint}")
    page.wait_for_function("() => window.pepper && Math.abs(window.pepper.angles.HeadYaw - 0.5) < 1e-6", timeout=15000)
    fake_pepper.joints[JOINT_NAMES.index("HeadYaw")] = -0.3
    page.wait_for_function("() => Math.abs(window.pepper.angles.HeadYaw + 0.3) < 1e-6", timeout=10000)


def test_the_virtual_pepper_follows_the_robots_timeline(page, rebl_dir):
    """Given the served JSON of a designed animation the robot slows locally (Loving_01), the
    virtual Pepper lasts what the robot's timeline lasts (plus the held last frame) and shows at
    each moment the pose the robot's timeline has then (its keys interpolated linearly)."""
    from generator.designed import designed_animations
    from robot.safety import make_safe
    from study.stimuli.served import encode

    anim = next(a for a in designed_animations(rebl_dir) if a.id == "Loving_01")
    safe = make_safe(anim)
    assert any("slowed frames" in w for w in safe.warnings)
    body = encode(anim.to_json())
    moments = [0.0, 1.0, 3.9, 4.0, 4.1, 4.2, float(safe.times[-1] - safe.ramp) - 0.01]
    result = page.evaluate("""async ([body, moments]) => {
        const { poseAt } = await import('/static/robot/pepper_body.js');
        const anim = pepper.load(body);
        const out = [];
        for (const t of moments) { const a = {}; poseAt(anim, t, a, new Float32Array(48)); out.push(a); }
        return { duration: anim.duration, poses: out };
    }""", [body, moments])
    assert result["duration"] == pytest.approx(safe.times[-1] - safe.ramp + 1 / anim.fps, abs=1e-6)
    for t, pose in zip(moments, result["poses"]):
        joints, _ = safe.posture_at(t + safe.ramp)
        np.testing.assert_allclose([pose[n] for n in JOINT_NAMES], joints, atol=1e-5)
