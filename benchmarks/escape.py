"""How well does the escape stack do: maps/escape_2019.json and many random rooms, per laser.

Every run is a full simulated trial (emc.app.run_trial), judged by the simulator. Each run
is also priced against its physical bound (sim/bound.py: the shortest path clear of the
walls at PICO's top speed, 0.5 m/s on each axis = 0.71 m/s; turning costs a holonomic base
nothing), so that "slow" means slow for that room.

    python benchmarks/escape.py [--rooms N] [--laser default|pico|both] [--jobs J]
                                [--corridor MIN,MAX] [--profile ideal|pico] [--save-failures DIR]
                                [--verbose]

Runs: escape_2019.json with seeds 0-9, and generated rooms 0..N-1 (room k runs with
simulator seed k), for each laser chosen. `--corridor 0.5,0.6` draws the generated rooms'
corridor widths from that range instead of the generator's (and leaves out escape_2019.json,
whose corridor is 1 m): the narrow-corridor benchmark. `--profile pico` runs every world with
the realism profile (sim/realism.py: the real PICO's laser timing, noise and mixed pixels, its
odometry's noise), on top of the laser chosen. Results come back in task order, so they do not
depend on --jobs. Failing worlds written by --save-failures re-run with
`python -m emc.escape --world FILE --seed SEED`. Exit status is always 0: it prints.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import multiprocessing
import re
import statistics
import sys
import time
import traceback
from pathlib import Path

from emc.app import run_trial
from emc.config import load_config
from sim.world import parse_world
from sim.bound import escape_bound
from sim.rooms import generate_room

ROOT = Path(__file__).resolve().parent.parent
MAP_2019 = ROOT / "maps" / "escape_2019.json"
MAP_SEEDS = range(10)
# None: the contract's default laser (no "laser" key at all); the real PICO's otherwise.
LASERS = {"default": None, "pico": {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}}
STANDSTILL_LIMIT = 30.0           # the course's limit on standing still (s)


def world_dict(world: str, seed: int, laser: str, corridor: tuple[float, float] | None = None) -> dict:
    """The world file of one run, exactly as the simulator gets it (and as --save-failures writes it)."""
    if world == "escape_2019":
        data = json.loads(MAP_2019.read_text())
        if LASERS[laser] is not None:
            data.setdefault("scenario", {})["laser"] = dict(LASERS[laser])
        return data
    return generate_room(seed, laser=LASERS[laser], corridor_width=corridor)


def tasks(rooms: int, lasers: list[str], corridor: tuple[float, float] | None = None, profile: str | None = None
          ) -> list[tuple[str, str, int, tuple[float, float] | None, str | None]]:
    """(laser, world, seed, corridor range, profile) of every run, in the order they are reported."""
    out = []
    for laser in lasers:
        if corridor is None:
            out += [(laser, "escape_2019", s, None, profile) for s in MAP_SEEDS]
        out += [(laser, "room", s, corridor, profile) for s in range(rooms)]
    return out


def corridor_range(text: str) -> tuple[float, float]:
    """--corridor MIN,MAX (or one width)."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not MIN,MAX in metres: {text!r}") from None
    if len(values) == 1:
        values *= 2
    if len(values) != 2 or not 0.0 < values[0] <= values[1]:
        raise argparse.ArgumentTypeError(f"not MIN,MAX in metres with 0 < MIN <= MAX: {text!r}")
    return values[0], values[1]


_CONFIG = None


def run_one(task: tuple[str, str, int, tuple[float, float] | None, str | None]) -> dict:
    """One trial and its bound. Never raises: a harness failure is reported as aborted."""
    global _CONFIG
    laser, world_name, seed, corridor, profile = task
    if _CONFIG is None:  # once per worker process
        _CONFIG = load_config()
    source = str(MAP_2019.relative_to(ROOT)) if world_name == "escape_2019" else f"room-{seed}"
    out = {"laser": laser, "world": world_name, "seed": seed, "source": source, "corridor": corridor,
           "profile": profile}
    try:
        data = world_dict(world_name, seed, laser, corridor)
        width = re.search(r"Corridor ([0-9.]+) m wide", data.get("_comment", ""))
        out["corridor_m"] = float(width.group(1)) if width else (1.0 if world_name == "escape_2019" else math.nan)
        world = parse_world(data, source, "escape", profile=profile)
        bound = escape_bound(world)
        out.update(bound_s=bound["bound_s"], path_length_m=bound["path_length_m"])
        trial = run_trial("escape", world, seed, _CONFIG, verbose=False)
        rep = trial.report
        out.update({k: rep[k] for k in ("success", "reason", "sim_time_s", "wall_time_s", "collisions",
                                        "max_standstill_s", "distance_m", "ticks")})
        if trial.error is not None:
            out["error"] = "".join(traceback.format_exception_only(trial.error)).strip()
    except Exception as exc:  # the harness itself failed on this world: count it, keep going
        out.update(success=False, reason="aborted", sim_time_s=0.0, wall_time_s=0.0, collisions=0,
                   max_standstill_s=0.0, distance_m=0.0, ticks=0,
                   error="".join(traceback.format_exception_only(exc)).strip())
        out.setdefault("bound_s", math.nan)
    # time over bound; a lost run has no escape time, so it ranks as the worst
    out["ratio"] = out["sim_time_s"] / out["bound_s"] if out["success"] and out["bound_s"] > 0 else math.inf
    return out


def label(r: dict) -> str:
    return f"escape_2019 seed {r['seed']}" if r["world"] == "escape_2019" else f"room {r['seed']}"


