"""How long a participant waits for the robot: per trial page, the time until Play is enabled (the
virtual Pepper drawn on the page's stage and the first animation loaded, so a click plays at
once), in headless Chromium against the production server on loopback; how many robots a visit
builds; and whether the page's memory and the robot's GPU resources grow over a whole study.

    python bench/robot_ready.py [--pages 200] [--frames 50] [--counts small|paper] [--baseline DIR]

Builds a scratch SQLite database with synthetic stimuli (``--frames`` frames each, 25 fps) and a
study (``small``: the tests' counts; ``paper``: the paper's, a whole study of the real length),
starts ``bin/serve`` as load_study.py does (gunicorn, WhiteNoise static files, production
settings; plain HTTP on localhost, which Chromium treats as a secure origin, so the Secure cookies
work without a TLS proxy), and walks one participant through the study in Chromium: every page
answered as a person would (Play pressed and waited for, sliders set, radios checked).

On each watch and rating page it notes, on the wall clock shared by the pages of a tab:

- when the page was shown: swapped in (Turbo Drive's ``turbo:render``), or for a full page load
  its first contentful paint;
- when the answer that led to it was submitted (a ``submit`` listener, kept in sessionStorage
  across a full page load);
- when the page script enabled Play (a MutationObserver installed before any page script).

It prints each page's figures, then the first trial page apart (it builds the visit's robot) and
the median and max of the later ones; the delay from a click on Play to the robot's start; the
robots built in the run (the renderer workers Chromium started); and, at the first and at the
last rating page, the page's JS heap, DOM nodes and listeners (Chrome DevTools Protocol, after a
garbage collection), the robot's GPU resources (three.js' geometries, textures and programs) and
the proportional resident memory (PSS) of Chromium's processes (Linux /proc).

``--baseline DIR``: first the same walk against the server of another checkout (a temporary
``git worktree`` of the commit to compare with), in the same process and the same minutes, then
this tree's; the speed-up is the ratio of the two medians.
"""
from __future__ import annotations

import argparse
import os
import secrets
import signal
import statistics
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench.load_study import _free_port, start_server, stop_server  # noqa: E402
from tests.conftest import CHROMIUM_ARGS  # noqa: E402

