// The virtual Pepper's body and its drawing, shared by the page (virtual_pepper.js) and the
// rendering worker (pepper_worker.js): the kinematic chain of the URDF (pepper_model.js) with
// simple shapes on it, the stage (lights, floor, camera) and a render loop on a time base.
import * as THREE from "./vendor/three/three.module.js";
import { CHAIN, JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS } from "./pepper_model.js";

const FLOOR = "base_footprint";
const ROOT = "torso";
const WHITE = 0xf5f5f3;
const LIGHT_GREY = 0xc9ccd0;
const DARK_GREY = 0x3a3d42;
const BLACK = 0x0b0c0e;

// The participant's view in the lab: seated eye height 1.2 m, robot 2.5 m in front.
export const PARTICIPANT_EYE = { distance: 2.5, height: 1.2 };
export const LOOK_AT_HEIGHT = 0.62; // middle of Pepper's 1.2 m height
// The participant's view always shows the whole robot in any pose of the animations: from the
// wheels to the top of the head (a 32 degree vertical field from the seat), and the hands'
// reach (the REBL animations' wrists reach 0.33 m to either side and 0.31 m forward, measured
// with robot.kinematics; with the hand and a margin, 0.45 m and 0.30 m). A wide stage is framed
// by the robot's height, a narrow one by its reach.
export const PARTICIPANT_FOV = 32; // degrees, vertical
export const PARTICIPANT_REACH = { side: 0.45, forward: 0.3 }; // metres from the robot's centre

/** The vertical field of view (degrees) of ``view`` on a stage of ``aspect`` (width / height). */
export function fieldOfView(view, aspect) {
  if (view !== "participant" || !(aspect > 0)) return PARTICIPANT_FOV;
  // A hand held forward is nearer the eye, so it takes the wider angle.
  const halfAngle = Math.atan(PARTICIPANT_REACH.side / (PARTICIPANT_EYE.distance - PARTICIPANT_REACH.forward)); // rad
  const fromWidth = 2 * Math.atan(Math.tan(halfAngle) / aspect) * 180 / Math.PI;
  return Math.max(PARTICIPANT_FOV, fromWidth);
}

/** Index of the red value of LED k (0..7) of eye "R" or "L" in the 48 LED columns. */
export function ledIndex(eye, k) {
  return (k * 2 + (eye === "R" ? 0 : 1)) * 3;
}

/** Epoch milliseconds, comparable between the page and its worker. */
export function epochNow() {
  return performance.timeOrigin + performance.now();
}

/** Eyes fading to a colour: ``fade`` is {from, to (48 values each), t0 (epoch ms), ms}; writes
 * the 48 LED values at ``now`` into ``leds``; true once the fade is over. */
export function fadeAt(fade, now, leds) {
  const w = fade.ms > 0 ? Math.min(1, Math.max(0, (now - fade.t0) / fade.ms)) : 1;
  for (let k = 0; k < leds.length; k++) leds[k] = fade.from[k] + (fade.to[k] - fade.from[k]) * w;
  return w >= 1;
}

/** The frame position (fractional index) at t seconds into ``anim``: frame i is shown at
 * ``anim.times[i]`` when the animation carries its robot timeline (the safety layer's local time
 * warp, robot/safety.py play_times), else at i / fps; the last frame holds. */
export function frameAt(anim, t) {
  const last = anim.nFrames - 1;
  const times = anim.times;
  if (!times) return Math.max(0, Math.min(t * anim.fps, last));
  if (t <= times[0]) return 0;
  if (t >= times[last]) return last;
  let lo = 0, hi = last; // times[lo] <= t < times[hi]
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid; else hi = mid;
  }
  return lo + (t - times[lo]) / (times[hi] - times[lo]);
}

/** The pose at t seconds into ``anim`` ({fps, nFrames, joints, leds} flat arrays, optional
 * ``times``): linearly interpolated between the frames around :func:`frameAt`. Writes into
 * ``angles`` (object) and ``leds`` (48 values). */
export function poseAt(anim, t, angles, leds) {
  const x = frameAt(anim, t);
  const i = Math.floor(x);
  const j = Math.min(i + 1, anim.nFrames - 1);
  const w = x - i;
  const nj = JOINT_NAMES.length, nl = LED_COLUMNS.length;
  for (let k = 0; k < nj; k++) {
    const v = anim.joints[i * nj + k] * (1 - w) + anim.joints[j * nj + k] * w;
    const [lo, hi] = JOINT_LIMITS[JOINT_NAMES[k]];
    angles[JOINT_NAMES[k]] = Math.min(hi, Math.max(lo, v));
  }
  for (let k = 0; k < nl; k++) leds[k] = anim.leds[i * nl + k] * (1 - w) + anim.leds[j * nl + k] * w;
}

