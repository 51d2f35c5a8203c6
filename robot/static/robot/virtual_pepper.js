// The virtual Pepper: a Pepper drawn with three.js from simple shapes on the real kinematic chain
// (joint origins and axes of the URDF, carried in pepper_model.js), playing the generator's
// animation JSON on a time base so that it keeps the animation's duration on any display. When the
// JSON carries "times" (the study's stimuli do: study/stimuli/served.py), frame i is shown at
// times[i], the robot's own timeline with the safety layer's local time warp, so the browser
// and the lab robot play a stimulus at the same speed.
//
// API (docs/architecture.md):
//   const pepper = new VirtualPepper(container, {view: "participant" | "free"});
//   pepper.load(animationJson);            // the JSON of robot/animation.py (object or string)
//   await pepper.play();                   // resolves at the end with {completed, elapsed, ...}
//   pepper.events.addEventListener("start" | "end", e => e.detail);
//   pepper.setJoint(name, radians); pepper.setLeds(array48); pepper.stop();
//   pepper.reset();                        // StandInit, neutral eyes, nothing loaded (as new)
//   await pepper.snapshot();               // a Blob of the robot as drawn (worker mode), else null
//
// The eyes show the neutral colour (NEUTRAL_EYES of robot/pepper.py, white) at rest, and fade to
// it over NEUTRAL_FADE_S after every play, completed or stopped, as the NAOqi robot's do.
//
// The page keeps the clock: the start and end events, and the promise of play(), come from
// timers on the page. Drawing happens in a worker on an OffscreenCanvas where the browser has one
// (pepper_worker.js), so a slow display never delays them; otherwise on the page. Nothing is
// fetched from outside the server.
import { Stage, PepperBody, epochNow, fadeAt, ledIndex, poseAt, PARTICIPANT_EYE } from "./pepper_body.js";
import { FPS, JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS, NEUTRAL_EYES, NEUTRAL_FADE_S, STAND_INIT } from "./pepper_model.js";

/** The frame times (seconds from frame 0) an animation JSON carries: the robot's timeline with
 * the safety layer's local time warp (robot/safety.py play_times). Checked: n finite numbers,
 * starting at 0, strictly increasing. */
function playTimes(times, n, where) {
  if (!Array.isArray(times) || times.length !== n) {
    throw new Error(`${where}: "times" must list one time per frame (${n}), got ${Array.isArray(times) ? times.length : typeof times}`);
  }
  const out = Float64Array.from(times, Number);
  for (let i = 0; i < n; i++) {
    if (!Number.isFinite(out[i]) || (i === 0 ? out[i] !== 0 : out[i] <= out[i - 1])) {
      throw new Error(`${where}: "times" must start at 0 and increase, frame ${i} has ${times[i]}`);
    }
  }
  return out;
}

/** The 48 LED values of the neutral eyes. */
export const NEUTRAL_LEDS = Float32Array.from(LED_COLUMNS, (_, i) => NEUTRAL_EYES[i % 3]);

export class VirtualPepper {
  /** @param {HTMLElement} container
   *  @param {{view?: "participant"|"free", background?: number, worker?: boolean}} options */
  constructor(container, options = {}) {
    this.container = container;
    this.view = options.view === "free" ? "free" : "participant";
    this.events = new EventTarget();
    this._angles = Object.assign({}, STAND_INIT);
    this._leds = Float32Array.from(NEUTRAL_LEDS);
    this._fade = null; // {from, to, t0, ms}: the eyes fading to neutral after a play
    this.animation = null;
    this._playing = null;
    this._orbit = { azimuth: 0, elevation: 0.2, distance: PARTICIPANT_EYE.distance };
    this._kinematics = new PepperBody({ shapes: false }); // the chain, for linkPosition()
    this._version = 0;       // counts changes sent to the renderer
    this._drawnVersion = -1; // the last change the renderer has drawn
    this._waiters = [];

    const canvas = document.createElement("canvas");
    canvas.className = "virtual-pepper-canvas";
    container.appendChild(canvas);
    this.canvas = canvas;
    const size = this._size();
    this._sized = size;
    const stageOptions = { width: size[0], height: size[1], pixelRatio: window.devicePixelRatio || 1,
      background: options.background ?? 0xdfe4ea, view: this.view };
    const useWorker = options.worker !== false && typeof canvas.transferControlToOffscreen === "function";
    if (useWorker) {
      const offscreen = canvas.transferControlToOffscreen();
      this._worker = new Worker(new URL("./pepper_worker.js", import.meta.url), { type: "module" });
      this._replies = new Map();
      this._worker.onmessage = ({ data }) => {
        if (data.type === "drawn") { this._onDrawn(data.version); return; }
        const r = this._replies.get(data.id);
        if (r) { this._replies.delete(data.id); r(data.type === "snapshot" ? data.blob : data.stats); }
      };
      this._worker.onerror = (e) => console.error("virtual Pepper worker:", e.message);
      this._send({ type: "init", canvas: offscreen, options: stageOptions,
        angles: this._angles, leds: this._leds }, [offscreen]);
    } else {
      this._stage = new Stage(canvas, stageOptions);
      this._stage.setPose(this._angles, this._leds);
      const frame = () => {
        const version = this._version;
        if (this._stage.tick(epochNow())) this._onDrawn(version);
        this._raf = requestAnimationFrame(frame);
      };
      this._raf = requestAnimationFrame(frame);
    }
    this.mode = useWorker ? "worker" : "page";
    if (this.view === "free") this._enableOrbit();
    this._resizeObserver = new ResizeObserver(() => this.resize());
    this._resizeObserver.observe(container);
    /** Resolves once the robot is first drawn (the worker compiles its shaders first). */
    this.ready = this.drawn();
  }

