// The experimenter's live dashboard (templates/study/experimenter/study_detail.html): renders the
// data embedded in the page, polls dashboard.json every 3 s, reloads the summary plots every 15 s.
// In words the participant's pages use: "in progress", "Part B · trial 4 of 18 · sliders".
(function () {
  "use strict";
  const POLL_MS = 3000, PLOTS_MS = 15000;

  function text(tag, value, cls) {
    const el = document.createElement(tag);
    el.textContent = value === null || value === undefined ? "" : String(value);
    if (cls) el.className = cls;
    return el;
  }
  // Active time, in minutes as the server rounded it (the participant page and the export show the same).
  function minutes(m) { return m === null ? "" : m.toFixed(1) + " min"; }
  function ago(s) {
    if (s === null) return "";
    if (s < 120) return s.toFixed(0) + " s ago";
    return s < 7200 ? (s / 60).toFixed(0) + " min ago" : (s / 3600).toFixed(1) + " h ago";
  }

  function where(pos) {
    // A finished participant is "finished", not "step 57 of 57"; steps count from 1.
    return pos.step && pos.kind !== "finished" ? `${pos.label} (step ${pos.step} of ${pos.steps})` : pos.label;
  }

  function render(data, detailUrl) {
    const r = data.robot;
    const robot = document.getElementById("robot-state");
    robot.textContent = "";
    robot.append(text("span", r.ok ? "connected" : "not answering", r.ok ? "ok" : "bad"),
                 text("span", " · " + r.detail + (r.checked_age_s !== null ? " · checked " + r.checked_age_s + " s ago" : "")
                      + (r.busy ? " · playing " + r.busy : "")));
    if (r.last_failure) robot.append(text("div", "Last failure: " + r.last_failure.at + " " + r.last_failure.participant + " " + r.last_failure.reason, "bad"));
    const c = data.counts, labels = data.status_labels;
    document.getElementById("counts").textContent =
      `${c.new} ${labels.new} · ${c.started} ${labels.started} · ${c.completed} ${labels.completed} · ${c.excluded} excluded · ${c.flagged} flagged`
      + (data.online ? ` · ${data.online.attention_failed} failed an attention check · ${data.online.abandoned} abandoned` : "")
      + (c.previews || c.bots ? ` · and, not counted: ${c.previews} preview(s), ${c.bots} bot(s)` : "");
    const body = document.getElementById("participants");
    body.textContent = "";
    for (const p of data.participants) {
      const tr = document.createElement("tr");
      const link = document.createElement("a");
      link.href = detailUrl.replace("CODE", p.participant);
      link.textContent = p.participant;
      const who = document.createElement("td");
      who.append(link);
      // Previews and bots are test traffic: marked, left out of the counts, the plots and the export.
      if (p.kind !== "participant") { tr.className = "test-participant"; who.append(text("span", p.kind, "kind-" + p.kind)); }
      if (p.excluded) who.append(text("div", "excluded: " + p.exclusion_reason, "excluded"));
      const flags = document.createElement("td");
      for (const f of p.flags) flags.append(text("span", `${f.label} (${f.count})`, "flag"));
      tr.append(who, text("td", p.status_label), text("td", where(p.position)),
                text("td", p.plays, "num"), text("td", minutes(p.active_minutes), "num"),
                text("td", ago(p.heartbeat_age_s), p.away ? "bad" : ""), flags);
      body.append(tr);
    }
    document.getElementById("updated").textContent = "Last update " + data.now;
  }

  function start() {
    const config = document.getElementById("dashboard");
    if (!config) return;
    const jsonUrl = config.dataset.jsonUrl, detailUrl = config.dataset.detailUrl;
    render(JSON.parse(document.getElementById("dashboard-data").textContent), detailUrl);
    async function poll() {
      try {
        const response = await fetch(jsonUrl, {credentials: "same-origin"});
        if (response.ok) render(await response.json(), detailUrl);
      } catch (e) { document.getElementById("updated").textContent = "Update failed: " + e; }
    }
    setInterval(poll, POLL_MS);
    setInterval(function () {
      for (const img of document.querySelectorAll("img[data-plot]")) {
        const url = new URL(img.src, location.href);
        url.searchParams.set("t", Date.now());
        img.src = url.toString();
      }
    }, PLOTS_MS);
    const form = document.getElementById("test-play");
    if (form) form.addEventListener("submit", async function (event) {
      event.preventDefault();
      const out = document.getElementById("test-play-result");
      out.textContent = "playing…";
      const response = await fetch(form.action, {method: "POST", body: new FormData(form), credentials: "same-origin"});
      const result = await response.json();
      out.textContent = result.ok ? `played in ${result.duration_s} s` : `failed: ${result.reason}`;
      poll();
    });
    document.body.dataset.dashboardReady = "1";
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
