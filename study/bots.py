"""Bot participants: they take the real pages over HTTP, as a participant's browser does, with
plausible answers, and check each page on the way (in the manner of oTree's bots).

``run_bot(base_url, code)`` plays one participant from the link to the completion code and
returns a ``BotResult`` (pages, every request's latency, errors). It needs nothing but HTTP, so
the load bench runs many at once against a production server. ``speed`` sets the pace: None
answers at once; 10 waits a tenth of a human's time (animation durations and reading times).
The answers come from an ``Answers`` object; ``Answers`` is random but plausible,
``ConditionedAnswers`` follows the paper's effects given each trial's conditions.
"""
from __future__ import annotations

import random
import re
import time
from dataclasses import dataclass, field
from html.parser import HTMLParser
from typing import Callable

import requests

from study import protocol

HUMAN_SECONDS = {"consent": 20, "demographics": 15, "intro": 10, "watch": 2, "godspeed": 30, "rate": 8, "likert": 5}
EXPECTED_TEXT = {
    "welcome": "Start", "consent": "Information and consent", "demographics": "About you",
    "watch": "Watch the robot", "godspeed": "Your impression of the robot", "rate": protocol.TASK_QUESTION,
    "likert": protocol.LIKERT_ITEMS[0][1], "debrief": "Your completion code",
}


class BotError(AssertionError):
    """A page was not what a participant should see."""


@dataclass
class BotResult:
    code: str
    pages: int = 0
    completed: bool = False
    completion_code: str = ""
    latencies: list[tuple[str, float]] = field(default_factory=list)  # (request label, seconds)
    errors: list[str] = field(default_factory=list)


class _Page(HTMLParser):
    """What a bot reads of a page: the <main> element's data, inputs, text."""

    def __init__(self, html: str) -> None:
        super().__init__()
        self.main: dict[str, str] = {}
        self.inputs: list[dict[str, str]] = []
        self.forms: list[str] = []
        self.text: list[str] = []
        self.feed(html)

    def handle_starttag(self, tag, attrs) -> None:
        a = {k: (v if v is not None else "") for k, v in attrs}
        if tag == "main" and a.get("id") == "step":
            self.main = a
        elif tag == "input":
            self.inputs.append(a)
        elif tag == "form":
            self.forms.append(a.get("action", ""))

    def handle_data(self, data) -> None:
        self.text.append(data)

    def value(self, name: str) -> str | None:
        return next((i.get("value", "") for i in self.inputs if i.get("name") == name), None)

    def names(self) -> set[str]:
        return {i["name"] for i in self.inputs if "name" in i}


class Answers:
    """Random, plausible answers (seeded)."""

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng

    def demographics(self) -> dict:
        return {"age": self.rng.randint(20, 45), "sex": self.rng.choice("FFMMON"), "robot_experience": self.rng.randint(0, 10)}

    def godspeed(self, trial: int) -> dict:
        # One impression per questionnaire, items scattered around it.
        centre = self.rng.uniform(1.8, 4.2)
        return {f"{s}__{i}": min(5, max(1, round(self.rng.gauss(centre, 0.8))))
                for s, items in protocol.GODSPEED_SCALES.items() for i, _, _ in items}

    def sliders(self, trial: int) -> dict[str, float]:
        return {name: self.rng.betavariate(3, 3) for name, _, _ in protocol.SLIDERS}

    def likert(self, trial: int) -> dict:
        return {name: self.rng.choice([2, 3, 3, 4, 4, 5]) for name, _ in protocol.LIKERT_ITEMS}


class ConditionedAnswers(Answers):
    """Ratings that follow the paper's means per condition (Table "Summary statistics"), given
    ``conditions(trial_id) -> (v_cond, a_cond)``; useful to see the analysis find the effects."""

    VALENCE = {"negative": 0.46, "neutral": 0.54, "positive": 0.57}
    AROUSAL = {"low": 0.50, "medium": 0.55, "high": 0.63}

    def __init__(self, rng: random.Random, conditions: Callable[[int], tuple[str, str]]) -> None:
        super().__init__(rng)
        self.conditions = conditions

    def sliders(self, trial: int) -> dict[str, float]:
        v_cond, a_cond = self.conditions(trial)
        return {"valence": self.rng.gauss(self.VALENCE.get(v_cond, 0.5), 0.15),
                "arousal": self.rng.gauss(self.AROUSAL.get(a_cond, 0.5), 0.15),
                "dominance": self.rng.gauss(0.5, 0.15)}


