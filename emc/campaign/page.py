"""The campaign's `index.html`: one self-contained page (inline CSS and vanilla JS, nothing
fetched) with the headline figures, the plots, and a table of every run that can be
filtered by family, reason, minimum time/bound and text, and sorted by any column.

The page is opened from disk (file://), where scripts cannot fetch files, so the data
rides on the table itself: each row carries data-run/-family/-reason/-ratio/-search, each
sortable cell a data-sort value. Every string from a record goes through html.escape.
Call it after `write_plots`: it shows the plots that exist when it is written.
"""
from __future__ import annotations

import html
from dataclasses import dataclass
from pathlib import Path
from typing import Callable
from urllib.parse import quote

from emc.campaign.plots import PLOTS_DIR
from emc.campaign.summary import (CM_PER_M, SUMMARY_FILE, format_figure, headline_rows, localization_errors,
                                  number, report_link, summarize, tick_p99_ms)

INDEX_FILE = "index.html"
PLOT_FILES = ("win_rate.png", "time_over_bound.png", "localization_worst.png")
THUMBNAIL_WIDTH_PX = 160


@dataclass(frozen=True)
class Column:
    """A sortable table column: its data-key, header text, whether it sorts as a number,
    the record's raw value (None when missing) that is sorted on, and how a number shows."""
    key: str
    header: str
    numeric: bool
    value: Callable[[dict], float | str | None]
    show: Callable[[float], str] = format_figure


def _loc_max_cm(record: dict) -> float | None:
    max_err = localization_errors(record)[1]
    return None if max_err is None else max_err * CM_PER_M


COLUMNS = (
    Column("run", "run", False, lambda r: r.get("run")),
    Column("family", "family", False, lambda r: r.get("family")),
    Column("won", "won", False, lambda r: "yes" if r.get("success") else "no"),
    Column("reason", "reason", False, lambda r: r.get("reason")),
    Column("ratio", "time/bound", True, lambda r: number(r.get("time_over_bound"))),
    Column("sim_time", "sim time (s)", True, lambda r: number(r.get("sim_time_s"))),
    Column("loc_max", "loc max (cm)", True, _loc_max_cm),
    Column("collisions", "collisions", True, lambda r: number(r.get("collisions")), lambda v: f"{v:.0f}"),
    Column("tick_p99", "tick p99 (ms)", True, tick_p99_ms),
)

STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { margin-top: 0; }
dl.headline { display: grid; grid-template-columns: max-content auto; gap: 0.2em 1.5em; }
dl.headline dt { font-weight: 600; }
dl.headline dd { margin: 0; }
.plots img { max-width: 32%; min-width: 300px; border: 1px solid #ccc; margin: 0.3em 0.3em 0 0; }
.filters { display: flex; flex-wrap: wrap; gap: 1em; align-items: center; margin: 1em 0;
           padding: 0.6em; background: #f3f3f3; border-radius: 4px; }
#shown { font-weight: 600; }
table#runs { border-collapse: collapse; width: 100%; font-size: 0.92em; }
#runs th, #runs td { border-bottom: 1px solid #ddd; padding: 0.3em 0.5em; text-align: left; vertical-align: top; }
#runs th { background: #e8e8e8; position: sticky; top: 0; }
#runs th[data-key] { cursor: pointer; user-select: none; }
#runs th[aria-sort="ascending"]::after { content: " \\25B2"; }
#runs th[aria-sort="descending"]::after { content: " \\25BC"; }
#runs td.run, #runs td.family { white-space: nowrap; }
#runs td.number { text-align: right; font-variant-numeric: tabular-nums; }
#runs tr.lost td.won { color: #b00; font-weight: 600; }
#runs td.message { max-width: 28em; }
#runs pre { white-space: pre-wrap; font-size: 0.85em; }
img.thumb { width: THUMBpx; height: auto; border: 1px solid #ccc; }
""".replace("THUMB", str(THUMBNAIL_WIDTH_PX))

# Filters hide rows; sorting reorders them. Blank values sort last in both directions,
# and ties keep the order the runs were given in (data-index), so every sort is stable.
SCRIPT = """
(function () {
  "use strict";
  const table = document.getElementById("runs");
  const body = table.tBodies[0];
  const rows = Array.from(body.rows);
  const family = document.getElementById("family");
  const reason = document.getElementById("reason");
  const minRatio = document.getElementById("min-ratio");
  const search = document.getElementById("search");
  const shown = document.getElementById("shown");

  function applyFilters() {
    const wantFamily = family.value, wantReason = reason.value;
    const least = parseFloat(minRatio.value);
    const text = search.value.trim().toLowerCase();
    let count = 0;
    for (const row of rows) {
      const ratio = row.dataset.ratio === "" ? NaN : parseFloat(row.dataset.ratio);
      const visible = (wantFamily === "" || row.dataset.family === wantFamily)
        && (wantReason === "" || row.dataset.reason === wantReason)
        && (isNaN(least) || ratio >= least)
        && (text === "" || row.dataset.search.includes(text));
      row.hidden = !visible;
      if (visible) count += 1;
    }
    shown.textContent = count + " of " + rows.length + " runs shown";
  }

  let sortKey = null, ascending = true;
  function sortBy(th) {
    ascending = th.dataset.key === sortKey ? !ascending : true;
    sortKey = th.dataset.key;
    const numeric = th.dataset.type === "number", column = th.cellIndex;
    const sorted = Array.from(body.rows).sort(function (a, b) {
      const x = a.cells[column].dataset.sort, y = b.cells[column].dataset.sort;
      let order = 0;
      if (x === "" || y === "") {
        order = (x === "") - (y === "");
      } else {
        order = numeric ? parseFloat(x) - parseFloat(y) : (x < y ? -1 : (x > y ? 1 : 0));
        if (!ascending) order = -order;
      }
      return order || (a.dataset.index - b.dataset.index);
    });
    for (const row of sorted) body.appendChild(row);
    for (const other of table.tHead.rows[0].cells) other.removeAttribute("aria-sort");
    th.setAttribute("aria-sort", ascending ? "ascending" : "descending");
  }

  for (const control of [family, reason]) control.addEventListener("change", applyFilters);
  for (const control of [minRatio, search]) control.addEventListener("input", applyFilters);
  for (const th of table.tHead.rows[0].cells) {
    if (th.dataset.key) th.addEventListener("click", function () { sortBy(th); });
  }
  applyFilters();
})();
"""


def _attr(value: object) -> str:
    return html.escape(str(value), quote=True)


def _href(path: str) -> str:
    """A relative file path as an href attribute value."""
    return _attr(quote(path, safe="/"))


def _sort_value(value: float | str | None) -> str:
    if value is None:
        return ""
    return repr(value) if isinstance(value, float) else str(value)


def _display(value: float | str | None, column: Column) -> str:
    if value is None:
        return "&ndash;"
    return html.escape(column.show(value) if column.numeric else str(value))


def _options(select_id: str, label: str, values: list[str]) -> str:
    options = ['<option value="">All</option>'] + [
        f'<option value="{_attr(value)}">{html.escape(value)}</option>' for value in values]
    return f'<label>{label} <select id="{select_id}">{"".join(options)}</select></label>'


def _row(index: int, record: dict) -> str:
    run = str(record.get("run"))
    message = str(record.get("message") or "")
    ratio = number(record.get("time_over_bound"))
    files = record.get("files") or {}
    cells = []
    for column in COLUMNS:
        value = column.value(record)
        css = f"{column.key} number" if column.numeric else column.key
        cells.append(f'<td class="{css}" data-sort="{_attr(_sort_value(value))}">'
                     f"{_display(value, column)}</td>")
    traceback = record.get("traceback")
    details = (f"<details><summary>traceback</summary><pre>{html.escape(str(traceback))}</pre></details>"
               if traceback else "")
    cells.append(f'<td class="message">{html.escape(message)}{details}</td>')
    if files.get("png"):
        cells.append(f'<td class="picture"><a href="{_href(files["png"])}" target="_blank" rel="noopener">'
                     f'<img class="thumb" src="{_href(files["png"])}" loading="lazy" '
                     f'width="{THUMBNAIL_WIDTH_PX}" alt="end of {_attr(run)}"></a></td>')
    else:
        cells.append('<td class="picture">&ndash;</td>')
    links = [f'<a class="report" href="{_href(report_link(record))}">report</a>']
    if files.get("video"):
        links.append(f'<a class="video" href="{_href(files["video"])}">video</a>')
    cells.append(f'<td class="links">{" ".join(links)}</td>')
    outcome = "won" if record.get("success") else "lost"
    return (f'<tr class="run {outcome}" data-index="{index}" data-run="{_attr(run)}" '
            f'data-family="{_attr(record.get("family"))}" data-reason="{_attr(record.get("reason"))}" '
            f'data-ratio="{_attr(_sort_value(ratio))}" data-search="{_attr((run + " " + message).lower())}">'
            + "".join(cells) + "</tr>")


def render_index(records: list[dict], plot_files: list[str]) -> str:
    """The page's HTML for `records` (in the order given), showing the plots named in
    `plot_files` (paths relative to the campaign folder)."""
    headline = "".join(f"<dt>{html.escape(name)}</dt><dd>{html.escape(value)}</dd>"
                       for name, value in headline_rows(summarize(records)))
    plots = "".join(f'<a href="{_href(path)}"><img src="{_href(path)}" alt="{_attr(path)}"></a>'
                    for path in plot_files)
    families = sorted({str(r.get("family")) for r in records})
    reasons = sorted({str(r.get("reason")) for r in records})
    headers = [f'<th data-key="{c.key}" data-type="{"number" if c.numeric else "text"}">{html.escape(c.header)}</th>'
               for c in COLUMNS] + ["<th>message</th>", "<th>picture</th>", "<th>files</th>"]
    rows = "\n".join(_row(index, record) for index, record in enumerate(records))
    total = len(records)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>Campaign report: {total} runs</title>
<style>{STYLE}</style>
</head>
<body>
<header>
<h1>Campaign report</h1>
<dl class="headline">{headline}</dl>
<p>Figures in full: <a href="{SUMMARY_FILE}">{SUMMARY_FILE}</a>.</p>
</header>
<section class="plots">{plots}</section>
<div class="filters">
{_options("family", "family", families)}
{_options("reason", "reason", reasons)}
<label>time/bound at least <input id="min-ratio" type="number" step="0.1" min="0"></label>
<label>search <input id="search" type="search" placeholder="run id or message"></label>
<span id="shown">{total} of {total} runs shown</span>
</div>
<table id="runs">
<thead><tr>{"".join(headers)}</tr></thead>
<tbody>
{rows}
</tbody>
</table>
<script>{SCRIPT}</script>
</body>
</html>
"""


def write_index(records: list[dict], out_dir: Path) -> Path:
    """Write `out_dir/index.html` for `records`; returns its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    plot_files = [f"{PLOTS_DIR}/{name}" for name in PLOT_FILES if (out_dir / PLOTS_DIR / name).is_file()]
    path = out_dir / INDEX_FILE
    path.write_text(render_index(records, plot_files), encoding="utf-8")
    return path