  /** Resolves when every change made so far (pose, LEDs, camera, size) has been drawn. */
  drawn() {
    const version = this._version;
    return new Promise((resolve) => {
      if (this._drawnVersion >= version) resolve();
      else this._waiters.push([version, resolve]);
    });
  }

  _onDrawn(version) {
    this._drawnVersion = Math.max(this._drawnVersion, version);
    const due = this._waiters.filter(([v]) => v <= this._drawnVersion);
    this._waiters = this._waiters.filter(([v]) => v > this._drawnVersion);
    // Two display frames later the page shows what was drawn.
    const later = (f) => requestAnimationFrame(() => requestAnimationFrame(f));
    for (const [, resolve] of due) later(resolve);
  }

  _send(message, transfer) {
    message.version = ++this._version;
    this._worker.postMessage(message, transfer || []);
  }

  // --- public API -------------------------------------------------------------------------

  /** Load an animation (object or JSON text) and show its first frame. */
  load(animationJson) {
    const data = typeof animationJson === "string" ? JSON.parse(animationJson) : animationJson;
    const where = `animation ${data && data.id !== undefined ? data.id : "?"}`;
    for (const key of ["fps", "joint_names", "frames", "led_names", "led_frames"]) {
      if (!(key in data)) throw new Error(`${where}: missing key "${key}"`);
    }
    if (!data.frames.length) throw new Error(`${where}: no frames`);
    if (data.frames.length !== data.led_frames.length) {
      throw new Error(`${where}: ${data.frames.length} joint frames but ${data.led_frames.length} LED frames`);
    }
    if (!(Number(data.fps) > 0)) throw new Error(`${where}: fps must be positive, got ${data.fps}`);
    // Columns are looked up by name, so any order of joint_names / led_names plays correctly.
    const jointIndex = JOINT_NAMES.map((n) => data.joint_names.indexOf(n));
    const ledIdx = LED_COLUMNS.map((n) => data.led_names.indexOf(n));
    const missing = JOINT_NAMES.filter((_, i) => jointIndex[i] < 0).concat(LED_COLUMNS.filter((_, i) => ledIdx[i] < 0));
    if (missing.length) throw new Error(`${where}: missing columns ${missing.join(", ")}`);
    const n = data.frames.length;
    const joints = new Float64Array(n * JOINT_NAMES.length);
    const leds = new Float32Array(n * LED_COLUMNS.length);
    for (let f = 0; f < n; f++) {
      for (let j = 0; j < JOINT_NAMES.length; j++) joints[f * JOINT_NAMES.length + j] = data.frames[f][jointIndex[j]];
      for (let l = 0; l < LED_COLUMNS.length; l++) leds[f * LED_COLUMNS.length + l] = data.led_frames[f][ledIdx[l]];
    }
    const fps = Number(data.fps);
    const times = data.times === undefined ? null : playTimes(data.times, n, where);
    this.stop();
    this._fade = null;
    // The last frame holds for one frame, on the robot's timeline as on the recording's.
    const duration = times ? times[n - 1] + 1 / fps : n / fps;
    this.animation = { id: data.id, fps, nFrames: n, joints, leds, times, duration };
    poseAt(this.animation, 0, this._angles, this._leds);
    this._pushPose();
    return this.animation;
  }

