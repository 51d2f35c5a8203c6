// The wording page's previews: as the experimenter types an override, the line under it shows
// what participants will read, with the protocol's placeholders ({n}, {part}, ...) filled in by
// the example values of study/wording/groups.py; an empty field previews the default.
"use strict";
(function () {
  function start() {
    const examples = JSON.parse(document.getElementById("wording-examples").textContent);
    const fill = (text) => text.replace(/\{(\w+)\}/g, (whole, name) => (name in examples ? examples[name] : whole))
                                .replace(/\{\{/g, "{").replace(/\}\}/g, "}");
    for (const preview of document.querySelectorAll("[data-preview-for]")) {
      const field = document.getElementById(preview.dataset.previewFor);
      const out = preview.querySelector("span");
      if (!field || field.disabled) continue;
      field.addEventListener("input", () => {
        out.textContent = fill(field.value.trim() || field.placeholder);
        field.closest("tr").classList.toggle("overridden", field.value.trim() !== "");
      });
    }
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
