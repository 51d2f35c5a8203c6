// The virtual Pepper: a Pepper drawn with three.js from simple shapes on the real kinematic chain
// (joint origins and axes of the URDF, carried in pepper_model.js), playing the generator's
// animation JSON on a time base so that it keeps the animation's duration on any display.
//
// API (docs/architecture.md):
//   const pepper = new VirtualPepper(container, {view: "participant" | "free"});
//   pepper.load(animationJson);            // the JSON of generator/animation.py (object or string)
//   await pepper.play();                   // resolves at the end with {completed, elapsed, ...}
//   pepper.events.addEventListener("start" | "end", e => e.detail);
//   pepper.setJoint(name, radians); pepper.setLeds(array48); pepper.stop();
//
// Frames: URDF coordinates inside the robot (x forward, y robot's left, z up, metres); one
// rotation maps them onto three.js's y-up world. Nothing is fetched from outside the server.
import * as THREE from "./vendor/three/three.module.js";
import { CHAIN, FPS, JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS, STAND_INIT } from "./pepper_model.js";

const FLOOR = "base_footprint";
const ROOT = "torso";
const WHITE = 0xf5f5f3;
const LIGHT_GREY = 0xc9ccd0;
const DARK_GREY = 0x3a3d42;
const BLACK = 0x0b0c0e;

// The participant's view in the lab: seated eye height 1.2 m, robot 2.5 m in front.
const PARTICIPANT_EYE = { distance: 2.5, height: 1.2 };
const LOOK_AT_HEIGHT = 0.62; // middle of Pepper's 1.2 m height

