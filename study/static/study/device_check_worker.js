// Loaded as a module worker by device_check.js: it answers only if the browser runs module
// workers (the import statement below is a syntax error in a classic worker).
import {} from "./device_check_worker_dep.js";
self.postMessage("module-worker-ok");