/** Camera position and target (three.js world: y up, the robot faces +x). */
export function cameraPose(view, orbit) {
  if (view === "participant") return { eye: [PARTICIPANT_EYE.distance, PARTICIPANT_EYE.height, 0], target: [0, LOOK_AT_HEIGHT, 0] };
  return {
    eye: [orbit.distance * Math.cos(orbit.elevation) * Math.cos(orbit.azimuth),
      LOOK_AT_HEIGHT + orbit.distance * Math.sin(orbit.elevation),
      -orbit.distance * Math.cos(orbit.elevation) * Math.sin(orbit.azimuth)],
    target: [0, LOOK_AT_HEIGHT, 0],
  };
}

/** Pepper as a three.js group: ``links`` by URDF link name, posed by ``apply()``. With
 * ``shapes: false`` only the chain is built (for kinematics on the page). */
export class PepperBody {
  constructor({ shapes = true } = {}) {
    this.robot = new THREE.Group();
    this.robot.rotation.x = -Math.PI / 2; // URDF z-up -> three.js y-up; the robot faces +x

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
    this.fingers = { L: [], R: [] };
    this.ledMeshes = [];
    if (shapes) this._buildShapes();
  }

  /** Pose the body: joint angles {name: radians} and 48 LED values. */
  apply(angles, leds) {
    const rot = new THREE.Matrix4();
    const axis = new THREE.Vector3();
    for (const { joint, node, reversed } of this.jointNodes) {
      const m = node.matrix.copy(this._fixed[joint.name]);
      if (joint.axis && !joint.name.endsWith("Hand")) {
        axis.set(joint.axis[0], joint.axis[1], joint.axis[2]);
        m.multiply(rot.makeRotationAxis(axis, angles[joint.name] ?? 0));
      }
      if (reversed) m.invert();
      node.matrixWorldNeedsUpdate = true;
    }
    for (const side of ["L", "R"]) {
      const open = angles[`${side}Hand`];
      const curl = (1 - open) * 1.35; // radians of bend per finger, split over two phalanges
      for (const f of this.fingers[side]) {
        f.base.rotation.z = f.sign * curl * 0.55;
        f.tip.rotation.z = f.sign * curl * 0.45;
      }
    }
    for (let i = 0; i < this.ledMeshes.length; i++) {
      const c = this.ledMeshes[i];
      const base = ledIndex(c.eye, c.k);
      const [r, g, b] = [leds[base], leds[base + 1], leds[base + 2]];
      c.mesh.material.color.setRGB(r, g, b, THREE.SRGBColorSpace);
    }
  }