  /** Play the loaded animation; resolves at its end (or on stop) with
   * {id, completed, elapsed, duration}. */
  play() {
    if (!this.animation) return Promise.reject(new Error("VirtualPepper.play: no animation loaded"));
    this.stop();
    const anim = this.animation;
    return new Promise((resolve) => {
      const t0 = epochNow();
      this._playing = { anim, t0, resolve, timer: null };
      if (this._worker) this._worker.postMessage({ type: "play", anim, t0 });
      else this._stage.play(anim, t0);
      this.events.dispatchEvent(new CustomEvent("start", { detail: { id: anim.id, duration: anim.duration } }));
      this._scheduleEnd();
    });
  }

  /** Stop playing; the pending play() resolves with completed = false. */
  stop() {
    if (!this._playing) return;
    this._syncPose();
    this._finish(false);
    // The eyes go on from where they are to neutral (the fade _finish started).
    if (this._worker) this._send({ type: "stop", angles: this._angles, leds: null });
    else { this._version++; this._stage.stop(this._angles, null); }
  }

  /** Back to how a new robot stands: StandInit, the neutral eyes, no animation loaded (a robot
   * kept from one page to the next shows each page what a robot built for it would). */
  reset() {
    this.stop();
    this._fade = null;
    this.animation = null;
    Object.assign(this._angles, STAND_INIT);
    this._leds.set(NEUTRAL_LEDS);
    this._pushPose();
  }

  /** Set one joint (radians; hands: opening fraction 0..1), clamped to the NAOqi limits. */
  setJoint(name, radians) {
    this._setJoint(name, radians);
    this._pushPose();
  }

  /** Set several joints at once from {name: radians}. */
  setPosture(posture) {
    for (const [name, value] of Object.entries(posture)) this._setJoint(name, value);
    this._pushPose();
  }

  /** Set the 48 eye-LED values (LED_COLUMNS order, each in [0, 1]). */
  setLeds(values) {
    if (!values || values.length !== LED_COLUMNS.length) {
      throw new Error(`VirtualPepper.setLeds: expected ${LED_COLUMNS.length} values, got ${values ? values.length : values}`);
    }
    this._fade = null;
    for (let i = 0; i < values.length; i++) this._leds[i] = Math.min(1, Math.max(0, Number(values[i])));
    this._pushPose();
  }

  /** The current joint angles {name: radians} (during a play: at this moment of it). */
  get angles() {
    this._syncPose();
    return Object.assign({}, this._angles);
  }

  /** The RGB colour (0..1 each) of LED k (0..7) of eye "R" or "L", as shown now. */
  ledColour(eye, k) {
    this._syncPose();
    const base = ledIndex(eye, k);
    return [this._leds[base], this._leds[base + 1], this._leds[base + 2]];
  }

  /** Position [x, y, z] (metres) of a link of the kinematic chain in the floor frame of the URDF
   * (x forward, y to the robot's left, z up), for the current pose. */
  linkPosition(name) {
    this._syncPose();
    this._kinematics.apply(this._angles, this._leds);
    return this._kinematics.linkPosition(name);
  }

  /** Frames drawn in the last (or current) play and its seconds: {frames, seconds}. */
  renderStats() {
    if (!this._worker) return Promise.resolve(this._stage.stats());
    return new Promise((resolve) => {
      const id = Math.random().toString(36).slice(2);
      this._replies.set(id, resolve);
      this._worker.postMessage({ type: "stats", id });
    });
  }

  /** An image (a Blob, WebP) of the robot as drawn now, e.g. a poster frame that a later page
   * shows while its own robot is being built; null where drawing happens on the page. */
  snapshot() {
    if (!this._worker) return Promise.resolve(null);
    return new Promise((resolve) => {
      const id = Math.random().toString(36).slice(2);
      this._replies.set(id, resolve);
      this._worker.postMessage({ type: "snapshot", id });
    });
  }

  /** Switch between the participant's fixed view and the experimenter's free (orbit) view. */
  setView(view) {
    this.view = view === "free" ? "free" : "participant";
    if (this.view === "free" && !this._orbitEnabled) this._enableOrbit();
    this._pushCamera();
  }

  resize() {
    // A hidden stage (display: none, a closed <details>) has no size: it keeps the size it was
    // drawn at, so showing it again costs no redraw when the size is the same.
    if (!this.container.clientWidth || !this.container.clientHeight) return;
    const [w, h] = this._size();
    if (this._sized && this._sized[0] === w && this._sized[1] === h) return; // nothing to redraw
    this._sized = [w, h];
    if (this._worker) this._send({ type: "size", width: w, height: h });
    else { this._version++; this._stage.setSize(w, h); }
  }

