"""The campaign's figures: `summarize` reduces the run records to a plain dict, and
`write_summary` renders that dict as `summary.md`.

A run record is the contract's run report plus the campaign keys (`run`, `family`,
`bound_s`, `time_over_bound`, `rtf`, `randomized`, `files`, `localization_trace`). Any
figure may be missing or null on a run that crashed early, so every number is read
through `number`, which turns null, absent, non-finite and non-numeric values into None;
a figure over no runs is None and prints as "n/a". Nothing here reads the clock, so the
same records always give the same file. The page (`page.py`) shows the same headline
rows, from `headline_rows`.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

SUMMARY_FILE = "summary.md"
SIGNIFICANT_DIGITS = 3
PERCENTILE = 90  # the "90th percentile" of time/bound over won runs
MESSAGE_PREVIEW_CHARS = 100  # a lost run's message is cut to this many characters
CM_PER_M = 100.0
NOT_AVAILABLE = "n/a"


def number(value: Any) -> float | None:
    """`value` as a finite float, or None when it is null, absent, a bool or not finite
    (an unreachable world's bound is inf: its ratio means nothing)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def format_figure(value: float | None, significant: int = SIGNIFICANT_DIGITS) -> str:
    """`value` to `significant` significant digits, in plain notation (1.85, 0.0400, 1230);
    None prints as "n/a"."""
    if value is None:
        return NOT_AVAILABLE
    if value == 0:
        return "0"
    decimals = significant - 1 - math.floor(math.log10(abs(value)))
    if decimals <= 0:
        return f"{round(value, decimals):.0f}"
    return f"{value:.{decimals}f}"


def tick_p99_ms(record: dict) -> float | None:
    """The run's 99th percentile tick time in ms; None when the run never ticked."""
    return number((record.get("tick_ms") or {}).get("p99"))


def localization_errors(record: dict) -> tuple[float | None, float | None]:
    """(mean, max) position error in metres of a hospital run; (None, None) for an escape
    run or a robot that never fitted on the map."""
    if record.get("challenge") != "hospital":
        return None, None
    localization = record.get("localization") or {}
    return number(localization.get("mean_pos_err_m")), number(localization.get("max_pos_err_m"))


def report_link(record: dict) -> str:
    """The run's report path relative to the campaign folder."""
    return (record.get("files") or {}).get("report") or f"runs/{record.get('run')}.json"


def _extreme(pairs: list[tuple[float, str]], largest: bool) -> tuple[float | None, str | None]:
    """The largest (or smallest) value of (value, run) pairs and its run; ties go to the
    first run in the order given."""
    if not pairs:
        return None, None
    value, run = (max if largest else min)(pairs, key=lambda pair: pair[0])
    return value, run


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _percent(part: int, whole: int) -> float | None:
    return 100.0 * part / whole if whole else None


def _won_ratios(records: list[dict]) -> list[tuple[float, str]]:
    pairs = [(number(r.get("time_over_bound")), r.get("run")) for r in records if r.get("success")]
    return [(value, run) for value, run in pairs if value is not None]


def summarize(records: list[dict]) -> dict:
    """The campaign's figures as a JSON-ready dict (runs in the order given):

    runs, wins, win_pct; losses_by_reason {reason: count}, most frequent first;
    collisions_total, runs_with_collisions; time_over_bound over won runs {n, median, p90,
    worst, worst_run}; localization over hospital runs {n, median_mean_pos_err_m,
    max_pos_err_m, max_run}; tick_p99_ms over runs that ticked {n, median, worst,
    worst_run}; rtf {n, median, min, min_run}; families [{family, runs, wins, win_pct,
    median_time_over_bound}] sorted by name; lost [{run, family, reason, message, report}].
    """
    total = len(records)
    wins = sum(1 for r in records if r.get("success"))
    lost = [r for r in records if not r.get("success")]
    reason_counts: dict[str, int] = {}
    for record in lost:
        reason = str(record.get("reason") or "unknown")
        reason_counts[reason] = reason_counts.get(reason, 0) + 1
    collisions = [int(number(r.get("collisions")) or 0) for r in records]

    ratios = _won_ratios(records)
    ratio_values = [value for value, _ in ratios]
    worst_ratio, worst_ratio_run = _extreme(ratios, largest=True)

    means, maxima = [], []
    for record in records:
        mean_err, max_err = localization_errors(record)
        if mean_err is not None:
            means.append(mean_err)
        if max_err is not None:
            maxima.append((max_err, record.get("run")))
    max_err, max_err_run = _extreme(maxima, largest=True)

    ticks = [(tick_p99_ms(r), r.get("run")) for r in records]
    ticks = [(value, run) for value, run in ticks if value is not None]
    worst_tick, worst_tick_run = _extreme(ticks, largest=True)

    rtfs = [(number(r.get("rtf")), r.get("run")) for r in records]
    rtfs = [(value, run) for value, run in rtfs if value is not None]
    min_rtf, min_rtf_run = _extreme(rtfs, largest=False)

    families = []
    for family in sorted({str(r.get("family")) for r in records}):
        members = [r for r in records if str(r.get("family")) == family]
        family_wins = sum(1 for r in members if r.get("success"))
        families.append({
            "family": family, "runs": len(members), "wins": family_wins,
            "win_pct": _percent(family_wins, len(members)),
            "median_time_over_bound": _median([value for value, _ in _won_ratios(members)]),
        })

    return {
        "runs": total,
        "wins": wins,
        "win_pct": _percent(wins, total),
        "losses_by_reason": dict(sorted(reason_counts.items(), key=lambda item: (-item[1], item[0]))),
        "collisions_total": sum(collisions),
        "runs_with_collisions": sum(1 for count in collisions if count > 0),
        "time_over_bound": {
            "n": len(ratio_values), "median": _median(ratio_values),
            "p90": float(np.percentile(ratio_values, PERCENTILE)) if ratio_values else None,
            "worst": worst_ratio, "worst_run": worst_ratio_run,
        },
        "localization": {
            "n": len(means), "median_mean_pos_err_m": _median(means),
            "max_pos_err_m": max_err, "max_run": max_err_run,
        },
        "tick_p99_ms": {
            "n": len(ticks), "median": _median([value for value, _ in ticks]),
            "worst": worst_tick, "worst_run": worst_tick_run,
        },
        "rtf": {
            "n": len(rtfs), "median": _median([value for value, _ in rtfs]),
            "min": min_rtf, "min_run": min_rtf_run,
        },
        "families": families,
        "lost": [{
            "run": r.get("run"), "family": r.get("family"), "reason": r.get("reason"),
            "message": str(r.get("message") or ""), "report": report_link(r),
        } for r in lost],
    }


def _with_run(value: str, run: str | None) -> str:
    return f"{value} ({run})" if run else value


def _cm(metres: float | None) -> float | None:
    return None if metres is None else metres * CM_PER_M


def headline_rows(summary: dict) -> list[tuple[str, str]]:
    """(figure, value) pairs in plain text: the headline of summary.md and of the page."""
    ratio, loc, tick, rtf = (summary[key] for key in ("time_over_bound", "localization", "tick_p99_ms", "rtf"))
    win_pct = summary["win_pct"]
    return [
        ("runs", str(summary["runs"])),
        ("won", f"{summary['wins']} ({format_figure(win_pct)}%)" if win_pct is not None else "0"),
        ("collisions", f"{summary['collisions_total']} in {summary['runs_with_collisions']} runs"),
        (f"time/bound, {ratio['n']} won runs",
         f"median {format_figure(ratio['median'])}, {PERCENTILE}th percentile {format_figure(ratio['p90'])}, "
         + _with_run(f"worst {format_figure(ratio['worst'])}", ratio["worst_run"])),
        (f"localisation error, {loc['n']} hospital runs",
         f"median of run means {format_figure(_cm(loc['median_mean_pos_err_m']))} cm, "
         + _with_run(f"max {format_figure(_cm(loc['max_pos_err_m']))} cm", loc["max_run"])),
        (f"tick time p99, {tick['n']} runs",
         f"median {format_figure(tick['median'])} ms, "
         + _with_run(f"worst {format_figure(tick['worst'])} ms", tick["worst_run"])),
        (f"real-time factor, {rtf['n']} runs",
         f"median {format_figure(rtf['median'])}, " + _with_run(f"min {format_figure(rtf['min'])}", rtf["min_run"])),
    ]


def _cell(text: str) -> str:
    """`text` made safe inside a markdown table cell: one line, pipes escaped, and angle
    brackets escaped so a message cannot become HTML in a markdown viewer."""
    text = " ".join(str(text).split())
    for special in "|<>":
        text = text.replace(special, "\\" + special)
    return text


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(_cell(value) for value in row) + " |" for row in rows]
    return lines