def run_line(r: dict) -> str:
    ratio = f"{r['ratio']:5.2f}" if math.isfinite(r["ratio"]) else "    -"
    line = (f"  {r['laser']:<7} {label(r):<22} w={r.get('corridor_m', math.nan):4.2f} m  "
            f"{r['reason']:<9} t={r['sim_time_s']:6.1f} s  "
            f"bound={r['bound_s']:5.1f} s  ratio={ratio}  collisions={r['collisions']}  "
            f"standstill={r['max_standstill_s']:5.1f} s  driven={r['distance_m']:5.2f} m  "
            f"wall={r['wall_time_s']:5.1f} s")
    if "error" in r:
        line += f"  error: {r['error']}"
    return line


def _median(values: list[float]) -> str:
    return f"{statistics.median(values):.2f}" if values else "n/a"


def tally(laser: str, results: list[dict], what: str) -> list[str]:
    won = [r for r in results if r["success"]]
    reasons = [r["reason"] for r in results]
    standstills = [r["max_standstill_s"] for r in results]
    bounds = [r["bound_s"] for r in results if math.isfinite(r["bound_s"])]
    spec = LASERS[laser]
    name = "contract default" if spec is None else f"{spec['beams']} beams over ±{spec['angle_max']} rad"
    lines = [f"{what}, laser {laser} ({name}): {len(results)} runs",
             f"  wins {len(won)}, collisions {reasons.count('collision')}, timeouts {reasons.count('timeout')}, "
             f"aborted {reasons.count('aborted')}",
             f"  standstill: max {max(standstills, default=0.0):.1f} s, "
             f"runs over {STANDSTILL_LIMIT:.0f} s: {sum(s > STANDSTILL_LIMIT for s in standstills)}",
             f"  median escape time (won) {_median([r['sim_time_s'] for r in won])} s, "
             f"median bound {_median(bounds)} s, median time/bound (won) {_median([r['ratio'] for r in won])}"]
    # stable sort: among equal ratios (every lost run is inf) the task order decides
    worst = sorted(results, key=lambda r: -r["ratio"])[:5]
    lines.append("  worst by time/bound: " + ", ".join(
        f"{label(r)} ({r['ratio']:.2f}, {r['reason']})" if math.isfinite(r["ratio"])
        else f"{label(r)} (-, {r['reason']})" for r in worst))
    return lines


def save_failures(results: list[dict], folder: Path) -> list[str]:
    """Every lost run's world as a JSON file, with the command that re-runs it."""
    folder.mkdir(parents=True, exist_ok=True)
    lines = []
    for r in results:
        if r["success"]:
            continue
        name = "escape_2019" if r["world"] == "escape_2019" else f"room-{r['seed']}"
        path = folder / f"{name}_seed{r['seed']}_{r['laser']}.json"
        data = copy.deepcopy(world_dict(r["world"], r["seed"], r["laser"], r["corridor"]))
        path.write_text(json.dumps(data, indent=1) + "\n")
        profile = f" --profile {r['profile']}" if r.get("profile") else ""
        lines.append(f"  {r['reason']:<9} python -m emc.escape --world {path} --seed {r['seed']}{profile}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rooms", type=int, default=100, help="generated rooms, seeds 0..N-1 (default 100)")
    parser.add_argument("--laser", choices=("default", "pico", "both"), default="both")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--corridor", type=corridor_range, metavar="MIN,MAX",
                        help="generated rooms' corridor width range in m, e.g. 0.5,0.6 (leaves out escape_2019.json)")
    parser.add_argument("--profile", choices=("ideal", "pico"), default=None,
                        help="realism profile of every run (default: as each world says, ideal)")
    parser.add_argument("--save-failures", metavar="DIR", help="write every lost run's world file here")
    parser.add_argument("--verbose", action="store_true", help="one line per run")
    args = parser.parse_args(argv)
    lasers = ["default", "pico"] if args.laser == "both" else [args.laser]
    todo = tasks(max(0, args.rooms), lasers, args.corridor, args.profile)

    started = time.perf_counter()
    progress = sys.stderr.isatty()
    results = []

    def collect(stream) -> None:
        for r in stream:
            results.append(r)
            if args.verbose:
                print(run_line(r), flush=True)
            elif progress:
                sys.stderr.write(f"\r{len(results)}/{len(todo)} runs")
                sys.stderr.flush()

    if args.jobs <= 1:
        collect(map(run_one, todo))
    else:
        # imap keeps task order, so the output is the same for any number of jobs
        with multiprocessing.Pool(args.jobs) as pool:
            collect(pool.imap(run_one, todo, chunksize=1))
    if progress and not args.verbose:
        sys.stderr.write("\n")

    what = (f"escape_2019.json x {len(MAP_SEEDS)} seeds + {args.rooms} generated rooms" if args.corridor is None
            else f"{args.rooms} generated rooms, corridor {args.corridor[0]:.2f}-{args.corridor[1]:.2f} m")
    if args.profile:
        what += f", profile {args.profile}"
    print(f"escape benchmark: {what}, "
          f"{len(todo)} runs in {time.perf_counter() - started:.0f} s wall ({args.jobs} jobs)")
    for laser in lasers:
        for what, group in (("escape_2019.json", lambda r: r["world"] == "escape_2019"),
                            ("generated rooms", lambda r: r["world"] != "escape_2019")):
            runs = [r for r in results if r["laser"] == laser and group(r)]
            if runs:
                for line in tally(laser, runs, what):
                    print(line)
    if args.save_failures:
        lines = save_failures(results, Path(args.save_failures))
        print(f"failing worlds: {len(lines)} written to {args.save_failures}")
        for line in lines:
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
