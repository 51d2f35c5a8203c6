// The participant's pages: plays (virtual Pepper in the page, or the lab robot through the server),
// the Affective-Slider-style sliders, and a heartbeat. The server checks everything again; this
// script only keeps the page honest for the participant (no rating before the animation ended,
// no submit while a slider is untouched). Every word it writes comes from the page, in the
// participant's language: the JSON element #participant-text (study.participant.views.js_text).
//
// One script for the whole visit: Turbo Drive (templates/study/participant/base.html) swaps each
// new page in without reloading, so this file runs once and sets up every page it is shown
// (`enter`), and takes down what it set up when the page goes (`leave`: document listeners,
// timers, a running play). The virtual Pepper is built once per visit, on the first page that
// shows its stage, and lives on in that stage (#pepper, data-turbo-permanent) from page to page;
// each page puts it back as a new robot stands (StandInit, neutral eyes) before offering Play.
(function () {
  "use strict";
  if (window.studyParticipantPages) return;  // an error page swapped in runs the head's scripts again

  // A promise that never settles: what a page's pending work gets once the page has gone, so
  // nothing more of it runs (no report for a trial that is over, no change to the next page).
  // A new one each time: one shared promise would keep every page's waiting work (and its DOM) alive.
  const gone = () => new Promise(() => {});

  // --- the virtual Pepper, one per visit ---------------------------------------------------
  let robot = null;  // {stage: the #pepper element it draws in, ready: Promise<VirtualPepper>}
  let builds = 0;    // robots built in this visit (the bench and the tests count them)

  function robotOn(stage) {
    if (robot && robot.stage === stage) return robot.ready;
    disposeRobot();
    const module = document.querySelector('meta[name="virtual-pepper-module"]').content;
    const ready = import(module).then(async ({ VirtualPepper }) => {
      const pepper = new VirtualPepper(stage, { view: "participant" });
      builds += 1;
      window.studyPepper = pepper;
      await (pepper.ready || Promise.resolve());
      return pepper;
    });
    const entry = { stage, ready };
    robot = entry;
    ready.catch(() => { if (robot === entry) robot = null; });  // the next page tries again
    return ready;
  }

  function disposeRobot() {
    if (!robot) return;
    const old = robot;
    robot = null;
    old.ready.then((pepper) => {
      pepper.dispose();
      if (window.studyPepper === pepper) window.studyPepper = undefined;
    }, () => {});
  }

  // --- one page at a time --------------------------------------------------------------------
  let current = null;  // the page shown: {main, alive, controller, timers}

  function enter() {
    const main = document.getElementById("step");
    if (current && current.main === main) return;
    leave();
    // A page without the robot's stage (an error page) lets the robot go: its worker and WebGL context.
    if (robot && !robot.stage.isConnected) disposeRobot();
    if (!main) return;
    current = { main, alive: true, controller: new AbortController(), timers: [] };
    setUp(current);
  }

  function leave() {
    if (!current) return;
    const page = current;
    current = null;
    page.alive = false;
    page.controller.abort();  // its document listeners
    page.timers.forEach(clearInterval);
    // A play running as its page goes stops with it, as a page unloading stops it.
    if (page.usesRobot && window.studyPepper) window.studyPepper.stop();
  }

  // A submit adds one history entry, as a full page load does: Back then asks the server again,
  // which shows the current step. Turbo replaces the entry instead when the answer's redirect
  // comes back to the address it was sent from (/p/<code>/ shows every step), and adds none for a
  // refused answer (4xx) or an error page, so the entry is added here once the page is rendered.
  let submittedFrom = null;
  document.addEventListener("turbo:submit-start", () => { submittedFrom = window.location.href; });
  document.addEventListener("turbo:render", () => {
    if (submittedFrom === null) return;
    if (submittedFrom === window.location.href) window.Turbo.session.history.push(new URL(window.location.href));
    submittedFrom = null;
  });
  document.addEventListener("turbo:before-render", leave);
  // A page that could not be fetched at all (the network gone, the server down): a full load of
  // the participant's address, so the browser says what is wrong and, once it can, the server
  // shows the step it has (an answer that did not arrive is asked again).
  document.addEventListener("turbo:fetch-request-error", () => { window.location.reload(); });
  document.addEventListener("turbo:render", enter);
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", enter, { once: true });
  else enter();
  window.studyParticipantPages = { get builds() { return builds; } };

  function getAnimation(url) {
    return fetch(url, { credentials: "same-origin" }).then((r) => {
      if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
      return r.json();
    });
  }

  // Sets up the page shown (`page.main`, its main#step): what it needs of the script, from its
  // data attributes; document listeners and timers go with `page` (taken down by `leave`).
  function setUp(page) {
    const main = page.main;
    const listen = { signal: page.controller.signal };
    const cfg = main.dataset;
    const textEl = document.getElementById("participant-text");
    const words = textEl ? JSON.parse(textEl.textContent) : {};
    // words[key] with {name} fields filled in from `values`.
    const t = (key, values) => String(words[key] || "").replace(/\{(\w+)\}/g, (m, name) => (values && name in values ? String(values[name]) : m));
    const csrfInput = document.querySelector("[name=csrfmiddlewaretoken]");
    const csrf = csrfInput ? csrfInput.value : "";
    const shownAt = performance.now();

    // Whether a play report reached the server since the last heartbeat tick: the experimenter's
    // dashboard counts it as the page being there, as it counts a heartbeat.
    let reportedSinceBeat = false;

    async function postJson(url, body) {
      if (!page.alive) return gone();
      const response = await fetch(url, {
        method: "POST", credentials: "same-origin",
        headers: { "Content-Type": "application/json", "X-CSRFToken": csrf },
        body: JSON.stringify(body),
      });
      if (response.ok && url !== cfg.heartbeatUrl) reportedSinceBeat = true;
      let data = {};
      try { data = await response.json(); } catch (e) { /* not JSON: keep {} */ }
      return { ok: response.ok, status: response.status, data };
    }

    // The browser's validation bubbles in the study's language, not the browser's: a control that
    // fails its constraint gets the page's own message; any change clears it (for a radio group,
    // on every radio of the group) so the browser checks afresh.
    function validityMessage(el) {
      if (el.type === "checkbox") return t("invalid_check");
      if (el.type === "radio") return t("invalid_choice");
      if (el.type === "number") return t("invalid_number", { min: el.min, max: el.max });
      return t("invalid_value");
    }
    document.querySelectorAll("form input[required], form input[type=number]").forEach((el) => {
      el.addEventListener("invalid", () => {
        if (!el.validity.customError && words.invalid_value) el.setCustomValidity(validityMessage(el));
      });
      const clear = () => {
        const group = el.type === "radio" && el.form ? el.form.querySelectorAll(`input[name="${el.name}"]`) : [el];
        group.forEach((g) => g.setCustomValidity(""));
      };
      el.addEventListener("input", clear);
      el.addEventListener("change", clear);
    });

    // One submit per form: a second click does nothing (the server would ignore it anyway). A
    // second submit before the buttons are disabled is cancelled, so Turbo does not abort the
    // first request to send it again.
    // form.elements includes a submit button placed outside the form (form="..."): the watch page's.
    document.querySelectorAll("form").forEach((form) => form.addEventListener("submit", (event) => {
      if (form.submitted) { event.preventDefault(); return; }
      form.submitted = true;
      setTimeout(() => Array.from(form.elements).forEach((b) => { if (b.type === "submit") b.disabled = true; }), 0);
    }));

    // Heartbeat: the experimenter's dashboard sees the page is open; a tab left behind by another
    // tab's progress reloads to the current step. A tick after a play report sends none: the
    // report has told the dashboard already (and a tab left behind reports no plays), so a page
    // is heard from at least every two intervals.
    const HEARTBEAT_MS = 20000;
    if (cfg.heartbeatUrl && cfg.step !== "") {
      page.timers.push(setInterval(async () => {
        if (reportedSinceBeat) { reportedSinceBeat = false; return; }
        try {
          const r = await postJson(cfg.heartbeatUrl, {});
          if (page.alive && r.ok && String(r.data.step) !== cfg.step) window.location.reload();
        } catch (e) { /* offline for a moment: try again at the next beat */ }
      }, HEARTBEAT_MS));
    }

    if (!cfg.trial) return;
    page.usesRobot = true;
    const trial = Number(cfg.trial);
    const nAnimations = Number(cfg.n);
    const serverRobot = cfg.serverRobot === "true";
    const playButton = document.getElementById("play-button");
    const statusEl = document.getElementById("robot-status");
    const animationUrl = (i) => cfg.animationUrl.replace(/0\.json$/, `${i}.json`);

    function setStatus(text, kind) {
      statusEl.textContent = text;
      statusEl.className = "robot-status " + (kind || "");
    }

    // --- the players ----------------------------------------------------------------------
    let hiddenDuringPlay = false;
    document.addEventListener("visibilitychange", () => { if (document.hidden) hiddenDuringPlay = true; }, listen);

    function virtualPlayer() {
      const cache = {};
      // The watch and rating pages carry their first animation (views.first_animation): Play
      // waits for no request.
      const inline = document.getElementById("first-animation");
      if (inline) cache[0] = Promise.resolve().then(() => JSON.parse(inline.textContent));
      const fetchAnimation = (i) => (cache[i] = cache[i] || getAnimation(animationUrl(i)));
      // Fetch every animation of the trial up front (one after the other, to spare the server),
      // so a series plays without a pause.
      // A robot panel inside a closed <details> (the Likert page's "Watch again") is built when opened.
      const holder = document.getElementById("pepper").closest("details");
      const opened = !holder || holder.open ? Promise.resolve() : new Promise((resolve) => {
        holder.addEventListener("toggle", () => { if (holder.open) resolve(); });
      });
      let chain = opened;
      for (let i = 0; i < nAnimations; i++) chain = chain.then(() => fetchAnimation(i)).catch(() => {});
      // A poster frame: the robot at rest as an earlier visit drew it at this stage size, shown at
      // once under the canvas (transparent until its first frame), so the stage is never empty
      // while the visit's robot is built. Stored per size and pixel ratio (localStorage; a data URL).
      // A page swapped in finds the robot built on its stage already: no poster, no wait.
      const stageEl = document.getElementById("pepper");
      const posterKey = () => `rebl-poster|${stageEl.clientWidth}x${stageEl.clientHeight}@${window.devicePixelRatio || 1}`;
      const storedPoster = (key) => {
        try { return localStorage.getItem(key); } catch (e) { return null; }  // storage off
      };
      // The stage's inline script (_robot.html) has shown it already on a full page load where the
      // stage had its size; a collapsed stage has none until opened.
      function showPoster() {
        const poster = storedPoster(posterKey());
        if (poster && poster.startsWith("data:image/")) {
          stageEl.style.backgroundImage = `url("${poster}")`;
          stageEl.classList.add("has-poster");
        }
      }
      // Play is offered once the robot can play at once: it is built and drawn (on this visit's
      // first trial page: its modules loaded, its WebGL scene compiled), stands as a new robot
      // does, and the first animation is here (in the page: views.first_animation). Later pages
      // find it built and only reset it (the reset pose is drawn with the next display frame; a
      // click before that plays at once all the same, the play running on the page's clock).
      playButton.disabled = true;
      const built = robot !== null && robot.stage === stageEl;
      if (!built) {
        setStatus(t("loading"));
        if (!holder || holder.open) showPoster();
      }
      const pepperReady = opened.then(() => {
        if (!built) showPoster();
        return robotOn(stageEl);
      }).then(async (pepper) => {
        if (!page.alive) return gone();
        pepper.resize();  // this page's stage size, before the ResizeObserver would notice it
        pepper.reset();   // as a robot built for this page stands
        await fetchAnimation(0).catch(() => {});  // a failed fetch is told when Play is pressed
        if (!page.alive) return gone();
        return pepper;
      });
      pepperReady.then((pepper) => {
        if (!page.alive) return;
        playButton.disabled = false;
        setStatus("");
        const key = posterKey();
        if (!storedPoster(key) && pepper.snapshot) {  // the first page at this size makes the poster for later visits
          pepper.snapshot().then((blob) => {
            if (!blob) return;
            const reader = new FileReader();
            reader.onload = () => { try { localStorage.setItem(key, reader.result); } catch (e) { /* full */ } };
            reader.readAsDataURL(blob);
          });
        }
      },
                       (e) => { if (!page.alive) return; setStatus(t("wait"), "failed"); console.error(e); });
      // The end of a play that the next animation of the series follows at once goes with that
      // one's start (one request between two animations, not two).
      let pendingEnd = null;
      return async function playOne(i) {
        const ended = pendingEnd;
        pendingEnd = null;
        let pepper, animation;
        try {
          [pepper, animation] = await Promise.all([pepperReady, fetchAnimation(i)]);
        } catch (e) {
          if (ended) postJson(cfg.playUrl, { event: "end", ...ended });  // no start to carry it
          throw e;
        }
        pepper.load(animation);
        // The play is recorded while it runs: no wait between the animations of a series.
        const startedPromise = postJson(cfg.playUrl, { event: "start", trial, index: i, ...(ended ? { ended } : {}) });
        hiddenDuringPlay = document.hidden;
        const result = await pepper.play();
        if (!page.alive) return gone();  // stopped as the page went: nothing to report (a page unloading reports nothing)
        const started = await startedPromise;
        if (!started.ok) throw new Error(started.data.error || `HTTP ${started.status}`);
        const end = { play: started.data.play, completed: !!result.completed,
                      tab_hidden: hiddenDuringPlay, reason: result.completed ? "" : "stopped" };
        if (result.completed && i < nAnimations - 1) {
          pendingEnd = end;
        } else {
          // The last play of a series (or an interrupted one) is recorded before the page lets the
          // participant go on.
          await postJson(cfg.playUrl, { event: "end", ...end });
        }
        return { completed: !!result.completed, message: result.completed ? "" : t("interrupted") };
      };
    }

    function serverPlayer() {
      return async function playOne(i) {
        const r = await postJson(cfg.playUrl, { event: "robot", trial, index: i });
        if (r.status === 409) return { completed: false, message: r.data.error, busy: true };
        if (!r.ok) return { completed: false, message: r.data.error || t("wait") };
        return { completed: r.data.completed, message: r.data.message };
      };
    }

    const playOne = serverRobot ? serverPlayer() : virtualPlayer();
    let nextIndex = 0;  // a failed series resumes at the animation that failed
    let plays = 0;

    async function playSeries() {
      playButton.disabled = true;
      if (nextIndex >= nAnimations) nextIndex = 0;
      try {
        while (nextIndex < nAnimations) {
          const label = nAnimations > 1 ? " " + t("of", { i: nextIndex + 1, n: nAnimations }) : "";
          setStatus(t(serverRobot ? "robot_playing" : "playing") + label, "playing");
          const result = await playOne(nextIndex);
          if (!result.completed) {
            setStatus(result.busy ? result.message : (serverRobot ? t("wait") : result.message), "failed");
            playButton.textContent = t("try_again");
            return;
          }
          nextIndex += 1;
        }
        plays += 1;
        setStatus(t(serverRobot ? "robot_finished" : "finished"), "finished");
        playButton.textContent = t(nAnimations > 1 ? "play_series_again" : "play_again");
        main.dispatchEvent(new CustomEvent("played", { detail: { plays } }));
      } catch (e) {
        if (!page.alive) return;
        setStatus(t("wait"), "failed");
        playButton.textContent = t("try_again");
        console.error(e);
      } finally {
        playButton.disabled = false;
      }
    }
    playButton.addEventListener("click", playSeries);
    // Only a watch page needs the whole series played before continuing.
    const continueButton = document.getElementById("continue-button");
    if (continueButton) {
      main.addEventListener("played", () => {
        continueButton.disabled = false;
        document.getElementById("submit-hint").textContent = t("all_played");
      });
    }

    // --- the sliders (rating view) --------------------------------------------------------
    const sliderBox = document.getElementById("sliders");
    if (!sliderBox) return;
    const submit = document.getElementById("submit-button");
    const hint = document.getElementById("submit-hint");
    const steps = Number(sliderBox.querySelector(".slider-input").max);
    let unlocked = false;
    // What the participant set survives a reload of the same trial (this tab only: sessionStorage,
    // keyed by participant, step and trial). The sliders stay locked until the animation has been
    // replayed to its end, as before; only the values come back.
    const storeKey = `rebl-sliders|${cfg.heartbeatUrl || ""}|${cfg.step}|${trial}`;
    const stored = (() => {
      try {
        for (let i = sessionStorage.length - 1; i >= 0; i--) {  // other trials' values are done with
          const k = sessionStorage.key(i);
          if (k && k.startsWith("rebl-sliders|") && k !== storeKey) sessionStorage.removeItem(k);
        }
        return JSON.parse(sessionStorage.getItem(storeKey) || "{}") || {};
      } catch (e) { return {}; }  // storage off (private mode) or damaged: start afresh
    })();
    function store() {
      const out = {};
      for (const s of sliders) {
        if (!s.firstRecorded) continue;
        const box = s.input.closest(".affective-slider");
        const f = (suffix) => box.querySelector(`input[name="${s.name}${suffix}"]`).value;
        out[s.name] = { position: s.input.value, value: f(""), first: f("_first"), touch_ms: f("_touch_ms") };
      }
      try { sessionStorage.setItem(storeKey, JSON.stringify(out)); } catch (e) { /* storage full or off */ }
    }
    // The keys that change a range input's value (HTML's keyboard model of a slider).
    const VALUE_KEYS = new Set(["ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown", "Home", "End", "PageUp", "PageDown"]);
    const sliders = Array.from(sliderBox.querySelectorAll(".affective-slider")).map((box) => {
      const name = box.dataset.name;
      const input = box.querySelector(".slider-input");
      const field = (suffix) => box.querySelector(`input[name="${name}${suffix}"]`);
      const state = { name, input, touched: false, firstRecorded: false };
      const value = () => (Number(input.value) / steps).toFixed(2);
      function touch() {
        if (!unlocked || state.touched) return;
        state.touched = true;
        input.classList.remove("untouched");
        field("_touch_ms").value = String(Math.round(performance.now() - shownAt));
      }
      function record() {
        if (!state.touched) return;
        if (!state.firstRecorded) { state.firstRecorded = true; field("_first").value = value(); }
        field("").value = value();
        refresh();
        store();
      }
      // Only a choice touches a slider: a pointer on the line (a click sets the value where it
      // lands, the Affective Slider's way, even at the hidden thumb's place), a key that moves it,
      // or a value change the browser reports (`input`: assistive technology, too). Focus never
      // does: a Tab's keyup lands on the slider it moved to, and would store the hidden midpoint.
      input.addEventListener("pointerdown", touch);
      input.addEventListener("keydown", (e) => { if (VALUE_KEYS.has(e.key)) touch(); });
      input.addEventListener("input", () => { touch(); record(); });
      input.addEventListener("change", record);
      input.addEventListener("pointerup", record);
      // A value key at the end of the line changes nothing (no `input`), but it is a choice.
      input.addEventListener("keyup", (e) => { if (VALUE_KEYS.has(e.key)) record(); });
      const saved = stored[name];
      if (saved && /^\d+$/.test(String(saved.position)) && Number(saved.position) <= steps) {
        input.value = saved.position;
        input.classList.remove("untouched");
        field("").value = saved.value;
        field("_first").value = saved.first;
        field("_touch_ms").value = saved.touch_ms;
        state.touched = state.firstRecorded = true;
      }
      return state;
    });

    function refresh() {
      const untouched = sliders.filter((s) => !s.firstRecorded).length;
      submit.disabled = !unlocked || untouched > 0;
      if (!unlocked) hint.textContent = t("locked");
      else if (untouched) hint.textContent = t("left", { n: untouched });
      else hint.textContent = t("can_change");
    }
    main.addEventListener("played", () => {
      unlocked = true;
      sliderBox.classList.remove("locked");
      sliders.forEach((s) => { s.input.disabled = false; });
      refresh();
    });
    refresh();
  }
})();
