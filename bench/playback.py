"""Playback timing of a 285-frame animation (11.4 s at 25 fps).

1. On the fake Pepper over libqi, in real time: calls sent by NaoqiRobot.play and the duration
   error of the robot's motion timeline against nominal; against the baseline of the dataset's
   own player (rebl-scripts: one setAngles and 16 fadeRGB per frame, sleep(0.015) in between),
   run in the same process on the same fake.
2. In headless Chromium: the virtual Pepper's frame rate and its duration error (start to end
   event) against 11.4 s, on the real static files served locally.

Run: python bench/playback.py [--runs N]   (target: duration errors within one frame, 40 ms)
"""
from __future__ import annotations

import argparse
import functools
import http.server
import statistics
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from robot.animation import Animation  # noqa: E402
from robot.fake_pepper import FakePepper  # noqa: E402
from robot.naoqi import NaoqiRobot  # noqa: E402
from robot.pepper import JOINT_NAMES, LED_COLUMNS, NEUTRAL_FADE_S, STAND_INIT, led_group  # noqa: E402
from robot.qi_link import Link  # noqa: E402

N_FRAMES, FPS = 285, 25.0
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def bench_animation() -> Animation:
    """285 frames: arms and head swinging, eyes cycling through colours."""
    t = np.arange(N_FRAMES) / FPS
    joints = np.tile([STAND_INIT[n] for n in JOINT_NAMES], (N_FRAMES, 1))
    s = np.sin(2 * np.pi * t / t[-1])
    joints[:, JOINT_NAMES.index("LShoulderPitch")] -= 0.6 * s
    joints[:, JOINT_NAMES.index("RShoulderPitch")] -= 0.3 * s
    joints[:, JOINT_NAMES.index("HeadYaw")] += 0.25 * s
    leds = 0.5 + 0.5 * np.sin(2 * np.pi * t[:, None] / 3.0 + np.arange(len(LED_COLUMNS))[None, :] * 0.2)
    return Animation("bench_285", joints, leds, FPS)


def per_frame_baseline(link: Link, animation: Animation) -> tuple[int, float]:
    """The dataset's player: setAngles + 16 fadeRGB per frame with sleep(0.015); (calls, seconds)."""
    calls, t0 = 0, time.monotonic()
    for frame, leds in zip(animation.joints, animation.leds):
        link.call("ALMotion", "setAngles", list(JOINT_NAMES), [float(v) for v in frame], 1.0)
        calls += 1
        for k in range(8):
            for e, eye in enumerate("RL"):
                c = (k * 2 + e) * 3
                link.call("ALLeds", "fadeRGB", led_group(eye, k), *[float(v) for v in leds[c:c + 3]], 0.0)
                calls += 1
        time.sleep(0.015)
    return calls, time.monotonic() - t0


def bench_fake_pepper(runs: int) -> None:
    animation = bench_animation()
    pepper = FakePepper(speed=1.0)
    endpoint = pepper.serve("tcp://127.0.0.1:0")
    robot = NaoqiRobot(endpoint)
    robot.prepare()
    errors, calls, leds_lag = [], [], []
    for _ in range(runs):
        pepper.finished.clear()
        report = robot.play(animation)
        assert report.completed, report.reason
        motion = next(f for f in pepper.finished if f["kind"] == "motion" and f["nominal"] > 5)
        errors.append((motion["end"] - motion["start"]) - motion["nominal"])
        led_ends = [f["end"] for f in pepper.finished if f["kind"] == "leds"]
        leds_lag.append(max(led_ends) - motion["end"])
        calls.append(report.calls)
    print(f"fake Pepper, NaoqiRobot.play (one angleInterpolation + 16 fadeListRGB), {runs} runs:")
    print(f"  calls per animation: {calls[0]} (incl. the state query and getAngles before, goToPosture after)")
    print(f"  motion timeline duration error vs nominal ({motion['nominal']:.3f} s incl. ramp): "
          f"mean {1000 * statistics.mean(errors):+.1f} ms, max |{1000 * max(map(abs, errors)):.1f}| ms")
    # The LED lists end by fading to neutral NEUTRAL_FADE_S after the last frame, by design.
    print(f"  last LED list (its {NEUTRAL_FADE_S:g} s fade to neutral included) ends after the motion by: "
          f"mean {1000 * statistics.mean(leds_lag):+.1f} ms ({1000 * (statistics.mean(leds_lag) - NEUTRAL_FADE_S):+.1f} ms "
          f"beyond the fade)")
    link = Link(endpoint).connect()
    base_calls, base_seconds = per_frame_baseline(link, animation)
    link.close()
    print("baseline, the dataset's per-frame player on the same fake:")
    print(f"  calls per animation: {base_calls} ({base_calls / calls[0]:.0f}x more)")
    print(f"  duration {base_seconds:.3f} s vs nominal {animation.duration:.3f} s: "
          f"error {1000 * (base_seconds - animation.duration):+.0f} ms")
    robot.close()
    pepper.close()


PAGE = """<!doctype html><html><head><meta charset="utf-8">
<link rel="stylesheet" href="/robot/virtual_pepper.css"></head>
<body style="margin:0"><div id="pepper" class="virtual-pepper" style="width:800px"></div>
<script type="module">
import { VirtualPepper } from "/robot/virtual_pepper.js";
window.pepper = new VirtualPepper(document.getElementById("pepper"), { view: "participant" });
await window.pepper.ready;
document.body.dataset.ready = "1";
</script></body></html>"""


class _Handler(http.server.SimpleHTTPRequestHandler):
    def do_GET(self):  # noqa: N802 (http.server's name)
        if self.path == "/bench.html":
            body = PAGE.encode()
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
            return
        super().do_GET()

    def log_message(self, *args):
        pass


def bench_browser(runs: int) -> None:
    from playwright.sync_api import sync_playwright

    handler = functools.partial(_Handler, directory=str(ROOT / "robot" / "static"))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_address[1]}/bench.html"
    data = bench_animation().to_dict()
    results = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 820, "height": 640})
        page.goto(url)
        page.wait_for_selector("body[data-ready='1']", timeout=60000)
        page.evaluate("(a) => pepper.load(a)", data)
        for _ in range(runs):
            results.append(page.evaluate("""async () => {
                let t0 = 0, t1 = 0;
                pepper.events.addEventListener('start', () => { t0 = performance.now(); }, { once: true });
                pepper.events.addEventListener('end', () => { t1 = performance.now(); }, { once: true });
                const r = await pepper.play();
                const s = await pepper.renderStats();
                return { elapsed: (t1 - t0) / 1000, fps: s.frames / s.seconds, frames: s.frames };
            }"""))
        browser.close()
    server.shutdown()
    errors = [r["elapsed"] - N_FRAMES / FPS for r in results]
    print(f"virtual Pepper in headless Chromium (software WebGL, 768x576 canvas), {runs} runs:")
    print(f"  frame rate: mean {statistics.mean(r['fps'] for r in results):.1f} fps "
          f"(min {min(r['fps'] for r in results):.1f})")
    print(f"  duration error vs {N_FRAMES / FPS:.1f} s (start to end event): "
          f"mean {1000 * statistics.mean(errors):+.1f} ms, max |{1000 * max(map(abs, errors)):.1f}| ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="plays per measurement (default 3)")
    parser.add_argument("--skip-browser", action="store_true", help="only the fake Pepper part")
    args = parser.parse_args()
    bench_fake_pepper(args.runs)
    if not args.skip_browser:
        bench_browser(args.runs)


if __name__ == "__main__":
    main()
