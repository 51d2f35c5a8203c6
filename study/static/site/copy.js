// Copy buttons: <button data-copy-target="ID"> copies the value (or text) of the element ID to the
// clipboard and says so on the button for a moment. A static file: the pages' CSP allows no
// inline script.
"use strict";
document.addEventListener("click", async (event) => {
  const button = event.target.closest("button[data-copy-target]");
  if (!button) return;
  const source = document.getElementById(button.dataset.copyTarget);
  const text = source.value !== undefined ? source.value : source.textContent;
  try {
    await navigator.clipboard.writeText(text);
  } catch (err) {  // no clipboard API (plain http on another host): select it for Ctrl+C
    source.select?.();
    document.execCommand("copy");
  }
  const label = button.textContent;
  button.textContent = button.dataset.copiedText || "Copied";
  setTimeout(() => { button.textContent = label; }, 1500);
});