def _grid(x: float) -> float:
    """A slider value as the page sends it: clipped to [0, 1], on the 100-step grid."""
    return round(min(1.0, max(0.0, x)) * protocol.SLIDER_STEPS) / protocol.SLIDER_STEPS


class _Bot:
    """One participant. ``behind_proxy``: talk to a production server over plain HTTP as its
    TLS-terminating proxy does (``X-Forwarded-Proto: https``; the page's origin and the Referer
    are https; the Secure cookies are sent on this loopback hop, as a browser sends them over
    HTTPS); ``host``: the Host header the proxy passes on (one of the server's ALLOWED_HOSTS)."""

    def __init__(self, base_url: str, code: str, answers: Answers, speed: float | None, timeout: float,
                 behind_proxy: bool = False, host: str | None = None) -> None:
        self.base = base_url.rstrip("/")
        self.url = f"{self.base}/p/{code}/"
        self.answers, self.speed, self.timeout = answers, speed, timeout
        self.session = requests.Session()
        self.referer = self.url  # the page a browser's request comes from
        if behind_proxy or host:
            netloc = host or self.base.split("://", 1)[1]
            scheme = "https" if behind_proxy else self.base.split("://", 1)[0]
            self.referer = f"{scheme}://{netloc}/p/{code}/"
            self.session.headers.update({"Origin": f"{scheme}://{netloc}"})
            if host:
                self.session.headers["Host"] = host
        if behind_proxy:
            self.session.headers["X-Forwarded-Proto"] = "https"
        self.behind_proxy = behind_proxy
        self.result = BotResult(code)

    def wait(self, seconds: float) -> None:
        if self.speed:
            time.sleep(seconds / self.speed)

    def request(self, label: str, method: str, url: str, **kwargs) -> requests.Response:
        t0 = time.perf_counter()
        response = self.session.request(method, url, timeout=self.timeout, allow_redirects=False, **kwargs)
        self.result.latencies.append((label, time.perf_counter() - t0))
        if self.behind_proxy:
            # The proxy's hop is plain HTTP, where requests withholds Secure cookies: the bot, being
            # the browser and the proxy at once, keeps them as cookies to send on this hop.
            for cookie in self.session.cookies:
                cookie.secure = False
        return response

    def expect(self, condition: bool, message: str) -> None:
        if not condition:
            raise BotError(f"participant {self.result.code}: {message}")

    def page(self) -> _Page:
        response = self.request("page", "GET", self.url)
        if response.is_redirect and response.headers.get("Location", "").startswith("https://"):
            raise BotError(f"GET {self.url} answered {response.status_code}, a redirect to "
                           f"{response.headers['Location']}: a production server behind a TLS proxy; "
                           "run the bots as that proxy (run_bots --behind-proxy)")
        self.expect(response.status_code == 200, f"GET {self.url} answered {response.status_code}")
        page = _Page(response.text)
        kind = page.main.get("data-kind")
        self.expect(kind in EXPECTED_TEXT or kind == "intro", f"page without a known step kind ({kind!r})")
        if kind in EXPECTED_TEXT:
            self.expect(str(EXPECTED_TEXT[kind]) in "".join(page.text), f"{kind} page lacks {str(EXPECTED_TEXT[kind])!r}")
        self.result.pages += 1
        return page

    def read_animation(self, response: requests.Response) -> dict:
        """The animation JSON of ``response``, parsed (as the page does before it plays it)."""
        return response.json()

    def post_json(self, label: str, url: str, body: dict, csrf: str) -> dict:
        response = self.request(label, "POST", url, json=body, headers={"X-CSRFToken": csrf, "Referer": self.referer})
        self.expect(response.status_code == 200, f"{label} {body} answered {response.status_code}: {response.text[:200]}")
        return response.json()

    def play(self, page: _Page, csrf: str) -> None:
        """Play every animation of the trial as the page would, to its end."""
        m = page.main
        trial, n = int(m["data-trial"]), int(m["data-n"])
        play_url = self.base + m["data-play-url"]
        started: dict = {}  # the answer to the series' latest play start
        for i in range(n):
            if m["data-server-robot"] == "true":
                played = self.post_json("robot play", play_url, {"event": "robot", "trial": trial, "index": i}, csrf)
                self.expect(played["completed"], f"robot play failed: {played}")
                continue
            url = self.base + re.sub(r"0\.json$", f"{i}.json", m["data-animation-url"])
            response = self.request("animation", "GET", url)
            self.expect(response.status_code == 200, f"animation {i} answered {response.status_code}")
            animation = self.read_animation(response)
            self.expect(len(animation["frames"]) > 0 and not animation["meta"], "animation JSON without frames or with provenance")
            start = {"event": "start", "trial": trial, "index": i}
            if i > 0:  # as the page: the previous play's end goes with the next start of the series
                start["ended"] = {"play": started["play"], "completed": True}
            started = self.post_json("play start", play_url, start, csrf)
            self.expect(started.get("ended", True), f"the end of animation {i} of the series was not recorded")
            self.wait(started["duration"])
        if m["data-server-robot"] != "true" and n:
            self.post_json("play end", play_url, {"event": "end", "play": started["play"], "completed": True}, csrf)

    def fields(self, kind: str, page: _Page, trial: int) -> dict:
        if kind == "consent":
            return {"agree": "on"}
        if kind == "demographics":
            return self.answers.demographics()
        if kind == "godspeed":
            data = self.answers.godspeed(trial)
            self.expect(set(data) <= page.names(), "Godspeed page lacks items")
            return data
        if kind == "rate":
            sliders = [i for i in page.inputs if i.get("type") == "range"]
            self.expect(len(sliders) == 3 and all("disabled" in s and "untouched" in s.get("class", "") for s in sliders),
                        "the sliders must start locked and without a thumb")
            data = {}
            for name, value in self.answers.sliders(trial).items():
                first = _grid(self.answers.rng.random())
                data.update({name: _grid(value), f"{name}_first": first,
                             f"{name}_touch_ms": int(1000 + 3000 * self.answers.rng.random())})
            return data
        if kind == "likert":
            return self.answers.likert(trial)
        return {}

    def run(self) -> BotResult:
        page = self.page()
        self.expect(page.main.get("data-kind") == "welcome", "a new link must open on the welcome page")
        csrf = page.value("csrfmiddlewaretoken")
        response = self.request("start", "POST", self.url + "start/", data={"csrfmiddlewaretoken": csrf},
                                headers={"Referer": self.referer})
        self.expect(response.status_code == 302, f"Start answered {response.status_code}")
        previous = -1
        while True:
            page = self.page()
            kind, step = page.main["data-kind"], int(page.main["data-step"])
            self.expect(step == previous + 1, f"step {step} after step {previous}")
            previous = step
            if kind == "debrief":
                text = "".join(page.text)
                match = re.search(r"completion code is\s+([A-Z0-9]{6,})", text)
                self.expect(match is not None, "debrief without a completion code")
                self.result.completed, self.result.completion_code = True, match.group(1)
                return self.result
            csrf = page.value("csrfmiddlewaretoken")
            trial = int(page.value("trial") or 0)
            if kind in ("watch", "rate"):
                self.play(page, csrf)
            self.wait(HUMAN_SECONDS.get(kind, 5))
            data = {"csrfmiddlewaretoken": csrf, "step": step, "trial": trial or "", **self.fields(kind, page, trial)}
            response = self.request(f"submit {kind}", "POST", self.url, data=data, headers={"Referer": self.referer})
            self.expect(response.status_code == 302, f"{kind} submit answered {response.status_code}: "
                        + " ".join(re.findall(r'<div class="error-box"[^>]*>(.*?)</div>', response.text, re.S))[:300])