COUNTS = {"small": {"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1}, "paper": {}}

# Runs in every document before any page script. Times are epoch milliseconds (the pages of one
# tab share the clock; performance.now() restarts with each document).
TIMING = """
(() => {
  const epoch = () => performance.timeOrigin + performance.now();
  window.__bench = { shownAt: null, playAt: null, via: "load" };
  new PerformanceObserver((list) => {
    for (const e of list.getEntries()) {
      if (e.name === "first-contentful-paint" && window.__bench.via === "load" && window.__bench.shownAt === null) {
        window.__bench.shownAt = performance.timeOrigin + e.startTime;
      }
    }
  }).observe({ type: "paint", buffered: true });
  document.addEventListener("turbo:render", () => { window.__bench = { shownAt: epoch(), playAt: null, via: "swap" }; });
  document.addEventListener("submit", () => {
    try { sessionStorage.setItem("__benchSubmitAt", String(epoch())); } catch (e) { /* storage off */ }
  }, true);
  new MutationObserver((records) => {
    for (const r of records) {
      if (r.target.id === "play-button" && !r.target.disabled && window.__bench.playAt === null) window.__bench.playAt = epoch();
    }
  }).observe(document, { subtree: true, attributes: true, attributeFilter: ["disabled"] });
})();
"""

# Before a click on Play: the delay from the click to the virtual Pepper's start event.
CLICK_TO_START = """
() => {
  const epoch = () => performance.timeOrigin + performance.now();
  window.__startDelay = null;
  let clickedAt = null;
  document.getElementById("play-button").addEventListener("click", () => { clickedAt = epoch(); }, { once: true, capture: true });
  window.studyPepper.events.addEventListener("start", () => { window.__startDelay = epoch() - clickedAt; }, { once: true });
}
"""

GPU = "async () => window.studyPepper ? ((await window.studyPepper.renderStats()).gpu || null) : null"


@dataclass
class Page:
    kind: str
    via: str  # "swap" (Turbo Drive) or "load" (a full page load)
    from_shown: float  # ms from the page shown to Play enabled
    from_submit: float | None  # ms from the submit that led here to Play enabled


@dataclass
class Run:
    label: str
    pages: list[Page] = field(default_factory=list)
    start_delays: list[float] = field(default_factory=list)  # ms from a click on Play to the robot's start
    builds: int = 0
    steps: int = 0
    memory: list[dict] = field(default_factory=list)  # at each rating page (after its Play is enabled)


def setup_study(frames: int, counts: dict, participants: int) -> list[str]:
    """Migrate the scratch database, make stimuli and a study with ``participants`` participants: their codes."""
    import django

    django.setup()
    from django.core.management import call_command

    from study.participant.plan import create_participants
    from tests.study.factories import create_stimuli, create_study

    call_command("migrate", verbosity=0)
    call_command("createcachetable", verbosity=0)
    if counts:  # the small counts need few stimuli
        create_stimuli(n_frames=frames, n_designed=6, longitudes=range(1))
    else:  # the paper's: the 36 designed and 216 generated
        create_stimuli(n_frames=frames)
    return [p.code for p in create_participants(create_study(counts=counts), participants)]


def answer(page, kind: str, virtual: bool, run: Run) -> None:
    """Answer the page shown as a participant would and submit it. Locators only, no element
    handles: a handle keeps its element alive (Playwright holds it), which the memory figures
    would count as the page's."""
    if kind == "welcome":
        page.click("#start-button")
        return
    if kind == "consent":
        page.check("input[name=agree]")
    elif kind == "demographics":
        page.fill("input[name=age]", "31")
        page.check("input[name=sex]")
        page.check("input[name=robot_experience][value='4']")
    elif kind == "godspeed":
        for row in page.locator("table.differential tr").all():
            if row.locator("input").count():
                row.locator("input").nth(3).check()
    elif kind in ("watch", "rate"):
        if virtual:
            page.evaluate(CLICK_TO_START)
        page.click("#play-button")
        page.locator("#robot-status.finished").wait_for(timeout=120000)
        if virtual:
            run.start_delays.append(page.evaluate("() => window.__startDelay"))
        if kind == "rate":
            for i, slider in enumerate(page.locator(".slider-input").all()):
                box = slider.bounding_box()
                page.mouse.click(box["x"] + box["width"] * (0.2 + 0.3 * i), box["y"] + box["height"] / 2)
    if kind == "likert":
        for fieldset in page.locator("fieldset.likert").all():
            fieldset.locator("input[type=radio]").nth(2).check()
    page.click("button[type=submit]")


def chromium_memory() -> dict[str, float]:
    """Proportional resident memory (PSS, MB) of this process's Chromium descendants, by process
    type (browser, gpu-process, renderer, ...)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parents[int(stat.parent.name)] = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError):
            continue
    mine, frontier = set(), {os.getpid()}
    while frontier:
        frontier = {pid for pid, ppid in parents.items() if ppid in frontier} - mine
        mine |= frontier
    out: dict[str, float] = {}
    for pid in mine:
        try:
            # Chromium's child processes rewrite their command line as one string (spaces, not NULs).
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").split()
            rollup = Path(f"/proc/{pid}/smaps_rollup").read_text()
        except OSError:
            continue
        if not cmdline or b"chrom" not in cmdline[0]:
            continue
        kind = next((a.split(b"=", 1)[1].decode() for a in cmdline if a.startswith(b"--type=")), "browser")
        # Pss: shared pages counted once across the processes (RSS would count them in each).
        pss = next((int(line.split()[1]) for line in rollup.splitlines() if line.startswith("Pss:")), 0)
        out[kind] = out.get(kind, 0.0) + pss / 1024
    return out


def memory(page, cdp) -> dict:
    """The page's memory after a garbage collection, the robot's GPU resources, Chromium's RSS."""
    cdp.send("HeapProfiler.collectGarbage")
    metrics = {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}
    return {"heap_mb": metrics["JSHeapUsedSize"] / 2**20, "nodes": int(metrics["Nodes"]),
            "listeners": int(metrics["JSEventListeners"]), "gpu": page.evaluate(GPU), "pss": chromium_memory()}


def walk(label: str, base: str, code: str, max_pages: int) -> Run:
    """One participant through the study in a fresh Chromium: the figures of ``Run``."""
    from playwright.sync_api import sync_playwright

    run = Run(label)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.on("worker", lambda w: setattr(run, "builds", run.builds + 1) if "pepper_worker" in w.url else None)
        page.add_init_script(TIMING)
        cdp = page.context.new_cdp_session(page)
        cdp.send("Performance.enable")
        page.goto(f"{base}/p/{code}/")
        while len(run.pages) < max_pages:
            # The next page: swapped in or loaded (a new main#step element either way).
            page.wait_for_function("() => { const m = document.getElementById('step'); return m && !m.__benchSeen; }",
                                   timeout=120000)
            page.evaluate("() => { document.getElementById('step').__benchSeen = true; }")
            kind = page.get_attribute("main#step", "data-kind")
            run.steps += 1
            if kind == "debrief":
                break
            virtual = page.locator("#pepper").count() > 0 and kind in ("watch", "rate")
            if kind in ("watch", "rate"):
                page.wait_for_function("() => window.__bench.playAt !== null", timeout=120000)
                t = page.evaluate("() => ({...window.__bench, submitAt: Number(sessionStorage.getItem('__benchSubmitAt')) || null})")
                if t["shownAt"] is None:  # no paint entry (should not happen): count from the navigation
                    t["shownAt"] = page.evaluate("() => performance.timeOrigin")
                shown = t["playAt"] - t["shownAt"]
                submitted = t["playAt"] - t["submitAt"] if t["submitAt"] else None
                run.pages.append(Page(kind, t["via"], shown, submitted))
                after = f"{submitted:6.0f} ms after the submit" if submitted is not None else ""
                print(f"  {label} page {len(run.pages):3d} {kind:5s} ({t['via']}): Play enabled {shown:6.0f} ms after "
                      f"the page was shown, {after}", flush=True)
                if kind == "rate":
                    run.memory.append(memory(page, cdp))
            answer(page, kind, virtual, run)
        browser.close()
    return run


def summary(run: Run) -> None:
    """Print a run's figures."""
    if len(run.pages) < 2:
        print(f"{run.label}: fewer than two trial pages measured")
        return
    first, later = run.pages[0], run.pages[1:]
    shown = [p.from_shown for p in later]
    submit = [p.from_submit for p in later if p.from_submit is not None]
    vias = {v: sum(p.via == v for p in later) for v in ("swap", "load")}
    print(f"{run.label}: {run.steps} pages, {len(run.pages)} trial pages measured; robots built: {run.builds}")
    print(f"  first trial page ({first.via}): Play enabled {first.from_shown:.0f} ms after shown"
          + (f", {first.from_submit:.0f} ms after the submit" if first.from_submit is not None else ""))
    print(f"  later trial pages ({vias['swap']} swapped, {vias['load']} loaded): Play enabled after the page was shown: "
          f"median {statistics.median(shown):.0f} ms, max {max(shown):.0f} ms (target: 300 ms)")
    if submit:
        print(f"    after the submit: median {statistics.median(submit):.0f} ms, max {max(submit):.0f} ms")
    if run.start_delays:
        print(f"  click on Play to the robot's start: median {statistics.median(run.start_delays):.1f} ms, "
              f"max {max(run.start_delays):.1f} ms")
    if not run.memory:
        return
    # Rating page against rating page (the same page): a growth is what the pages gone left behind.
    for when, m in (("at the first rating page", run.memory[0]), (f"at the last ({len(run.memory)}th)", run.memory[-1])):
        pss = ", ".join(f"{k} {v:.0f}" for k, v in sorted(m["pss"].items()))
        print(f"  memory {when}: JS heap {m['heap_mb']:.1f} MB, {m['nodes']} DOM nodes, {m['listeners']} listeners; "
              f"robot GPU {m['gpu']}; Chromium PSS MB: {pss}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pages", type=int, default=200, help="trial pages to measure (at most a whole run)")
    parser.add_argument("--frames", type=int, default=50, help="frames per synthetic animation (25 fps)")
    parser.add_argument("--counts", choices=sorted(COUNTS), default="small",
                        help="the study's counts: the tests' small ones, or the paper's (a whole study)")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="a checkout of the commit to compare with (git worktree add): walked first")
    args = parser.parse_args(argv)
    if args.baseline is not None and not (args.baseline / "bin" / "serve").exists():
        parser.error(f"--baseline {args.baseline}: no bin/serve there (give a checkout of this project)")
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    scratch = Path(tempfile.mkdtemp(prefix="robot_ready_"))
    env = {k: v for k, v in os.environ.items() if k not in ("DATABASE_URL", "SQLITE_PATH")}
    env.update(SQLITE_PATH=str(scratch / "bench.sqlite3"), DJANGO_SETTINGS_MODULE="config.settings_production",
               SECRET_KEY=secrets.token_urlsafe(50), ALLOWED_HOSTS="127.0.0.1,localhost", SECURE_SSL_REDIRECT="false",
               STUDY_LOG_LEVEL="WARNING", VAR_DIR=str(scratch / "var"))
    os.environ.clear()
    os.environ.update(env)
    trees = ([("before", args.baseline.resolve())] if args.baseline else []) + [("this tree", ROOT)]
    codes = setup_study(args.frames, COUNTS[args.counts], len(trees))
    runs = []
    for (label, tree), code in zip(trees, codes):
        server = None
        try:
            port = _free_port()
            server = start_server(env, port, workers=2, threads=4, log=scratch / f"server-{len(runs)}.log", root=tree)
            # "localhost" (loopback): Chromium keeps the Secure cookies of plain-HTTP localhost, not of 127.0.0.1.
            runs.append(walk(label, f"http://localhost:{port}", code, args.pages))
        finally:
            if server is not None:
                stop_server(server)
    print()
    for run in runs:
        summary(run)
    if len(runs) == 2 and all(len(r.pages) > 1 for r in runs):
        before, after = (statistics.median(p.from_submit or p.from_shown for p in r.pages[1:]) for r in runs)
        print(f"later trial pages, submit to Play enabled: median {before:.0f} ms before, {after:.0f} ms now: "
              f"{before / after:.1f}x faster")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
