// The device check before consent (the open link's first page): can this browser show the robot?
// It tests WebGL 2, a module worker and the window's size, writes the results into the page's
// form and posts it; the server decides (study.recruitment.device_problems) and shows a page
// naming what failed. Every word the participant reads is in the templates, none here.
(function () {
  "use strict";
  const form = document.getElementById("device-check");
  if (!form) return;
  const WORKER_TIMEOUT_MS = 5000;

  function hasWebgl2() {
    try {
      const canvas = document.createElement("canvas");
      return !!(window.WebGL2RenderingContext && canvas.getContext("webgl2"));
    } catch (e) {
      return false;
    }
  }

  function hasModuleWorker() {
    return new Promise(function (resolve) {
      let worker;
      const done = function (ok) {
        if (worker) worker.terminate();
        resolve(ok);
      };
      const timer = setTimeout(function () { done(false); }, WORKER_TIMEOUT_MS);
      try {
        worker = new Worker(form.dataset.workerUrl, { type: "module" });
      } catch (e) {
        clearTimeout(timer);
        done(false);
        return;
      }
      worker.onmessage = function (event) { clearTimeout(timer); done(event.data === "module-worker-ok"); };
      worker.onerror = function () { clearTimeout(timer); done(false); };
    });
  }

  async function check() {
    const moduleWorker = await hasModuleWorker();
    form.elements.webgl2.value = hasWebgl2() ? "true" : "false";
    form.elements.module_worker.value = moduleWorker ? "true" : "false";
    form.elements.width.value = String(window.innerWidth);
    form.elements.height.value = String(window.innerHeight);
    form.elements.checked.value = "1";
    form.submit();
  }

  check();
})();
