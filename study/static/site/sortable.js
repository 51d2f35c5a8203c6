// Sortable tables: a click on a header of a <table data-sortable> sorts its rows by that column,
// a second click reverses; aria-sort says which. A cell's data-sort value (a number) sorts where
// its text would not ("3.5 min", "2 h ago"), else the text does, numbers first. Rows that a
// script re-renders (the dashboard every 3 s) are sorted again the same way.
"use strict";
(function () {
  function key(cell) {
    const raw = cell ? (cell.dataset.sort ?? cell.textContent.trim()) : "";
    const n = Number(raw);
    return raw !== "" && Number.isFinite(n) ? [0, n] : [1, raw.toLowerCase()];
  }
  function compare(a, b) {
    if (a[0] !== b[0]) return a[0] - b[0];
    return a[1] < b[1] ? -1 : a[1] > b[1] ? 1 : 0;
  }
  function apply(table) {
    const column = table.sortColumn;
    if (column === undefined) return;
    const body = table.tBodies[0];
    const rows = Array.from(body.rows);
    const sign = table.sortDescending ? -1 : 1;
    rows.sort((r1, r2) => sign * compare(key(r1.cells[column]), key(r2.cells[column])));
    for (const row of rows) body.append(row);
    // Our own moves are mutations too: drop them, or the observer below would sort for ever.
    if (table.rowObserver) table.rowObserver.takeRecords();
  }
  function setUp(table) {
    const headers = Array.from(table.tHead.rows[0].cells);
    headers.forEach((th, column) => {
      th.classList.add("sortable");
      th.tabIndex = 0;
      th.setAttribute("aria-sort", "none");
      const choose = () => {
        table.sortDescending = table.sortColumn === column ? !table.sortDescending : false;
        table.sortColumn = column;
        for (const other of headers) other.setAttribute("aria-sort", "none");
        th.setAttribute("aria-sort", table.sortDescending ? "descending" : "ascending");
        apply(table);
      };
      th.addEventListener("click", choose);
      th.addEventListener("keydown", (e) => { if (e.key === "Enter" || e.key === " ") { e.preventDefault(); choose(); } });
    });
    table.rowObserver = new MutationObserver(() => apply(table));
    table.rowObserver.observe(table.tBodies[0], {childList: true});
  }
  function start() { document.querySelectorAll("table[data-sortable]").forEach(setUp); }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