def render_summary(summary: dict, command: str | None = None) -> str:
    """The markdown text of summary.md from `summarize`'s dict."""
    lines = ["# Campaign summary", ""]
    if command:
        lines += ["Command:", "", "```", command, "```", ""]
    lines += _table(["figure", "value"], [list(row) for row in headline_rows(summary)]) + [""]
    lines += ["Time/bound is a run's simulated time over its physical bound (the shortest path "
              "at 0.71 m/s): 1 is the best any robot could do.", ""]

    lines += ["## Losses by reason", ""]
    if summary["losses_by_reason"]:
        lines += _table(["reason", "runs"], [[reason, str(count)] for reason, count in
                                             summary["losses_by_reason"].items()]) + [""]
    else:
        lines += ["No run was lost.", ""]

    lines += ["## By family", ""]
    if summary["families"]:
        lines += _table(["family", "runs", "won", "median time/bound"], [[
            f["family"], str(f["runs"]), f"{f['wins']} ({format_figure(f['win_pct'])}%)",
            format_figure(f["median_time_over_bound"]),
        ] for f in summary["families"]]) + [""]
    else:
        lines += ["No runs.", ""]

    lines += ["## Lost runs", ""]
    if summary["lost"]:
        lines += _table(["run", "family", "reason", "message", "report"], [[
            str(lost["run"]), str(lost["family"]), str(lost["reason"]),
            lost["message"][:MESSAGE_PREVIEW_CHARS], f"[report]({lost['report']})",
        ] for lost in summary["lost"]]) + [""]
    else:
        lines += ["None.", ""]
    return "\n".join(lines)


def write_summary(records: list[dict], out_dir: Path, command: str | None = None) -> Path:
    """Write `out_dir/summary.md` for `records` (and the command that ran the campaign,
    when given); returns its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / SUMMARY_FILE
    path.write_text(render_summary(summarize(records), command), encoding="utf-8")
    return path
