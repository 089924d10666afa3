"""What `python -m emc.escape` and `python -m emc.hospital` share: arguments, checks,
the simulator as IO, the blocks, the loop, the report and the exit status.

This is the only place that chooses the IO: the simulator today, a robot tomorrow.
Exit status: 0 won, 1 lost, 2 bad input (nothing was run).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
from pathlib import Path
from dataclasses import dataclass
from typing import Sequence

from emc.config import Config, ConfigError, load_config
from emc.run_log import RunLog
from emc.video import check_video_path, open_video
from emc.map.world import load_any_world
from emc.global_map import WorldFileError, parse_map
from sim.world import World
from emc.world_model import WorldModel

REPO_ROOT = Path(__file__).resolve().parent.parent
TRACE_PERIOD = 1.0  # s between the samples of a trial's localisation trace
MAX_RECORD_SPEED = 1000.0  # --record-speed at most (a frame per 50 s of a run at 20 fps)
EXIT_WON, EXIT_LOST, EXIT_BAD_INPUT = 0, 1, 2
EPILOG = """exit status:
  0  won
  1  lost (a collision, the time limit, or the robot's software gave up or failed)
  2  bad input: a broken world file, an unknown cabinet, a bad config key, a bad option; nothing was run"""
# what a run writes into --out, removed before the next run there so runs never mix
OUTPUT_PATTERNS = ("visit_*_cabinet_*.json", "visit_*_cabinet_*.png", "plots/*.png", "*_end.png", "*_report.json")


class BadInput(Exception):
    """Something the user handed in cannot be used; nothing has run yet."""


def default_world(name: str) -> Path:
    """`maps/NAME` of the working directory if there is one, else of this checkout."""
    local = Path("maps") / name
    return local if local.exists() else REPO_ROOT / "maps" / name


def build_parser(challenge: str, description: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=f"python -m emc.{challenge}", description=description, epilog=EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    if challenge == "hospital":
        parser.add_argument("cabinets", nargs="+", metavar="CABINET",
                            help="cabinet ids to visit, in order (their index in the map's `cabinets`)")
    default = default_world(f"{challenge}_2019.json")
    parser.add_argument("--world", default=str(default), help=f"world file (default: {default.relative_to(REPO_ROOT) if default.is_relative_to(REPO_ROOT) else default})")
    parser.add_argument("--seed", type=_seed, default=0, help="random seed of the simulator (default 0)")
    parser.add_argument("--config", help="TOML file overriding any subset of emc/config.toml")
    parser.add_argument("--report", help="write the run report (JSON) here (default: OUT/<challenge>_report.json)")
    parser.add_argument("--record", help="write a video of the run here: .mp4 (H.264) or .gif (small, animated)")
    parser.add_argument("--record-speed", type=_speed, default=1.0, metavar="K",
                        help="the video plays K times faster than simulated time (default 1)")
    parser.add_argument("--plots", action="store_true",
                        help="write plots of the run into OUT/plots: localisation error, speed against the "
                             "caps, distance to the nearest obstacle, with the run's events")
    parser.add_argument("--out", default="out", help="output folder for the end-state PNG, snapshots, plots and "
                                                     "report (default: out); an earlier run's files there are "
                                                     "removed first")
    parser.add_argument("--realtime", action="store_true", help="pace the simulation to the wall clock")
    parser.add_argument("--profile", choices=("ideal", "pico"), default=None,
                        help="realism: ideal (the 2019 simulator) or pico (the real PICO's laser and odometry, "
                             "docs/world-format.md); overrides the world's scenario.profile")
    parser.add_argument("--quiet", action="store_true", help="no progress line and no summary")
    return parser


def _seed(text: str) -> int:
    """--seed: a non-negative integer (numpy's seeds are), else argparse's exit 2."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} is negative (a seed is 0 or more)")
    return value


def _speed(text: str) -> float:
    """--record-speed: a positive number, else argparse's exit 2."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 < value <= MAX_RECORD_SPEED:
        raise argparse.ArgumentTypeError(f"{value} is not in (0, {MAX_RECORD_SPEED:g}]")
    return value


def clean_outputs(out_dir: Path) -> int:
    """Remove an earlier run's files (OUTPUT_PATTERNS) from out_dir; how many were removed."""
    removed = 0
    for pattern in OUTPUT_PATTERNS:
        for path in out_dir.glob(pattern):
            if path.is_file():
                path.unlink()
                removed += 1
    return removed


def parse_cabinets(values: Sequence[str], world: World) -> list[int]:
    count = len(world.map.cabinets)
    cabinets = []
    for value in values:
        try:
            cabinet = int(value)
        except ValueError:
            raise BadInput(f"cabinet {value!r}: not a cabinet id (an integer 0..{count - 1})") from None
        if not 0 <= cabinet < count:
            raise BadInput(f"cabinet {cabinet}: not in the map {world.path} (it has cabinets 0..{count - 1})")
        if cabinets and cabinets[-1] == cabinet:
            # the judge counts a repeated speak at one cabinet once: the order could never be met
            raise BadInput(f"cabinet {cabinet}: requested twice in a row (a visit counts once; "
                           "put another cabinet between)")
        cabinets.append(cabinet)
    return cabinets


class Progress:
    """One line, rewritten in place, while the run goes on (only on a terminal)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled and sys.stderr.isatty()
        self._last = 0.0

    def update(self, world: WorldModel) -> None:
        now = time.perf_counter()
        if not self.enabled or now - self._last < 0.2:
            return
        self._last = now
        c = world.command
        sys.stderr.write(f"\r t={world.time:7.2f} s  phase={world.phase:<14} "
                         f"v=({c.vx:+.2f}, {c.vy:+.2f}) m/s  w={c.va:+.2f} rad/s ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


@dataclass
class Trial:
    report: dict
    model: WorldModel
    error: BaseException | None
    end_png: Path | None
    localization_trace: list[list[float]]   # [[t, position error], ...] about once a second (hospital)
    video: str | None = None                # the video's codec, when one was recorded


def run_trial(challenge: str, world: World, seed: int, config: Config, requested: Sequence[int] = (),
              record: str | Path | None = None, out_dir: str | Path | None = None, realtime: bool = False,
              verbose: bool = False, end_png: str | Path | None = None, record_speed: float = 1.0,
              log: RunLog | None = None) -> Trial:
    """One simulated trial of an already checked world: the simulator as IO, the stack's
    blocks, the loop. Writes the end-state PNG and the visit snapshots into out_dir when one
    is given; `end_png`, when given, is where the end-state PNG goes instead (no snapshots:
    a campaign keeps one picture a run). `record_speed` K: the video plays K times faster than
    simulated time. `log`, when given, is filled tick by tick (the plots of `--plots`)."""
    from emc import loop, stack, visualization
    from sim.simulator import Simulator  # the entry point chooses the IO

    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
    sim = Simulator(world, seed, requested=tuple(requested), realtime=realtime, verbose=verbose)
    model = WorldModel(cabinets_to_visit=list(requested))
    if challenge == "hospital":
        model.global_map = parse_map(world.robot_view, source=str(world.path), challenge=challenge)
    blocks = stack.build_blocks(challenge, config)

    bounds = visualization_bounds(world)
    anchor = world.scenario.start  # draw the robot's own frame where it truly started
    trails = visualization.Trails(config.viz)  # both trails and the fit history, for the pictures
    recorder = None
    if record:
        size = visualization.frame_size(bounds, config.viz)
        recorder = open_video(record, size, config.viz.record_fps)
    if log is not None:
        log.caps = (sim.settings.max_vx, sim.settings.max_vy, sim.settings.max_va)
    progress = Progress(verbose)
    frame_period = record_speed / config.viz.record_fps   # simulated seconds between two frames
    next_frame = [0.0]
    saved = [0]  # snapshots written so far: numbers their files, so two never share a name

    def on_tick(world_model: WorldModel) -> None:
        sim.observe_estimate(world_model.map_pose)
        trails.record(world_model, sim.true_pose())
        progress.update(world_model)
        if log is not None:
            error = sim.localization.position[-1] if world_model.map_pose is not None and sim.localization.position \
                else None
            log.observe(world_model, sim.truth, sim.velocity, error)
        if world_model.snapshots:
            if out_dir is not None:
                saved[0] += save_snapshots(world_model, Path(out_dir), visualization.render_model(
                    world_model, bounds, config.viz, anchor, trails)[0], first=saved[0])
            world_model.snapshots.clear()
        if recorder is not None and world_model.time >= next_frame[0] - 1e-9:
            recorder.write(visualization.render(world_model, sim.truth(), bounds, config.viz, anchor, trails))
            next_frame[0] += frame_period

    started = time.perf_counter()
    result = loop.run(sim, model, blocks, config.loop.rate_hz, on_tick)
    wall = time.perf_counter() - started
    progress.close()
    if result.error is not None or not sim.ended:
        sim.abort()  # the software stopped (gave up or failed) before the simulator judged the run
    if recorder is not None:
        recorder.close()
    if log is not None:
        log.end(sim.time, sim.reason or "stopped")
    report = _ordered({"challenge": challenge, "world": str(world.path), "seed": seed,
                       **sim.result(), "wall_time_s": round(wall, 3), "ticks": result.ticks,
                       "message": model.message, "tick_ms": loop.tick_summary(result.tick_ms)})
    if result.error is not None:  # the operator's evidence of what failed inside the stack
        report["traceback"] = "".join(traceback.format_exception(result.error))
        if not report["message"]:
            report["message"] = f"the software failed: {type(result.error).__name__}: {result.error}"
    if end_png is None and out_dir is not None:
        end_png = Path(out_dir) / f"{challenge}_end.png"
    if end_png is not None:
        end_png = Path(end_png)
        visualization.save_png(end_png, visualization.render(model, sim.truth(), bounds, config.viz, anchor, trails))
    return Trial(report, model, result.error, end_png, sim.localization.trace(TRACE_PERIOD),
                 recorder.codec if recorder is not None else None)


def save_snapshots(model: WorldModel, out_dir: Path, panel, first: int = 0) -> int:
    """The proof of each cabinet visit: the scan and the pose estimate as JSON, and a PNG
    of the local map on the global map as the robot saw it at that moment (`panel`: the
    world model's panel, `visualization.render_model`). Files are
    numbered from `first` in the run's order, so no two visits share a name. Returns how
    many were written."""
    from emc import visualization
    for n, snap in enumerate(model.snapshots, start=first):
        # the time's decimals are part of the name: add the suffix, never replace one
        stem = f"visit_{n + 1:02d}_cabinet_{snap['cabinet']}_t{snap['time']:.2f}"
        (out_dir / f"{stem}.json").write_text(json.dumps(snap) + "\n")
        visualization.save_png(out_dir / f"{stem}.png", panel)
    return len(model.snapshots)


def run(challenge: str, args: argparse.Namespace) -> int:
    """Check every input, then run one simulated trial. Returns the exit status."""
    try:
        config = load_config(args.config)
        world = load_any_world(args.world, challenge, profile=args.profile)
        requested = parse_cabinets(args.cabinets, world) if challenge == "hospital" else []
        out_dir = Path(args.out)
        for name, path in (("--report", args.report), ("--record", args.record)):
            if path and not Path(path).resolve().parent.is_dir():
                raise BadInput(f"{name} {path}: folder {Path(path).resolve().parent} does not exist")
        if args.record:
            try:
                check_video_path(args.record)
            except ValueError as exc:
                raise BadInput(str(exc)) from None
        out_dir.mkdir(parents=True, exist_ok=True)
        clean_outputs(out_dir)
    except (ConfigError, WorldFileError, BadInput, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT

    log = RunLog() if args.plots else None
    trial = run_trial(challenge, world, args.seed, config, requested, record=args.record, out_dir=out_dir,
                      realtime=args.realtime, verbose=not args.quiet, record_speed=args.record_speed, log=log)
    plots: list[Path] = []
    if log is not None:
        try:
            from emc.run_plots import write_run_plots
            plots = write_run_plots(log, out_dir / "plots", challenge)
        except RuntimeError as exc:   # matplotlib is an optional extra
            print(f"error: no plots: {exc}", file=sys.stderr)
    report = dict(trial.report, world=str(args.world))
    report_path = Path(args.report) if args.report else out_dir / f"{challenge}_report.json"
    report_path.write_text(json.dumps(report, indent=2) + "\n")
    if trial.error is not None:
        print("error: the robot's software failed; the motors were stopped first.", file=sys.stderr)
        traceback.print_exception(trial.error, file=sys.stderr)
    if not args.quiet:
        print_summary(report, trial.model, trial.end_png, report_path)
        if trial.video is not None:
            print(f"  video {args.record} ({trial.video})")
        if plots:
            print(f"  plots {', '.join(str(p) for p in plots)}")
    return EXIT_WON if report["success"] else EXIT_LOST


def visualization_bounds(world: World) -> tuple[float, float, float, float]:
    xmin, ymin, xmax, ymax = world.map.bounds()
    sc = world.scenario
    xs = [xmin, xmax, sc.start.x]
    ys = [ymin, ymax, sc.start.y]
    if sc.finish_line is not None:
        xs += list(sc.finish_line[:, 0])
        ys += list(sc.finish_line[:, 1])
    return min(xs) - 0.5, min(ys) - 0.5, max(xs) + 0.5, max(ys) + 0.5


def _ordered(report: dict) -> dict:
    keys = ["challenge", "world", "seed", "success", "reason", "sim_time_s", "wall_time_s", "ticks",
            "collisions", "distance_m", "max_standstill_s", "requested", "visited", "localization", "spoken",
            "message", "tick_ms", "door_requests", "traceback"]
    return {k: report[k] for k in keys if k in report}


def print_summary(report: dict, model: WorldModel, end_png: Path, report_path: Path) -> None:
    verdict = "WON" if report["success"] else "LOST"
    rtf = report["sim_time_s"] / report["wall_time_s"] if report["wall_time_s"] > 0 else math.inf
    print(f"{report['challenge']}: {verdict} ({report['reason']}) after {report['sim_time_s']:.1f} s simulated, "
          f"{report['wall_time_s']:.1f} s wall ({rtf:.0f}x real time), {report['ticks']} ticks")
    print(f"  driven {report['distance_m']:.2f} m, collisions {report['collisions']}, "
          f"longest standstill {report['max_standstill_s']:.1f} s, last phase {model.phase!r}")
    if "requested" in report:
        print(f"  cabinets requested {report['requested']}, visited {report['visited']}")
        loc = report["localization"]
        if loc["ticks"]:
            print(f"  localisation error: mean {loc['mean_pos_err_m'] * 100:.1f} cm / "
                  f"{math.degrees(loc['mean_heading_err_rad']):.2f} deg, max {loc['max_pos_err_m'] * 100:.1f} cm / "
                  f"{math.degrees(loc['max_heading_err_rad']):.2f} deg")
    if report.get("door_requests"):
        asked = ", ".join(f"t={r['t']:.1f} s " + ("no door" if r["door"] is None else f"door {r['door']}")
                          for r in report["door_requests"])
        print(f"  door requests: {asked}")
    if report["message"]:
        print(f"  robot: {report['message']}")
    ticks = report["tick_ms"]
    if ticks["median"] is not None:
        print(f"  tick compute: median {ticks['median']:.2f} ms, p99 {ticks['p99']:.2f} ms, max {ticks['max']:.2f} ms")
    print(f"  report {report_path}, end state {end_png}")