def run_bot(base_url: str, code: str, seed: int = 0, speed: float | None = None,
            answers: Answers | None = None, timeout: float = 60.0, behind_proxy: bool = False,
            host: str | None = None) -> BotResult:
    """Take participant ``code`` through the study at ``base_url``; raises BotError on a page that
    is wrong, with the participant and what was wrong. ``behind_proxy`` and ``host``: see ``_Bot``
    (a production server reached on loopback, behind where its TLS proxy would be)."""
    bot = _Bot(base_url, code, answers or Answers(random.Random(f"{seed}/{code}")), speed, timeout,
               behind_proxy=behind_proxy, host=host)
    return bot.run()


# --- running bots for a study from Python or manage.py (these need Django) ---------------------

def serve_in_thread():
    """Serve this project over HTTP on a free loopback port in a background thread; returns
    (base_url, stop)."""
    import threading

    from django.core.handlers.wsgi import WSGIHandler
    from django.core.servers.basehttp import ThreadedWSGIServer, WSGIRequestHandler

    class Quiet(WSGIRequestHandler):
        disable_nagle_algorithm = True  # else each response waits for the client's delayed ACK (~40 ms)

        def log_message(self, *args) -> None:  # the bots report; the server keeps quiet
            pass

    server = ThreadedWSGIServer(("127.0.0.1", 0), Quiet, allow_reuse_address=False)
    server.set_app(WSGIHandler())
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()

    def stop() -> None:
        server.shutdown()
        server.server_close()
        thread.join()

    return f"http://127.0.0.1:{server.server_address[1]}", stop


