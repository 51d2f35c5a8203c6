// Reports the participant's tab being hidden or shown to the server (study.participant.beacon), so that a
// play watched with the tab hidden is flagged for the experimenter. Loaded once per visit from the
// head of every participant page (templates/study/visibility_beacon_include.html); where to report
// and the CSRF token are read from the page shown when the tab changes (the head's metas, which a
// page swap replaces), so one listener serves every page of the visit.
(function () {
  "use strict";
  if (window.studyVisibilityBeacon) return;  // an error page swapped in runs the head's scripts again
  const meta = (name) => {
    const el = document.querySelector(`meta[name="${name}"]`);
    return el ? el.content : "";
  };
  function report(state) {
    const url = meta("visibility-beacon-url");
    if (!url) return;  // a page without a participant (an error page)
    const body = new FormData();
    body.append("state", state);
    body.append("csrfmiddlewaretoken", meta("visibility-beacon-csrf"));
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