export class VirtualPepper {
  /** @param {HTMLElement} container @param {{view?: "participant"|"free", background?: number}} options */
  constructor(container, options = {}) {
    this.container = container;
    this.view = options.view || "participant";
    this.events = new EventTarget();
    this.angles = Object.assign({}, STAND_INIT);
    this.leds = new Float32Array(LED_COLUMNS.length);
    this.animation = null;
    this.stats = { framesRendered: 0, lastPlay: null };
    this._playing = null;
    this._dirty = true;

    const width = container.clientWidth || 640;
    const height = container.clientHeight || 480;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: false });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setSize(width, height);
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.renderer.domElement.classList.add("virtual-pepper-canvas");
    container.appendChild(this.renderer.domElement);

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(options.background ?? 0xdfe4ea);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.2));
    const key = new THREE.DirectionalLight(0xffffff, 1.6);
    key.position.set(2.0, 3.0, 1.5);
    this.scene.add(key);
    const fill = new THREE.DirectionalLight(0xffffff, 0.6);
    fill.position.set(-1.5, 1.5, -2.0);
    this.scene.add(fill);

    this.camera = new THREE.PerspectiveCamera(32, width / height, 0.05, 50);
    this._orbit = { azimuth: 0, elevation: 0.2, distance: PARTICIPANT_EYE.distance };
    this._placeCamera();
    if (this.view === "free") this._enableOrbit();

    this._buildFloor();
    this._buildRobot();
    this._applyPosture();

    this._resizeObserver = new ResizeObserver(() => this.resize());
    this._resizeObserver.observe(container);
    this._loop = this._loop.bind(this);
    this._raf = requestAnimationFrame(this._loop);
  }

  // --- public API -------------------------------------------------------------------------

  /** Load an animation (object or JSON text) and show its first frame. */
  load(animationJson) {
    const data = typeof animationJson === "string" ? JSON.parse(animationJson) : animationJson;
    for (const key of ["fps", "joint_names", "frames", "led_names", "led_frames"]) {
      if (!(key in data)) throw new Error(`animation ${data.id ?? "?"}: missing key "${key}"`);
    }
    if (!data.frames.length) throw new Error(`animation ${data.id ?? "?"}: no frames`);
    if (data.frames.length !== data.led_frames.length) {
      throw new Error(`animation ${data.id ?? "?"}: ${data.frames.length} joint frames but ${data.led_frames.length} LED frames`);
    }
    // Columns are looked up by name, so any order of joint_names / led_names plays correctly.
    const jointIndex = JOINT_NAMES.map((n) => data.joint_names.indexOf(n));
    const ledIndex = LED_COLUMNS.map((n) => data.led_names.indexOf(n));
    const missing = JOINT_NAMES.filter((_, i) => jointIndex[i] < 0).concat(LED_COLUMNS.filter((_, i) => ledIndex[i] < 0));
    if (missing.length) throw new Error(`animation ${data.id ?? "?"}: missing columns ${missing.join(", ")}`);
    const n = data.frames.length;
    const joints = new Float64Array(n * JOINT_NAMES.length);
    const leds = new Float32Array(n * LED_COLUMNS.length);
    for (let f = 0; f < n; f++) {
      for (let j = 0; j < JOINT_NAMES.length; j++) joints[f * JOINT_NAMES.length + j] = data.frames[f][jointIndex[j]];
      for (let l = 0; l < LED_COLUMNS.length; l++) leds[f * LED_COLUMNS.length + l] = data.led_frames[f][ledIndex[l]];
    }
    this.stop();
    this.animation = { id: data.id, fps: Number(data.fps), nFrames: n, joints, leds, duration: n / Number(data.fps) };
    this._showTime(0);
    return this.animation;
  }

  /** Play the loaded animation; resolves at its end (or on stop) with a summary. */
  play() {
    if (!this.animation) return Promise.reject(new Error("VirtualPepper.play: no animation loaded"));
    this.stop();
    const anim = this.animation;
    return new Promise((resolve) => {
      const t0 = performance.now();
      this._playing = { anim, t0, resolve, frames: 0, timer: null };
      this._adapt = null;
      this._showTime(0);
      this.events.dispatchEvent(new CustomEvent("start", { detail: { id: anim.id, duration: anim.duration, startedAt: t0 } }));
      this._scheduleEnd();
    });
  }

  /** Stop playing; the pending play() resolves with completed = false. */
  stop() {
    if (this._playing) this._finish(false);
  }

  /** Set one joint (radians; hands: opening fraction 0..1), clamped to the NAOqi limits. */
  setJoint(name, radians) {
    if (!(name in JOINT_LIMITS)) throw new Error(`VirtualPepper.setJoint: unknown joint "${name}"`);
    const [lo, hi] = JOINT_LIMITS[name];
    this.angles[name] = Math.min(hi, Math.max(lo, Number(radians)));
    this._dirty = true;
  }

  /** Set several joints at once from {name: radians}. */
  setPosture(posture) {
    for (const [name, value] of Object.entries(posture)) this.setJoint(name, value);
  }

  /** Set the 48 eye-LED values (LED_COLUMNS order, each in [0, 1]). */
  setLeds(values) {
    if (!values || values.length !== LED_COLUMNS.length) {
      throw new Error(`VirtualPepper.setLeds: expected ${LED_COLUMNS.length} values, got ${values ? values.length : values}`);
    }
    for (let i = 0; i < values.length; i++) this.leds[i] = Math.min(1, Math.max(0, Number(values[i])));
    this._dirty = true;
  }

  /** The RGB colour (0..1 each) of LED k (0..7) of eye "R" or "L", as currently shown. */
  ledColour(eye, k) {
    const base = (k * 2 + (eye === "R" ? 0 : 1)) * 3;
    return [this.leds[base], this.leds[base + 1], this.leds[base + 2]];
  }

  /** Switch between the participant's fixed view and the experimenter's free (orbit) view. */
  setView(view) {
    this.view = view === "free" ? "free" : "participant";
    if (this.view === "free" && !this._orbitEnabled) this._enableOrbit();
    this._placeCamera();
  }

  /** Position [x, y, z] (metres) of a link of the kinematic chain in the floor frame of the URDF
   * (x forward, y to the robot's left, z up), as drawn now. */
  linkPosition(name) {
    if (!this.links[name]) throw new Error(`VirtualPepper.linkPosition: unknown link "${name}"`);
    this._applyPosture();
    this.scene.updateMatrixWorld(true);
    const p = new THREE.Vector3().setFromMatrixPosition(this.links[name].matrixWorld);
    return [p.x, -p.z, p.y]; // three.js world (y up) -> URDF floor frame (z up)
  }

  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    if (!w || !h) return;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this._dirty = true;
  }

  dispose() {
    this.stop();
    cancelAnimationFrame(this._raf);
    this._resizeObserver.disconnect();
    this.renderer.dispose();
    this.renderer.domElement.remove();
  }

  // --- playback on a time base -------------------------------------------------------------

  /** Pose for time t (seconds from the animation's start): frame i is shown at i / fps,
   * linearly interpolated towards frame i + 1; the last frame holds until n / fps. */
  _showTime(t) {
    const a = this.animation;
    const x = Math.max(0, Math.min(t * a.fps, a.nFrames - 1));
    const i = Math.floor(x);
    const j = Math.min(i + 1, a.nFrames - 1);
    const w = x - i;
    const nj = JOINT_NAMES.length, nl = LED_COLUMNS.length;
    for (let k = 0; k < nj; k++) {
      const v = a.joints[i * nj + k] * (1 - w) + a.joints[j * nj + k] * w;
      const [lo, hi] = JOINT_LIMITS[JOINT_NAMES[k]];
      this.angles[JOINT_NAMES[k]] = Math.min(hi, Math.max(lo, v));
    }
    for (let k = 0; k < nl; k++) this.leds[k] = a.leds[i * nl + k] * (1 - w) + a.leds[j * nl + k] * w;
    this._dirty = true;
  }

  // The end is decided by the clock, not by counting frames: a timer fires at the nominal end
  // even when the page renders slowly or requestAnimationFrame is throttled.
  _scheduleEnd() {
    const p = this._playing;
    if (!p) return;
    const remaining = p.anim.duration * 1000 - (performance.now() - p.t0);
    if (remaining <= 0) this._finish(true);
    else p.timer = setTimeout(() => this._scheduleEnd(), remaining);
  }

  _finish(completed) {
    const p = this._playing;
    this._playing = null;
    clearTimeout(p.timer);
    const elapsed = (performance.now() - p.t0) / 1000;
    if (completed) this._showTime(p.anim.duration);
    const detail = {
      id: p.anim.id, completed, elapsed, duration: p.anim.duration,
      framesRendered: p.frames, renderRate: p.frames / Math.max(elapsed, 1e-9),
    };
    this.stats.lastPlay = detail;
    this.events.dispatchEvent(new CustomEvent("end", { detail }));
    p.resolve(detail);
    this._dirty = true; // the last frame is drawn on the next display frame, after the end is signalled
  }

  _loop(now) {
    this._raf = requestAnimationFrame(this._loop);
    const p = this._playing;
    if (p) {
      const t = (performance.now() - p.t0) / 1000;
      if (t >= p.anim.duration) { this._finish(true); return; }
      this._adaptResolution(now);
      // On a display slower than the animation, skip drawing just before the end so that the
      // end timer finds the page idle (a draw can wait on the GPU); the end frame follows it.
      if (p.anim.duration - t < 1.5 * this._adapt.gap / 1000) return;
      this._showTime(t);
      p.frames += 1;
    }
    if (this._dirty) this._render();
  }

  // On a slow display (software rendering, an old laptop) frames come late; drawing fewer pixels
  // keeps the picture moving smoothly. The time base keeps the timing either way.
  _adaptResolution(now) {
    const a = this._adapt || (this._adapt = { last: now, gap: 1000 / 60, n: 0 });
    a.gap = 0.9 * a.gap + 0.1 * (now - a.last);
    a.last = now;
    a.n += 1;
    const ratio = this.renderer.getPixelRatio();
    if (a.n > 20 && a.gap > 50 && ratio > 0.5) {
      this.renderer.setPixelRatio(Math.max(0.5, ratio * 0.8));
      this.renderer.setSize(this.container.clientWidth, this.container.clientHeight);
      a.n = 0;
    }
  }

  _render() {
    this._applyPosture();
    this.renderer.render(this.scene, this.camera);
    this.stats.framesRendered += 1;
    this._dirty = false;
  }

  // --- camera ------------------------------------------------------------------------------

  _placeCamera() {
    // World (three.js) coordinates: y up, the robot faces +x.
    const o = this._orbit;
    let eye;
    if (this.view === "participant") {
      eye = new THREE.Vector3(PARTICIPANT_EYE.distance, PARTICIPANT_EYE.height, 0);
    } else {
      eye = new THREE.Vector3(
        o.distance * Math.cos(o.elevation) * Math.cos(o.azimuth),
        LOOK_AT_HEIGHT + o.distance * Math.sin(o.elevation),
        -o.distance * Math.cos(o.elevation) * Math.sin(o.azimuth));
    }
    this.camera.position.copy(eye);
    this.camera.lookAt(0, LOOK_AT_HEIGHT, 0);
    this._dirty = true;
  }

  // A small hand-written orbit (drag to turn, wheel to zoom) for the experimenter's free view.
  _enableOrbit() {
    this._orbitEnabled = true;
    const el = this.renderer.domElement;
    let last = null;
    el.addEventListener("pointerdown", (e) => { last = [e.clientX, e.clientY]; el.setPointerCapture(e.pointerId); });
    el.addEventListener("pointerup", () => { last = null; });
    el.addEventListener("pointermove", (e) => {
      if (!last || this.view !== "free") return;
      this._orbit.azimuth -= (e.clientX - last[0]) * 0.01;
      this._orbit.elevation = Math.max(-0.3, Math.min(1.4, this._orbit.elevation + (e.clientY - last[1]) * 0.01));
      last = [e.clientX, e.clientY];
      this._placeCamera();
    });
    el.addEventListener("wheel", (e) => {
      if (this.view !== "free") return;
      e.preventDefault();
      this._orbit.distance = Math.max(0.8, Math.min(6, this._orbit.distance * (1 + Math.sign(e.deltaY) * 0.1)));
      this._placeCamera();
    }, { passive: false });
  }

  // --- the robot ---------------------------------------------------------------------------

  _buildFloor() {
    const floor = new THREE.Mesh(new THREE.CircleGeometry(3, 48), new THREE.MeshLambertMaterial({ color: 0xc4c8cc }));
    floor.rotation.x = -Math.PI / 2;
    this.scene.add(floor);
    const shadow = new THREE.Mesh(new THREE.CircleGeometry(0.34, 48),
      new THREE.MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.18, depthWrite: false }));
    shadow.rotation.x = -Math.PI / 2;
    shadow.position.y = 0.001;
    this.scene.add(shadow);
  }

  _buildRobot() {
    this.robot = new THREE.Group();
    this.robot.rotation.x = -Math.PI / 2; // URDF z-up -> three.js y-up; the robot faces +x
    this.scene.add(this.robot);

    this.materials = {
      white: new THREE.MeshLambertMaterial({ color: WHITE }),
      grey: new THREE.MeshLambertMaterial({ color: LIGHT_GREY }),
      dark: new THREE.MeshLambertMaterial({ color: DARK_GREY }),
      black: new THREE.MeshLambertMaterial({ color: BLACK }),
      screen: new THREE.MeshLambertMaterial({ color: 0x1a2430, emissive: 0x0c1620 }),
    };

    // The tree is re-rooted at the floor: joints between the floor and the torso (the legs) are
    // traversed child -> parent, so their transform is inverted.
    const parentOf = {};
    for (const j of CHAIN) parentOf[j.child] = j;
    const reversed = new Set();
    for (let link = FLOOR; link !== ROOT; link = parentOf[link].parent) reversed.add(parentOf[link].name);

    this.links = { [FLOOR]: new THREE.Group() };
    this.robot.add(this.links[FLOOR]);
    this.jointNodes = [];
    const pending = [FLOOR];
    while (pending.length) {
      const link = pending.shift();
      for (const j of CHAIN) {
        let next = null;
        if (reversed.has(j.name) && j.child === link) next = j.parent;
        else if (!reversed.has(j.name) && j.parent === link) next = j.child;
        if (!next || this.links[next]) continue;
        const node = new THREE.Group();
        node.matrixAutoUpdate = false;
        this.links[link].add(node);
        this.links[next] = node;
        this.jointNodes.push({ joint: j, node, reversed: reversed.has(j.name) });
        pending.push(next);
      }
    }
    this._fixed = {};
    for (const { joint } of this.jointNodes) {
      const m = new THREE.Matrix4().makeRotationFromEuler(new THREE.Euler(joint.rpy[0], joint.rpy[1], joint.rpy[2], "ZYX"));
      m.setPosition(joint.xyz[0], joint.xyz[1], joint.xyz[2]);
      this._fixed[joint.name] = m;
    }
    this._buildShapes();
  }

  _applyPosture() {
    const rot = new THREE.Matrix4();
    const axis = new THREE.Vector3();
    for (const { joint, node, reversed } of this.jointNodes) {
      const m = node.matrix.copy(this._fixed[joint.name]);
      if (joint.axis && !joint.name.endsWith("Hand")) {
        axis.set(joint.axis[0], joint.axis[1], joint.axis[2]);
        m.multiply(rot.makeRotationAxis(axis, this.angles[joint.name] ?? 0));
      }
      if (reversed) m.invert();
      node.matrixWorldNeedsUpdate = true;
    }
    for (const side of ["L", "R"]) {
      const open = this.angles[`${side}Hand`];
      const curl = (1 - open) * 1.35; // radians of bend per finger, split over two phalanges
      for (const f of this.fingers[side]) {
        f.base.rotation.z = f.sign * curl * 0.55;
        f.tip.rotation.z = f.sign * curl * 0.45;
      }
    }
    for (let i = 0; i < this.ledMeshes.length; i++) {
      const c = this.ledMeshes[i];
      const [r, g, b] = this.ledColour(c.eye, c.k);
      c.mesh.material.color.setRGB(r, g, b, THREE.SRGBColorSpace);
    }
  }

  _mesh(geometry, material, link, position = [0, 0, 0], rotation = [0, 0, 0], scale = [1, 1, 1]) {
    const mesh = new THREE.Mesh(geometry, material);
    mesh.position.set(...position);
    mesh.rotation.set(...rotation);
    mesh.scale.set(...scale);
    (typeof link === "string" ? this.links[link] : link).add(mesh);
    return mesh;
  }

  _buildShapes() {
    const M = this.materials;
    const X = [0, 0, Math.PI / 2]; // cylinders are built along y; this turns them along x
    const Z = [Math.PI / 2, 0, 0]; // ... and this along z

    // Wheeled base: a flared skirt on the floor, three omni wheels, a dark bumper band.
    this._mesh(new THREE.CylinderGeometry(0.17, 0.245, 0.24, 40), M.white, "Tibia", [-0.02, 0, -0.214], Z, [1, 1, 0.9]);
    this._mesh(new THREE.CylinderGeometry(0.247, 0.25, 0.035, 40), M.dark, "Tibia", [-0.02, 0, -0.316], Z, [1, 1, 0.9]);
    for (const w of ["WheelFL_link", "WheelFR_link", "WheelB_link"]) {
      this._mesh(new THREE.CylinderGeometry(0.055, 0.055, 0.04, 24), M.dark, w, [-0.01, 0, -0.015], X);
    }
    // Shin: from the base up to the knee.
    this._mesh(new THREE.CylinderGeometry(0.085, 0.15, 0.14, 32), M.white, "Tibia", [-0.01, 0, -0.05], Z);
    this._mesh(new THREE.SphereGeometry(0.075, 24, 16), M.grey, "Tibia", [0, 0, 0]);
    // Thigh (Pelvis link): knee to hip.
    this._mesh(new THREE.CylinderGeometry(0.085, 0.075, 0.27, 32), M.white, "Pelvis", [0, 0, -0.134], Z, [1.1, 1, 1]);
    this._mesh(new THREE.SphereGeometry(0.085, 24, 16), M.grey, "Hip", [0, 0, 0], [0, 0, 0], [1, 1.1, 0.8]);
    // Torso: waist to shoulders, wider at the top, with the tablet on the chest.
    // The torso is turned (lathe) from its profile: radius against height in the torso frame.
    const profile = [[0.0, -0.2], [0.082, -0.2], [0.088, -0.12], [0.1, -0.04], [0.122, 0.03],
      [0.132, 0.075], [0.122, 0.115], [0.085, 0.14], [0.0, 0.15]].map(([r, z]) => new THREE.Vector2(r, z));
    this._mesh(new THREE.LatheGeometry(profile, 40), M.white, "torso", [-0.015, 0, 0], Z, [0.78, 1, 1]);
    this._mesh(new THREE.CylinderGeometry(0.035, 0.045, 0.06, 20), M.grey, "torso", [-0.035, 0, 0.14], Z);
    const tablet = new THREE.Group();
    this.links.Tablet_frame.add(tablet);
    this._mesh(new THREE.BoxGeometry(0.018, 0.27, 0.185), M.white, tablet, [-0.004, 0, 0]);
    this._mesh(new THREE.BoxGeometry(0.004, 0.245, 0.155), M.screen, tablet, [0.006, 0, 0]);

    // Head: a slightly flattened sphere, eyes with 8 LEDs on a ring each, mouth, ears, camera.
    this._mesh(new THREE.CylinderGeometry(0.04, 0.05, 0.06, 20), M.grey, "Head", [-0.01, 0, 0.03], Z);
    this._mesh(new THREE.SphereGeometry(0.108, 40, 28), M.white, "Head", [0.0, 0, 0.118], [0, 0, 0], [0.98, 1.02, 0.93]);
    for (const side of [1, -1]) {
      this._mesh(new THREE.CylinderGeometry(0.038, 0.038, 0.012, 24), M.grey, "Head", [-0.005, side * 0.105, 0.115], [0, 0, 0]);
    }
    this._mesh(new THREE.SphereGeometry(0.006, 12, 8), M.black, "CameraTop_frame", [0.004, 0, 0]);
    this._mesh(new THREE.BoxGeometry(0.006, 0.03, 0.005), M.dark, "Head", [0.1005, 0, 0.067], [0, -0.5, 0]);
    this.ledMeshes = [];
    for (const eye of ["R", "L"]) {
      // Each eye sits on the head's sphere, turned outwards like Pepper's; its local frame has
      // x towards the robot's left, y up and z forward, so ring angles read as the viewer sees them.
      const mount = new THREE.Group();
      mount.position.set(0.0, 0, 0.122);
      mount.rotation.z = eye === "R" ? -0.36 : 0.36; // the robot's right eye is on its -y side
      this.links.Head.add(mount);
      const eyeGroup = new THREE.Group();
      eyeGroup.position.set(0.1112, 0, 0);
      eyeGroup.quaternion.setFromRotationMatrix(new THREE.Matrix4().makeBasis(
        new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1), new THREE.Vector3(1, 0, 0)));
      mount.add(eyeGroup);
      this._mesh(new THREE.CircleGeometry(0.0265, 32), M.black, eyeGroup, [0, 0, 0.0005]);
      // LED k covers 45 degrees starting at the top, going round towards the nose for the right
      // eye and mirrored for the left (the NAOqi diagram numbers both eyes symmetrically).
      for (let k = 0; k < 8; k++) {
        const dir = eye === "R" ? -1 : 1;
        const centre = Math.PI / 2 + dir * k * Math.PI / 4;
        const geom = new THREE.RingGeometry(0.0155, 0.0255, 6, 1, centre - Math.PI / 8 + 0.04, Math.PI / 4 - 0.08);
        const mesh = this._mesh(geom, new THREE.MeshBasicMaterial({ color: 0x000000 }), eyeGroup, [0, 0, 0.0012]);
        this.ledMeshes.push({ eye, k, mesh });
      }
    }

    // Arms: shoulder ball, upper arm along x to the elbow, forearm to the wrist, a hand with
    // three fingers and a thumb that curl as the hand closes.
    this.fingers = { L: [], R: [] };
    for (const s of ["L", "R"]) {
      const side = s === "L" ? 1 : -1;
      this._mesh(new THREE.SphereGeometry(0.05, 24, 16), M.white, `${s}Shoulder`, [0, -side * 0.005, 0]);
      this._mesh(new THREE.CylinderGeometry(0.04, 0.036, 0.17, 24), M.white, `${s}Bicep`, [0.095, side * 0.012, 0], X);
      this._mesh(new THREE.SphereGeometry(0.036, 20, 14), M.grey, `${s}Elbow`, [0, 0, 0]);
      this._mesh(new THREE.CylinderGeometry(0.034, 0.028, 0.15, 24), M.white, `${s}ForeArm`, [0.075, 0, 0], X);
      const wrist = this.links[`${s.toLowerCase()}_wrist`];
      this._mesh(new THREE.CylinderGeometry(0.027, 0.027, 0.02, 20), M.grey, wrist, [0.0, 0, 0], X);
      // The palm faces the body when WristYaw = 0 (normal along -side * y).
      this._mesh(new THREE.BoxGeometry(0.065, 0.026, 0.055), M.white, wrist, [0.042, 0, 0], [0, 0, 0], [1, 1, 1]);
      const curlSign = -side; // fingers curl towards the palm
      for (const [z, len] of [[-0.019, 0.034], [0, 0.038], [0.019, 0.034]]) {
        this.fingers[s].push(this._finger(wrist, [0.074, 0, z], len, curlSign));
      }
      this.fingers[s].push(this._finger(wrist, [0.035, -side * 0.012, 0.03], 0.03, curlSign, [Math.PI / 2.5 * side, 0, 0]));
    }
  }

  _finger(parent, position, length, sign, rotation = [0, 0, 0]) {
    const M = this.materials;
    const base = new THREE.Group();
    base.position.set(...position);
    base.rotation.set(...rotation);
    parent.add(base);
    const seg = length / 2;
    this._mesh(new THREE.CapsuleGeometry(0.0075, seg, 4, 10), M.white, base, [seg / 2, 0, 0], [0, 0, Math.PI / 2]);
    const tip = new THREE.Group();
    tip.position.set(seg, 0, 0);
    base.add(tip);
    this._mesh(new THREE.CapsuleGeometry(0.007, seg, 4, 10), M.white, tip, [seg / 2, 0, 0], [0, 0, Math.PI / 2]);
    return { base, tip, sign };
  }
}

export { JOINT_NAMES, LED_COLUMNS, STAND_INIT, JOINT_LIMITS, FPS };