def conditions_from_database(trial_id: int) -> tuple[str, str]:
    """The v_cond and a_cond of a rating trial (bots may know what participants do not)."""
    from study.models import Trial

    stimulus = Trial.objects.select_related("stimulus").get(pk=trial_id).stimulus
    return stimulus.v_cond, stimulus.a_cond


class LiveStudyRefused(BotError):
    """Bots were asked into a study that people have started."""


def check_bots_allowed(study, into_live_study: bool = False) -> None:
    """Raise LiveStudyRefused when people (not previews, not bots) have started ``study`` and
    ``into_live_study`` is not given: bots are marked and left out of the data, but they load the
    server, hold a lab robot and fill the dashboard while people take part."""
    started = study.started_participants().count()
    if started and not into_live_study:
        raise LiveStudyRefused(
            f"study {study.name} has {started} real participant(s) who started: bots would run beside them. "
            f"Run the bots on a study of their own, or pass --into-live-study (the bots are kind 'bot': the "
            f"export and the analysis leave them out, and the dashboard deletes them).")


def run_study_bots(study, n: int, seed: int = 0, base_url: str | None = None, speed: float | None = None,
                   progress: bool = True, behind_proxy: bool = False, host: str | None = None,
                   into_live_study: bool = False) -> list[BotResult]:
    """Create ``n`` bot participants (kind ``bot``) in ``study`` and play each through ``base_url``
    (default: this project served in a background thread), one after the other; ``behind_proxy``/
    ``host`` as :func:`run_bot` (a smoke test of a deployment: ``bin/serve`` on loopback). Refuses
    a study that people have started unless ``into_live_study`` (:func:`check_bots_allowed`)."""
    from tqdm import tqdm

    from study.models import Participant
    from study.participant.plan import create_participants

    check_bots_allowed(study, into_live_study)
    participants = create_participants(study, n, kind=Participant.Kind.BOT)
    stop = None
    if base_url is None:
        base_url, stop = serve_in_thread()
    try:
        results = []
        for p in tqdm(participants, desc="bot participants", unit="participant", disable=not progress):
            rng = random.Random(f"{seed}/{p.code}")
            results.append(run_bot(base_url, p.code, speed=speed, answers=ConditionedAnswers(rng, conditions_from_database),
                                   behind_proxy=behind_proxy, host=host))
        return results
    finally:
        if stop:
            stop()
