// Times in the experimenter's own format and time zone: every <time datetime="ISO 8601"> shows
// its moment as the browser's locale writes it (the server's text stays as the fallback).
// window.localTime(iso) does the same for times a script writes (the dashboard's).
"use strict";
(function () {
  const format = new Intl.DateTimeFormat(undefined, {dateStyle: "medium", timeStyle: "medium"});
  function localTime(iso) {
    const moment = new Date(iso);
    return Number.isNaN(moment.getTime()) ? String(iso) : format.format(moment);
  }
  window.localTime = localTime;
  function start() {
    for (const el of document.querySelectorAll("time[datetime]")) {
      el.title = el.getAttribute("datetime");
      el.textContent = localTime(el.getAttribute("datetime"));
    }
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