  /** Position [x, y, z] (metres) of a link in the URDF floor frame (x forward, y left, z up). */
  linkPosition(name) {
    if (!this.links[name]) throw new Error(`unknown link "${name}"`);
    this.robot.updateMatrixWorld(true);
    const p = new THREE.Vector3().setFromMatrixPosition(this.links[name].matrixWorld);
    return [p.x, -p.z, p.y]; // three.js world (y up) -> URDF floor frame (z up)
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
    this._mesh(new THREE.LatheGeometry(profile, 40), M.white, "torso", [-0.02, 0, 0], Z, [0.72, 1, 1]);
    this._mesh(new THREE.CylinderGeometry(0.035, 0.045, 0.06, 20), M.grey, "torso", [-0.035, 0, 0.14], Z);
    const tablet = new THREE.Group();
    this.links.Tablet_frame.add(tablet);
    this._mesh(new THREE.BoxGeometry(0.018, 0.27, 0.185), M.white, tablet, [0.006, 0, 0]);
    this._mesh(new THREE.BoxGeometry(0.004, 0.245, 0.155), M.screen, tablet, [0.0155, 0, 0]);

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
      // LED k (device .../{45k}Deg) covers 45 degrees: LED 0 at the top, then round towards the
      // nose (clockwise on the right eye as the viewer sees it, anticlockwise on the left), as
      // in Aldebaran's face-LED diagram (NAO and Pepper share the numbering).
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

/** The drawn scene on a canvas (an HTMLCanvasElement, or an OffscreenCanvas in the worker),
 * with its own loop: ``tick(epochMs)`` draws when something changed or an animation plays. */
export class Stage {
  constructor(canvas, { width, height, pixelRatio = 1, background = 0xdfe4ea, view = "participant" }) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.pixelRatio = Math.min(pixelRatio, 2);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(background);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.2));
    const key = new THREE.DirectionalLight(0xffffff, 1.6);
    key.position.set(2.0, 3.0, 1.5);
    this.scene.add(key);
    const fill = new THREE.DirectionalLight(0xffffff, 0.6);
    fill.position.set(-1.5, 1.5, -2.0);
    this.scene.add(fill);
    const floor = new THREE.Mesh(new THREE.CircleGeometry(3, 48), new THREE.MeshLambertMaterial({ color: 0xc4c8cc }));
    floor.rotation.x = -Math.PI / 2;
    this.scene.add(floor);
    const shadow = new THREE.Mesh(new THREE.CircleGeometry(0.34, 48),
      new THREE.MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.18, depthWrite: false }));
    shadow.rotation.x = -Math.PI / 2;
    shadow.position.y = 0.001;
    this.scene.add(shadow);
    this.body = new PepperBody();
    this.scene.add(this.body.robot);
    this.camera = new THREE.PerspectiveCamera(PARTICIPANT_FOV, width / height, 0.05, 50);
    this.angles = {};
    this.leds = new Float32Array(LED_COLUMNS.length);
    this.playing = null; // {anim, t0 (epoch ms), frames}
    this.fading = null;  // {from, to, t0, ms}: the eyes fading to neutral after a play
    this.lastPlay = { frames: 0, seconds: 0 };
    this.dirty = true;
    this.setSize(width, height);
    this.setCamera(view, { azimuth: 0, elevation: 0.2, distance: PARTICIPANT_EYE.distance });
  }

  setSize(width, height) {
    if (!width || !height) return;
    this.width = width;
    this.height = height;
    this.renderer.setPixelRatio(this.pixelRatio);
    this.renderer.setSize(width, height, false); // the page sizes the canvas element with CSS
    this.camera.aspect = width / height;
    if (this.view) this.camera.fov = fieldOfView(this.view, this.camera.aspect);
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  setCamera(view, orbit) {
    const { eye, target } = cameraPose(view, orbit);
    this.view = view;
    this.camera.position.set(...eye);
    this.camera.lookAt(...target);
    this.camera.fov = fieldOfView(view, this.camera.aspect);
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  setPose(angles, leds) {
    Object.assign(this.angles, angles);
    if (leds) { this.leds.set(leds); this.fading = null; }
    this.dirty = true;
  }

  play(anim, t0) {
    this.fading = null;
    this.playing = { anim, t0, frames: 0, gap: 1000 / 60, last: null, n: 0 };
  }

  /** Fade the eyes from ``from`` to ``to`` (48 values each) over ``ms`` from ``t0`` (epoch ms),
   * once no play is running. */
  fade(from, to, t0, ms) {
    this.fading = { from: Float32Array.from(from), to: Float32Array.from(to), t0, ms };
    this.dirty = true;
  }

  stop(angles, leds) {
    this._endPlay();
    this.setPose(angles, leds);
  }

  /** Frames drawn during the current (or else the last) play, and its seconds so far; and what
   * the renderer holds on the GPU (three.js' counts: geometries, textures, shader programs), which
   * stays the same however long the stage lives (bench/robot_ready.py checks it over a study). */
  stats() {
    const p = this.playing;
    const play = p ? { frames: p.frames, seconds: (epochNow() - p.t0) / 1000 } : this.lastPlay;
    const { geometries, textures } = this.renderer.info.memory;
    return { ...play, gpu: { geometries, textures, programs: (this.renderer.info.programs || []).length } };
  }

  _endPlay() {
    const p = this.playing;
    if (!p) return;
    this.lastPlay = { frames: p.frames, seconds: (epochNow() - p.t0) / 1000 };
    this.playing = null;
  }

  /** One display frame at ``now`` (epoch ms); returns true when it drew. */
  tick(now) {
    const p = this.playing;
    if (p) {
      const t = (now - p.t0) / 1000;
      if (t >= p.anim.duration) {
        poseAt(p.anim, p.anim.duration, this.angles, this.leds);
        this._endPlay();
        this.dirty = true;
      } else {
        this._adapt(p, now);
        poseAt(p.anim, Math.max(0, t), this.angles, this.leds);
        p.frames += 1;
        this.dirty = true;
      }
    }
    const f = this.fading;
    if (f && !this.playing) {
      if (fadeAt(f, now, this.leds)) this.fading = null;
      this.dirty = true;
    }
    if (!this.dirty) return false;
    this.body.apply(this.angles, this.leds);
    this.renderer.render(this.scene, this.camera);
    this.dirty = false;
    return true;
  }

  // On a slow display (software rendering, an old laptop) frames come late; drawing fewer pixels
  // keeps the picture moving. The time base keeps the timing either way.
  _adapt(p, now) {
    if (p.last !== null) p.gap = 0.9 * p.gap + 0.1 * (now - p.last);
    p.last = now;
    p.n += 1;
    if (p.n > 20 && p.gap > 50 && this.pixelRatio > 0.5) {
      this.pixelRatio = Math.max(0.5, this.pixelRatio * 0.8);
      this.setSize(this.width, this.height);
      p.n = 0;
    }
  }
}