  dispose() {
    this.stop();
    this._resizeObserver.disconnect();
    if (this._worker) this._worker.terminate();
    else { cancelAnimationFrame(this._raf); this._stage.renderer.dispose(); }
    this.canvas.remove();
  }

  // --- internals ---------------------------------------------------------------------------

  _size() {
    return [this.container.clientWidth || 640, this.container.clientHeight || 480];
  }

  _setJoint(name, radians) {
    if (!(name in JOINT_LIMITS)) throw new Error(`VirtualPepper.setJoint: unknown joint "${name}"`);
    const [lo, hi] = JOINT_LIMITS[name];
    this._angles[name] = Math.min(hi, Math.max(lo, Number(radians)));
  }

  // During a play the pose is a function of time; the page computes it when asked.
  _syncPose() {
    const p = this._playing;
    if (p) poseAt(p.anim, Math.min((epochNow() - p.t0) / 1000, p.anim.duration), this._angles, this._leds);
    else if (this._fade && fadeAt(this._fade, epochNow(), this._leds)) this._fade = null;
  }

  _pushPose() {
    const leds = this._fade ? null : this._leds; // a running fade keeps going on the stage
    if (this._worker) this._send({ type: "pose", angles: this._angles, leds });
    else { this._version++; this._stage.setPose(this._angles, leds); }
  }

  // After every play the eyes fade to neutral: no animation's last colour stays on through the
  // rating that follows.
  _fadeToNeutral() {
    this._fade = { from: Float32Array.from(this._leds), to: NEUTRAL_LEDS, t0: epochNow(), ms: NEUTRAL_FADE_S * 1000 };
    const { from, to, t0, ms } = this._fade;
    if (this._worker) this._send({ type: "fade", from, to, t0, ms });
    else { this._version++; this._stage.fade(from, to, t0, ms); }
  }

  _pushCamera() {
    if (this._worker) this._send({ type: "camera", view: this.view, orbit: this._orbit });
    else { this._version++; this._stage.setCamera(this.view, this._orbit); }
  }

  // The end is decided by the clock, not by counting frames: a timer fires at the nominal end.
  // (Waking early and spinning to the end was tried: on a busy machine the scheduler preempts a
  // spinning page, so the plain timer ends closer to time.)
  _scheduleEnd() {
    const p = this._playing;
    if (!p) return;
    const remaining = p.anim.duration * 1000 - (epochNow() - p.t0);
    if (remaining <= 0) this._finish(true);
    else p.timer = setTimeout(() => this._scheduleEnd(), remaining);
  }

  _finish(completed) {
    const p = this._playing;
    this._playing = null;
    clearTimeout(p.timer);
    const elapsed = (epochNow() - p.t0) / 1000;
    if (completed) poseAt(p.anim, p.anim.duration, this._angles, this._leds);
    this._fadeToNeutral();
    const detail = { id: p.anim.id, completed, elapsed, duration: p.anim.duration };
    this.events.dispatchEvent(new CustomEvent("end", { detail }));
    p.resolve(detail);
  }

  // A small hand-written orbit (drag to turn, wheel to zoom) for the experimenter's free view.
  _enableOrbit() {
    this._orbitEnabled = true;
    const el = this.canvas;
    let last = null;
    el.addEventListener("pointerdown", (e) => { last = [e.clientX, e.clientY]; el.setPointerCapture(e.pointerId); });
    el.addEventListener("pointerup", () => { last = null; });
    el.addEventListener("pointermove", (e) => {
      if (!last || this.view !== "free") return;
      this._orbit.azimuth -= (e.clientX - last[0]) * 0.01;
      this._orbit.elevation = Math.max(-0.3, Math.min(1.4, this._orbit.elevation + (e.clientY - last[1]) * 0.01));
      last = [e.clientX, e.clientY];
      this._pushCamera();
    });
    el.addEventListener("wheel", (e) => {
      if (this.view !== "free") return;
      e.preventDefault();
      this._orbit.distance = Math.max(0.8, Math.min(6, this._orbit.distance * (1 + Math.sign(e.deltaY) * 0.1)));
      this._pushCamera();
    }, { passive: false });
  }
}

export { JOINT_NAMES, LED_COLUMNS, STAND_INIT, JOINT_LIMITS, FPS, NEUTRAL_EYES, NEUTRAL_FADE_S };
