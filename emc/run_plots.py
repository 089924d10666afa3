"""The plots of one run (`--plots`), from its RunLog (emc/run_log.py), with matplotlib (an
optional extra: `pip install -e ".[plots]"`):

- `localization_error.png`: the position error of the map-frame estimate over time (hospital);
- `speed.png`: the true speed along x and y and the turn rate, against the base's caps;
- `clearance.png`: the distance from the footprint to the nearest wall, cabinet, door, box or
  person over time.

Each marks the run's events: the first fit, doors seen shut, give-way, cabinet visits, the end.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from emc.run_log import RunLog

FIGURE_SIZE = (10.0, 4.0)      # inches, at DPI: 1000 x 400 px
DPI = 100
EVENT_STYLE = {"fit": ("tab:green", "fit"), "door shut": ("tab:red", "door shut"),
               "give way": ("tab:orange", "give way"), "cabinet": ("tab:blue", "cabinet"),
               "end": ("black", "end")}


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise RuntimeError('--plots needs matplotlib: pip install -e ".[plots]"') from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _mark_events(ax, log: RunLog) -> None:
    """A vertical line per event, one legend entry per kind."""
    labelled: set[str] = set()
    for event in log.events:
        colour, name = EVENT_STYLE.get(event.kind, ("grey", event.kind))
        ax.axvline(event.time, color=colour, linestyle=":", linewidth=1.2,
                   label=name if name not in labelled else None)
        labelled.add(name)


def write_run_plots(log: RunLog, out_dir: Path, challenge: str) -> list[Path]:
    """The run's plots into out_dir (against the base's caps the log holds). Returns the files."""
    caps = log.caps
    plt = _pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    t = np.asarray(log.time)

    def save(fig, ax, name: str, title: str, ylabel: str) -> None:
        _mark_events(ax, log)
        ax.set_title(title)
        ax.set_xlabel("simulated time (s)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=2)
        fig.tight_layout()
        path = out_dir / name
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
        written.append(path)

    if challenge == "hospital":
        fig, ax = plt.subplots(figsize=FIGURE_SIZE)
        if log.loc_time:
            ax.plot(log.loc_time, np.asarray(log.loc_error) * 100.0, color="tab:purple", label="position error")
        else:
            ax.text(0.5, 0.5, "never fitted on the map", transform=ax.transAxes, ha="center")
        save(fig, ax, "localization_error.png", "Localisation error (estimate against the truth)", "error (cm)")

    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    v = np.asarray(log.true_speed).reshape(-1, 3)
    if len(v):
        ax.plot(t, v[:, 0], label="vx (true)", color="tab:blue")
        ax.plot(t, v[:, 1], label="vy (true)", color="tab:cyan")
        ax.plot(t, np.hypot(v[:, 0], v[:, 1]), label="speed (true)", color="tab:gray", linewidth=0.8)
        ax.plot(t, v[:, 2], label="turn rate (rad/s)", color="tab:olive", linewidth=0.8)
    for cap, name in ((caps[0], "x/y cap"), (float(np.hypot(caps[0], caps[1])), "diagonal cap")):
        ax.axhline(cap, color="black", linestyle="--", linewidth=0.8)
        ax.text(t[0] if len(t) else 0.0, cap, f" {name} {cap:.2f} m/s", va="bottom", fontsize=8)
    save(fig, ax, "speed.png", "Speed against the base's caps", "m/s (turn rate rad/s)")

    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    clear = np.asarray(log.clearance, dtype=float)
    finite = np.isfinite(clear)
    ax.plot(np.asarray(log.clearance_time)[finite], clear[finite] * 100.0, color="tab:brown",
            label="footprint to nearest obstacle")
    ax.axhline(0.0, color="red", linewidth=0.8)
    save(fig, ax, "clearance.png", "Distance to the nearest obstacle (walls, cabinets, doors, boxes, people)",
         "distance (cm)")
    return written
