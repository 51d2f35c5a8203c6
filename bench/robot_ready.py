"""How long a participant waits for the robot: per trial page, the time from navigation to the
moment Play is enabled (the virtual Pepper drawn), in headless Chromium against the production
server on loopback.

    python bench/robot_ready.py [--pages 30] [--frames 50]

Builds a scratch SQLite database with small synthetic stimuli (``--frames`` frames each, 25 fps)
and one study (the small counts of the tests), starts ``bin/serve`` as load_study.py does
(gunicorn, WhiteNoise static files, production settings; plain HTTP on localhost, which
Chromium treats as a secure origin, so the Secure cookies work without a TLS proxy), and walks one participant through the
study in Chromium: every page answered as a person would (Play pressed and waited for, sliders
set, radios checked). On each watch and rating page it reads ``performance.now()`` at
the moment the page script enabled Play (a MutationObserver installed before any page script),
which counts from the navigation's start, and when the stage showed its poster frame (the robot
as an earlier page drew it, shown while this page's robot is built). It prints each page's figure, then the median and the
max of the pages after the first (the first page pays for the cold caches: it is printed apart).
The Likert pages open with "Watch again" collapsed (no robot built unless asked): for them it
prints when the statements are usable (the page interactive).
"""
from __future__ import annotations

import argparse
import os
import secrets
import signal
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench.load_study import _free_port, start_server, stop_server  # noqa: E402
from tests.conftest import CHROMIUM_ARGS  # noqa: E402

SMALL = {"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1}

# Runs before any page script: notes when #play-button is first enabled after the page script
# disabled it (the template renders it enabled; participant.js disables it until the robot is drawn).
WATCH_PLAY = """
window.__playEnabledAt = null;
window.__posterAt = null;
new MutationObserver((records) => {
  for (const r of records) {
    if (r.target.id === "play-button" && !r.target.disabled && window.__playEnabledAt === null) {
      window.__playEnabledAt = performance.now();
    }
    if (r.target.id === "pepper" && r.target.style.backgroundImage && window.__posterAt === null) {
      window.__posterAt = performance.now();
    }
  }
}).observe(document, { subtree: true, attributes: true, attributeFilter: ["disabled", "style"] });
"""


def setup_study(frames: int) -> str:
    """Migrate the scratch database, make stimuli and a study with one participant: its code."""
    import django

    django.setup()
    from django.core.management import call_command

    from study.participant.plan import create_participants
    from tests.study.factories import create_stimuli, create_study

    call_command("migrate", verbosity=0)
    call_command("createcachetable", verbosity=0)
    create_stimuli(n_frames=frames, n_designed=6, longitudes=range(1))
    return create_participants(create_study(counts=SMALL), 1)[0].code


def answer(page) -> None:
    """Answer the page shown as a participant would and submit it."""
    k = page.get_attribute("main#step", "data-kind")
    if k == "welcome":
        page.click("#start-button")
        return
    if k == "consent":
        page.check("input[name=agree]")
    elif k == "demographics":
        page.fill("input[name=age]", "31")
        page.check("input[name=sex]")
        page.check("input[name=robot_experience][value='4']")
    elif k == "godspeed":
        for row in page.query_selector_all("table.differential tr"):
            inputs = row.query_selector_all("input")
            if inputs:
                inputs[3].check()
    elif k in ("watch", "rate"):
        page.click("#play-button")
        page.wait_for_selector("#robot-status.finished", timeout=60000)
        if k == "rate":
            for i, slider in enumerate(page.query_selector_all(".slider-input")):
                box = slider.bounding_box()
                page.mouse.click(box["x"] + box["width"] * (0.2 + 0.3 * i), box["y"] + box["height"] / 2)
    if k == "likert":
        for fieldset in page.query_selector_all("fieldset.likert"):
            fieldset.query_selector_all("input[type=radio]")[2].check()
    page.click("button[type=submit]")


def walk(base: str, code: str, max_pages: int) -> list[tuple[str, float, float | None]]:
    """(kind, ms from navigation to Play enabled, ms to the poster frame or None) per watch and
    rating page, in the order met."""
    from playwright.sync_api import sync_playwright

    figures: list[tuple[str, float]] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.add_init_script(WATCH_PLAY)
        page.goto(f"{base}/p/{code}/")
        if not page.query_selector("main#step"):
            raise RuntimeError(f"no participant page at {page.url}: {page.inner_text('body')[:300]}")
        while len(figures) < max_pages:
            if not page.query_selector("main#step"):
                raise RuntimeError(f"no participant page at {page.url}: {page.inner_text('body')[:300]}")
            k = page.get_attribute("main#step", "data-kind")
            if k == "debrief":
                break
            if k == "likert":
                # "Watch again" is collapsed: no robot is built unless asked; the statements are
                # answerable once the page is interactive.
                ms = page.evaluate("() => performance.getEntriesByType('navigation')[0].domInteractive")
                print(f"  (likert: robot collapsed; statements usable after {ms:.0f} ms)", flush=True)
            elif k in ("watch", "rate"):
                page.wait_for_function("() => window.__playEnabledAt !== null", timeout=60000)
                ms = page.evaluate("() => window.__playEnabledAt")
                poster = page.evaluate("() => window.__posterAt")
                figures.append((k, ms, poster))
                shown = f"poster frame after {poster:5.0f} ms" if poster is not None else "no poster frame"
                print(f"  page {len(figures):3d} {k:7s} play enabled after {ms:7.0f} ms; {shown}", flush=True)
            with page.expect_navigation():
                answer(page)
        browser.close()
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pages", type=int, default=30, help="trial pages to measure (at most a whole run)")
    parser.add_argument("--frames", type=int, default=50, help="frames per synthetic animation (25 fps)")
    args = parser.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    scratch = Path(tempfile.mkdtemp(prefix="robot_ready_"))
    env = {k: v for k, v in os.environ.items() if k not in ("DATABASE_URL", "SQLITE_PATH")}
    env.update(SQLITE_PATH=str(scratch / "bench.sqlite3"), DJANGO_SETTINGS_MODULE="config.settings_production",
               SECRET_KEY=secrets.token_urlsafe(50), ALLOWED_HOSTS="127.0.0.1,localhost", SECURE_SSL_REDIRECT="false",
               STUDY_LOG_LEVEL="WARNING", VAR_DIR=str(scratch / "var"))
    os.environ.clear()
    os.environ.update(env)
    server = None
    try:
        code = setup_study(args.frames)
        port = _free_port()
        server = start_server(env, port, workers=2, threads=4, log=scratch / "server.log")
        # "localhost" (loopback): Chromium keeps the Secure cookies of plain-HTTP localhost, not of 127.0.0.1.
        figures = walk(f"http://localhost:{port}", code, args.pages)
    finally:
        if server is not None:
            stop_server(server)
    if len(figures) < 2:
        print("fewer than two trial pages measured")
        return 1
    rest = [ms for _, ms, _ in figures[1:]]
    posters = [p for _, _, p in figures[1:] if p is not None]
    print(f"first trial page: {figures[0][1]:.0f} ms (cold caches)")
    if posters:
        print(f"poster frame on {len(posters)} of {len(rest)} later pages: median {statistics.median(posters):.0f} ms, "
              f"max {max(posters):.0f} ms")
    print(f"pages 2..{len(figures)} ({len(rest)}): median {statistics.median(rest):.0f} ms, max {max(rest):.0f} ms "
          f"(target: 300 ms); load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
