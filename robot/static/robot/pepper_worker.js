// The virtual Pepper's renderer in a worker: it draws on the page's canvas (an OffscreenCanvas)
// so that drawing, however slow, never delays the page's clock, events and timers.
import { Stage, epochNow } from "./pepper_body.js";

const IDLE_MS = 16;
let stage = null;
let canvas = null; // the OffscreenCanvas drawn on

// Draw inside requestAnimationFrame (what presents an OffscreenCanvas frame); when nothing
// changes, wait on a timer instead, since a worker's requestAnimationFrame stalls when a
// callback draws nothing (seen in headless Chromium).
let version = 0; // of the last change received from the page

let presented = null; // version drawn in the previous frame, reported once it is on screen

function draw() {
  // The frame drawn in the previous callback has been presented by now.
  if (presented !== null) self.postMessage({ type: "drawn", version: presented });
  presented = null;
  const drawing = version;
  if (stage.tick(epochNow())) presented = drawing;
  schedule();
}

function schedule() {
  if (stage.dirty || stage.playing || stage.fading || presented !== null) self.requestAnimationFrame(draw);
  else setTimeout(schedule, IDLE_MS);
}

self.onmessage = ({ data }) => {
  if (data.version !== undefined) version = data.version;
  switch (data.type) {
    case "init":
      canvas = data.canvas;
      stage = new Stage(data.canvas, data.options);
      stage.setPose(data.angles, data.leds);
      schedule();
      break;
    case "size": stage.setSize(data.width, data.height); break;
    case "camera": stage.setCamera(data.view, data.orbit); break;
    case "pose": stage.setPose(data.angles, data.leds); break;
    case "play": stage.play(data.anim, data.t0); break;
    case "stop": stage.stop(data.angles, data.leds); break;
    case "fade": stage.fade(data.from, data.to, data.t0, data.ms); break;
    case "snapshot":
      // Drawn and copied in one task: the drawing buffer still holds this frame (no
      // preserveDrawingBuffer needed). convertToBlob copies the bitmap at the call.
      stage.renderer.render(stage.scene, stage.camera);
      canvas.convertToBlob({ type: "image/webp", quality: 0.85 })
        .then((blob) => self.postMessage({ type: "snapshot", id: data.id, blob }),
              () => self.postMessage({ type: "snapshot", id: data.id, blob: null }));
      break;
    case "stats": self.postMessage({ type: "stats", id: data.id, stats: stage.stats() }); break;
    default: throw new Error(`pepper_worker: unknown message ${data.type}`);
  }
};
