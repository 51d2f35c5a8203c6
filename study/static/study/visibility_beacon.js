// Reports the participant's tab being hidden or shown to the server (study.participant.beacon), so that a
// play watched with the tab hidden is flagged for the experimenter. Included by
// templates/study/visibility_beacon_include.html: <script data-url=... data-csrf=...>.
(function () {
  "use strict";
  const script = document.currentScript;
  const url = script.dataset.url;
  const csrf = script.dataset.csrf;
  function report(state) {
    const body = new FormData();
    body.append("state", state);
    body.append("csrfmiddlewaretoken", csrf);
    // sendBeacon survives the page being hidden or unloaded; fetch is the fallback.
    if (!(navigator.sendBeacon && navigator.sendBeacon(url, body))) {
      fetch(url, {method: "POST", body: body, credentials: "same-origin", keepalive: true});
    }
  }
  document.addEventListener("visibilitychange", function () {
    report(document.visibilityState === "hidden" ? "hidden" : "visible");
  });
  window.studyVisibilityBeacon = {report: report};
})();
