// An empty module: device_check_worker.js imports it to prove that a module worker can import.
export {};
