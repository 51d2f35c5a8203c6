// The device check before consent: can this browser show the robot? It tests WebGL 2, a module
// worker and the window's size.
// - The open link's first page (form#device-check): it writes the results into the form and
//   posts it; the server decides (study.online.recruitment.device_problems) and shows a page naming
//   what failed, and enrols only a browser that passed.
// - A participant link's welcome page (#device-notice): it shows the template's notice for each
//   check that failed and disables Start.
// Every word the participant reads is in the templates, none here.
(function () {
  "use strict";
  const form = document.getElementById("device-check");
  const notice = document.getElementById("device-notice");
  const holder = form || notice;
  if (!holder) return;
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
        worker = new Worker(holder.dataset.workerUrl, { type: "module" });
      } catch (e) {
        clearTimeout(timer);
        done(false);
        return;
      }
      worker.onmessage = function (event) { clearTimeout(timer); done(event.data === "module-worker-ok"); };
      worker.onerror = function () { clearTimeout(timer); done(false); };
    });
  }

  async function warn() {
    const failed = [];
    if (!hasWebgl2()) failed.push("webgl2");
    if (!(await hasModuleWorker())) failed.push("module_worker");
    if (window.innerWidth < Number(holder.dataset.minWidth) || window.innerHeight < Number(holder.dataset.minHeight)) {
      failed.push("window");
    }
    if (!failed.length) return;
    for (const item of notice.querySelectorAll("[data-problem]")) {
      item.hidden = !failed.includes(item.dataset.problem);
    }
    notice.hidden = false;
    const start = document.getElementById("start-button");
    if (start) start.disabled = true;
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

  if (form) check(); else warn();
})();
