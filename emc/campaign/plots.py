"""The campaign's pictures, written into `plots/` with matplotlib: the win rate per family,
the spread of time over the physical bound on won runs, and the localisation error over
time of the hospital run whose position estimate strayed furthest from the truth.

matplotlib is an optional extra (`pip install .[plots]`), so it is imported only when
plots are asked for, with the file-only "Agg" backend: campaigns run headless. A plot
with nothing to show (no runs, no won run with a bound, no hospital trace) is not written.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from emc.campaign.summary import CM_PER_M, localization_errors, number

PLOTS_DIR = "plots"
FIGURE_SIZE_IN = (10.0, 6.0)
DPI = 100  # with FIGURE_SIZE_IN: 1000 x 600 px
FONT_SIZE = 13
HISTOGRAM_BINS = 20
PERCENT_AXIS_TOP = 110.0  # headroom above 100 % for the "n=" labels
PHYSICAL_BOUND_RATIO = 1.0
BAR_COLOUR = "tab:blue"
MEDIAN_COLOUR = "tab:orange"
BOUND_COLOUR = "tab:red"
HISTOGRAM_HEADROOM = 1.3  # y axis top over the tallest bar: room for the legend above the bars
HISTOGRAM_LEFT_MARGIN = 0.95  # the x axis starts at this fraction of min(bound, best run)


def _pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend, or a RuntimeError saying how to get it."""
    try:
        import matplotlib
    except ImportError as error:
        raise RuntimeError("campaign plots need matplotlib: pip install .[plots]") from error
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt: Any, fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _win_rate(plt: Any, records: list[dict], path: Path) -> Path:
    families = sorted({str(r.get("family")) for r in records})
    runs = [sum(1 for r in records if str(r.get("family")) == f) for f in families]
    wins = [sum(1 for r in records if str(r.get("family")) == f and r.get("success")) for f in families]
    percents = [100.0 * won / total for won, total in zip(wins, runs)]
    fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
    bars = ax.bar(families, percents, color=BAR_COLOUR)
    for bar, won, total in zip(bars, wins, runs):
        ax.annotate(f"n={total} ({won} won)", (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                    ha="center", va="bottom", xytext=(0, 3), textcoords="offset points")
    ax.set_ylim(0, PERCENT_AXIS_TOP)
    ax.set_xlabel("world family")
    ax.set_ylabel("runs won (%)")
    ax.set_title(f"Win rate per family, {sum(runs)} runs")
    return _save(plt, fig, path)


def _time_over_bound(plt: Any, ratios: list[float], path: Path) -> Path:
    median = float(np.median(ratios))
    fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
    counts, _, _ = ax.hist(ratios, bins=HISTOGRAM_BINS, color=BAR_COLOUR)
    ax.axvline(median, color=MEDIAN_COLOUR, linestyle="--", linewidth=2, label=f"median {median:.3g}")
    ax.axvline(PHYSICAL_BOUND_RATIO, color=BOUND_COLOUR, linewidth=2, label="physical bound")
    ax.set_xlim(left=min(PHYSICAL_BOUND_RATIO, min(ratios)) * HISTOGRAM_LEFT_MARGIN)
    ax.set_xlabel("sim time / physical bound (ratio; 1 = shortest path at 0.71 m/s)")
    ax.set_ylabel("won runs (count)")
    ax.set_title(f"Time over the physical bound, {len(ratios)} won runs")
    ax.set_ylim(0, max(counts) * HISTOGRAM_HEADROOM)
    ax.yaxis.set_major_locator(plt.MaxNLocator(integer=True))  # counts of runs
    ax.legend(loc="upper right")
    return _save(plt, fig, path)


def _trace(record: dict) -> tuple[np.ndarray, np.ndarray]:
    """(times s, errors m) of a run's localisation trace; a null error becomes NaN, which
    leaves a gap in the line."""
    pairs = [(number(p[0]), number(p[1])) for p in record.get("localization_trace") or [] if len(p) >= 2]
    pairs = [(t, np.nan if err is None else err) for t, err in pairs if t is not None]
    times = np.array([t for t, _ in pairs], dtype=float)
    errors = np.array([err for _, err in pairs], dtype=float)
    return times, errors


def worst_localized(records: list[dict]) -> tuple[dict, float] | None:
    """The hospital run with a trace whose max position error (from its localisation
    figures, else its trace) is largest, with that error; the first such run wins ties."""
    worst: tuple[dict, float] | None = None
    for record in records:
        times, errors = _trace(record)
        if record.get("challenge") != "hospital" or not np.isfinite(errors).any():
            continue
        max_err = localization_errors(record)[1]
        if max_err is None:
            max_err = float(np.nanmax(errors))
        if worst is None or max_err > worst[1]:
            worst = (record, max_err)
    return worst


def _localization_worst(plt: Any, record: dict, max_err: float, path: Path) -> Path:
    times, errors = _trace(record)
    fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
    ax.plot(times, errors * CM_PER_M, color=BAR_COLOUR, linewidth=2, marker=".")
    ax.set_ylim(bottom=0)
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("position error (cm)")
    ax.set_title(f"Localisation error over time, worst run {record.get('run')} "
                 f"(max {max_err * CM_PER_M:.3g} cm)")
    ax.grid(True, alpha=0.3)
    return _save(plt, fig, path)


def write_plots(records: list[dict], out_dir: Path) -> list[Path]:
    """Write `out_dir/plots/{win_rate,time_over_bound,localization_worst}.png` (each only
    when it has data) and return the paths written, in that order. Raises RuntimeError
    when matplotlib is not installed."""
    plt = _pyplot()
    plots_dir = Path(out_dir) / PLOTS_DIR
    plots_dir.mkdir(parents=True, exist_ok=True)
    written = []
    ratios = [number(r.get("time_over_bound")) for r in records if r.get("success")]
    ratios = [value for value in ratios if value is not None]
    worst = worst_localized(records)
    # A context, not rcParams: the caller's own matplotlib settings stay as they were.
    with plt.rc_context({"font.size": FONT_SIZE}):
        if records:
            written.append(_win_rate(plt, records, plots_dir / "win_rate.png"))
        if ratios:
            written.append(_time_over_bound(plt, ratios, plots_dir / "time_over_bound.png"))
        if worst is not None:
            written.append(_localization_worst(plt, *worst, plots_dir / "localization_worst.png"))
    return written
