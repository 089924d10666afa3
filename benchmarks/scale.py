"""How each cost of the stack grows with the map, and the side-by-side with IR-SIM.

On generated hospitals of about 100, 300, 1,000 and 3,000 wall faces (sim/hospital_gen.py,
fixed seeds and sizes), on the issue's 27 m x 14 m hospital of about 700 faces and on
maps/hospital_2019.json, median and worst in ms of:

- the simulator step: one control tick (`Simulator.run_until(t + 0.05)`, physics, laser cast
  and odometry) with the robot driving a slow circle;
- the perceptor tick: the perceptor block's `step` while it tracks (fitted on the global map,
  a new scan), timed inside the whole run below;
- the first fit: `build_distance_field` and then `global_fit` over the start area from the
  first scan, on a fresh field each time (the first fit also labels the field's regions);
- the roadmap build: `build_roadmap`;
- the whole stack: a whole headless hospital run of the map's `_cabinet_order` (0 1 3 on the
  2019 map): its real-time factor (simulated s / wall s), whether it won, and its ticks
  (wall time from one tick's start to the next: the simulator's 50 ms and every block).

Then the exponent k of cost ~ faces^k per cost (log-log least squares over the four scale
maps), and the targets: big-hospital RTF / 2019 RTF >= 0.5, and on the 2019 map ours /
IR-SIM's bare simulator >= 2. IR-SIM (never a dependency of this project) is run as a
subprocess, `../shared/bench/irsim_hospital.py` with the Python of a venv that has
`pip install ir-sim`, alternating with our 2019 runs so that machine load hits both alike.

    python benchmarks/scale.py [--quick] [--no-irsim] [--irsim-python PATH] [--irsim-script PATH]

--irsim-python defaults to $IRSIM_PYTHON; with neither (or --no-irsim) that part is skipped.
Exit status 0 (it prints; a target missed is a FAIL line), 2 on bad options.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from unittest import mock

import numpy as np

from emc import stack
from emc.app import run_trial
from emc.config import Config, load_config
from emc.perceptor.localize import build_distance_field, global_fit, map_segments
from emc.perceptor.perceptor import Perceptor
from emc.perceptor.proximity import scan_points
from emc.planner.roadmap import build_roadmap
from sim.world import World, parse_world
from emc.world_model import Mode, WorldModel
from sim.simulator import Simulator

sys.path.insert(0, str(Path(__file__).resolve().parent))  # benchmarks/irsim_anchor.py, also when loaded by path
from irsim_anchor import IRSIM_SCRIPT, IrsimError, check_irsim, irsim_rtf  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MAP_2019 = ROOT / "maps" / "hospital_2019.json"
ORDER_2019 = (0, 1, 3)
IRSIM_ENV = "IRSIM_PYTHON"          # where --irsim-python defaults from
TICK_S = 0.05                      # one control tick at the stack's 20 Hz
CIRCLE = (0.1, 0.0, 0.3)           # m/s, m/s, rad/s: a slow circle, so that nothing is cached by standing still
FACE_TOLERANCE = 0.15              # a scale map's face count may miss its target by this share
RTF_RATIO_TARGET = 0.5             # big hospital / 2019 map, whole stack
IRSIM_RATIO_TARGET = 2.0           # ours / IR-SIM's bare simulator, 2019 map
SEED = 0                           # simulator seed of every run

# (name, target faces, generate_hospital keyword arguments): fixed seeds and sizes chosen so that the
# face count lands within FACE_TOLERANCE of the target
SCALE_HOSPITALS = (
    ("scale-100", 100, {"seed": 3, "width": 10.0, "height": 8.0, "furniture": 0.25}),  # the smallest that holds rooms
    ("scale-300", 300, {"seed": 2, "width": 16.0, "height": 10.0, "furniture": 1.0}),
    ("scale-1000", 1000, {"seed": 3, "width": 30.0, "height": 20.0, "furniture": 1.0}),
    ("scale-3000", 3000, {"seed": 1, "width": 60.0, "height": 35.0, "furniture": 1.0}),
)
BIG_HOSPITAL = ("big 27x14", 700, {"seed": 2, "width": 27.0, "height": 14.0, "furniture": 1.0})


@dataclass(frozen=True)
class Repeats:
    sim_ticks: int      # timed simulator steps per map
    fits: int           # fresh fields + first fits per map
    roadmaps: int       # roadmap builds per map
    rounds_2019: int    # whole 2019 runs (alternating with IR-SIM runs)


FULL = Repeats(sim_ticks=200, fits=5, roadmaps=5, rounds_2019=5)
QUICK = Repeats(sim_ticks=40, fits=2, roadmaps=2, rounds_2019=2)


@dataclass
class Case:
    """One map of the benchmark: the world, what is run on it, what it is."""
    name: str
    world: World
    order: tuple[int, ...]
    faces: int
    size: tuple[float, float]
    target: int | None = None       # the face count aimed at (None: the 2019 map)
    recipe: str = ""                # how it was made


@dataclass
class TickLog:
    """What the timed blocks record during one whole run."""
    starts: list[float] = field(default_factory=list)    # wall clock at each tick's first block
    compute: list[float] = field(default_factory=list)   # s of all the blocks' steps, per tick
    tracking: list[float] = field(default_factory=list)  # s of the perceptor's steps while it tracks

    def ticks(self) -> list[float]:
        """Wall s from one tick's start to the next: the simulator's 50 ms and every block."""
        return list(np.diff(self.starts))


class TimedBlock:
    """Stands in for a block in the loop: its `step`, timed into a TickLog."""

    def __init__(self, block, log: TickLog, first: bool):
        self.block, self.log, self.first = block, log, first
        self.perceptor = isinstance(block, Perceptor)

    def step(self, world: WorldModel) -> None:
        tracking = (self.perceptor and world.laser_is_new and world.map_from_zero is not None
                    and world.perceptor_mode == Mode.MODE_EXECUTE)
        t0 = time.perf_counter()
        if self.first:
            self.log.starts.append(t0)
            self.log.compute.append(0.0)
        self.block.step(world)
        seconds = time.perf_counter() - t0
        self.log.compute[-1] += seconds
        if tracking:
            self.log.tracking.append(seconds)


# ------------------------------------------------------------------------------------------- maps

def case_2019() -> Case:
    data = json.loads(MAP_2019.read_text())
    return _case("hospital_2019", parse_world(data, str(MAP_2019), "hospital"), ORDER_2019, None,
                 str(MAP_2019.relative_to(ROOT)))


def generated_case(name: str, target: int, kwargs: dict) -> Case:
    from sim.hospital_gen import generate_hospital
    data = generate_hospital(**kwargs)
    recipe = "generate_hospital(" + ", ".join(f"{k}={v!r}" for k, v in kwargs.items()) + ")"
    return _case(name, parse_world(data, recipe, "hospital"), tuple(data["_cabinet_order"]), target, recipe)


def _case(name: str, world: World, order: tuple[int, ...], target: int | None, recipe: str = "") -> Case:
    xmin, ymin, xmax, ymax = world.map.bounds()
    return Case(name, world, order, len(world.map.walls), (xmax - xmin, ymax - ymin), target, recipe)


# ------------------------------------------------------------------------------------------- costs

def time_sim_steps(world: World, config: Config, ticks: int) -> list[float]:
    """Wall s of `ticks` control ticks of the simulator, the robot driving CIRCLE (a fresh
    simulator, next seed, should the circle end a run)."""
    times, seed = [], SEED
    sim = Simulator(world, seed, realtime=False)
    while len(times) < ticks:
        if sim.ended:
            seed += 1
            sim = Simulator(world, seed, realtime=False)
        sim.send_base_reference(*CIRCLE)
        t0 = time.perf_counter()
        sim.run_until(sim.time + TICK_S)
        sim.read_laser_data()
        sim.read_odometry_data()
        times.append(time.perf_counter() - t0)
    return times


def time_first_fit(world: World, config: Config, repeats: int) -> tuple[list[float], list[float], bool]:
    """Wall s of building the distance field and of the first global_fit on it (a fresh field
    each repeat), from the first scan at the true start; and whether that fit was unique."""
    c = config.localize
    sim = Simulator(world, SEED, realtime=False)
    points = scan_points(sim.read_laser_data())[:: config.perceptor.fit_beam_stride]
    segments = map_segments(world.map)
    fields, fits, unique = [], [], False
    for _ in range(repeats):
        t0 = time.perf_counter()
        distance_field = build_distance_field(segments, c.resolution, c.margin)
        t1 = time.perf_counter()
        result = global_fit(points, distance_field, world.map.start_area, c)
        fits.append(time.perf_counter() - t1)
        fields.append(t1 - t0)
        unique = result.unique
    return fields, fits, unique


def time_roadmap(world: World, config: Config, repeats: int) -> tuple[list[float], int]:
    """Wall s of each build_roadmap, and the roadmap's node count."""
    times, nodes = [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        roadmap = build_roadmap(world.map, config.roadmap)
        times.append(time.perf_counter() - t0)
        nodes = len(roadmap.nodes)
    return times, nodes


def whole_run(case: Case, config: Config) -> dict:
    """One whole headless hospital run, every block timed (emc/app.py's run_trial, with the
    blocks it builds wrapped in TimedBlock)."""
    log = TickLog()
    build = stack.build_blocks

    def timed_blocks(challenge: str, cfg: Config) -> list:
        return [TimedBlock(b, log, first=k == 0) for k, b in enumerate(build(challenge, cfg))]

    with mock.patch.object(stack, "build_blocks", timed_blocks):
        trial = run_trial("hospital", case.world, SEED, config, list(case.order))
    r = trial.report
    return {"won": r["success"], "reason": r["reason"], "sim_s": r["sim_time_s"], "wall_s": r["wall_time_s"],
            "rtf": r["sim_time_s"] / r["wall_time_s"] if r["wall_time_s"] > 0 else math.inf,
            "ticks": log.ticks(), "compute": log.compute, "tracking": log.tracking,
            "message": r.get("message") or "",
            "error": None if trial.error is None else f"{type(trial.error).__name__}: {trial.error}"}


# ------------------------------------------------------------------------------------------- report

def growth_exponent(faces: list[int], costs: list[float]) -> float:
    """k of cost ~ faces^k: the slope of the least-squares line through (log faces, log cost)."""
    return float(np.polyfit(np.log(faces), np.log(costs), 1)[0])


def _ms(values: list[float]) -> str:
    if not values:
        return f"{'-':>9} {'-':>9}"
    return f"{statistics.median(values) * 1000:9.2f} {max(values) * 1000:9.2f}"


def _label(case: Case) -> str:
    return f"{case.name:<14} {case.faces:5d}  {case.size[0]:5.1f} x {case.size[1]:4.1f} m"


def print_maps(cases: list[Case]) -> None:
    print("maps (faces: the file's wall faces)")
    for case in cases:
        aim = "" if case.target is None else f", target {case.target} faces"
        off = case.target is not None and abs(case.faces - case.target) > FACE_TOLERANCE * case.target
        print(f"  {_label(case)}  cabinets {len(case.world.map.cabinets)}, order {list(case.order)}{aim}"
              + (f" [off by more than {FACE_TOLERANCE:.0%}]" if off else "") + f": {case.recipe}")


def print_cost(title: str, cases: list[Case], costs: dict[str, dict], key: str, scale: list[Case]) -> None:
    """One cost on every map (costs[map name][key]: wall s; [key + "_note"]: what to say beside),
    and how its median grows over the scale maps."""
    print(f"{title}: median / worst ms")
    for case in cases:
        print(f"  {_label(case)}  {_ms(costs[case.name][key])}  {costs[case.name].get(key + '_note', '')}")
    have = [c for c in scale if costs[c.name][key]]
    if len(have) >= 2:
        k = growth_exponent([c.faces for c in have], [statistics.median(costs[c.name][key]) for c in have])
        print(f"  grows as faces^{k:.2f} (median, {len(have)} scale maps)")


def print_runs(cases: list[Case], runs: dict[str, list[dict]], scale: list[Case]) -> None:
    print("whole stack: real-time factor (median of runs), result; median / worst ms of its ticks (simulator and "
          "blocks, one tick's start to the next) and of the blocks' compute per tick")
    for case in cases:
        rs = runs[case.name]
        rtf = statistics.median(r["rtf"] for r in rs)
        won = sum(r["won"] for r in rs)
        reasons = ", ".join(sorted({r["reason"] for r in rs}))
        sim_s = statistics.median(r["sim_s"] for r in rs)
        line = (f"  {_label(case)}  RTF {rtf:6.1f}x  won {won}/{len(rs)} ({reasons}, {sim_s:.0f} s sim)  "
                f"tick {_ms([t for r in rs for t in r['ticks']])}  compute {_ms([t for r in rs for t in r['compute']])}")
        errors = {r["error"] for r in rs if r["error"]}
        said = {r["message"] for r in rs if not r["won"] and r["message"]}  # why the robot stopped
        print(line + (f"  error: {'; '.join(sorted(errors))}" if errors else "")
              + (f"  robot: {'; '.join(sorted(said))}" if said else ""))
    k = growth_exponent([c.faces for c in scale], [1.0 / statistics.median(r["rtf"] for r in runs[c.name])
                                                   for c in scale])
    print(f"  wall s per simulated s grows as faces^{k:.2f} ({len(scale)} scale maps)")


def _listed(values: list[float]) -> str:
    return ", ".join(f"{v:.1f}" for v in values)


def verdict(name: str, value: float, target: float) -> str:
    return f"{'PASS' if value >= target else 'FAIL'} {name}: {value:.2f} (target >= {target:g})"


# ------------------------------------------------------------------------------------------- main

def alternate_2019(base: Case, config: Config, rounds: int, irsim: str | None,
                   script: str) -> tuple[dict[str, list[dict]], list[float], str | None]:
    """The 2019 map's whole runs, each after an IR-SIM run (when there is IR-SIM), so that
    machine load affects both alike: (runs by map name, IR-SIM's RTFs, why there are none)."""
    runs: dict[str, list[dict]] = {base.name: []}
    irsim_rtfs: list[float] = []
    note = None
    for k in range(rounds):
        progress(f"{base.name}: round {k + 1} of {rounds}")
        if irsim is not None:
            try:
                irsim_rtfs.append(irsim_rtf(irsim, script))
            except IrsimError as exc:  # no ratio from part of the rounds: none at all
                irsim, note, irsim_rtfs = None, f"failed: {exc}", []
        runs[base.name].append(whole_run(base, config))
    return runs, irsim_rtfs, note


def measure_costs(case: Case, config: Config, repeats: Repeats) -> dict:
    """Every cost of one map but its whole run: lists of wall s, and notes."""
    fields, fits, unique = time_first_fit(case.world, config, repeats.fits)
    roadmaps, nodes = time_roadmap(case.world, config, repeats.roadmaps)
    return {"sim": time_sim_steps(case.world, config, repeats.sim_ticks), "field": fields, "fit": fits,
            "fit_note": "unique" if unique else "not unique", "roadmap": roadmaps, "roadmap_note": f"{nodes} nodes"}


def print_targets(base: Case, big: Case, runs: dict[str, list[dict]], irsim_rtfs: list[float], irsim_note: str) -> None:
    rtf_2019 = [r["rtf"] for r in runs[base.name]]
    big_run = runs[big.name][0]
    print("targets")
    print(verdict(f"whole-stack RTF on the {big.faces}-face {big.size[0]:.0f} x {big.size[1]:.0f} m hospital / "
                  f"on the 2019 map ({big_run['rtf']:.1f}x / {statistics.median(rtf_2019):.1f}x; the big run "
                  f"{'won' if big_run['won'] else 'did not win: ' + str(big_run['reason'])})",
                  big_run["rtf"] / statistics.median(rtf_2019), RTF_RATIO_TARGET))
    if not irsim_rtfs:
        print(f"IR-SIM side-by-side {irsim_note}")
        return
    print(f"IR-SIM bare simulator on the 2019 map: RTF median {statistics.median(irsim_rtfs):.1f}x "
          f"({_listed(irsim_rtfs)}); ours, whole stack, alternating with it: median "
          f"{statistics.median(rtf_2019):.1f}x ({_listed(rtf_2019)})")
    print(verdict("whole-stack RTF / IR-SIM bare simulator RTF, 2019 map",
                  statistics.median(rtf_2019) / statistics.median(irsim_rtfs), IRSIM_RATIO_TARGET))


def progress(text: str) -> None:
    """What is being measured, on one line rewritten in place (only on a terminal)."""
    if sys.stderr.isatty():
        sys.stderr.write(f"\r{text:<60}" if text else "\r" + " " * 60 + "\r")
        sys.stderr.flush()


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a rough figure in a few minutes)")
    parser.add_argument("--no-irsim", action="store_true", help="skip the side-by-side with IR-SIM")
    parser.add_argument("--irsim-python", help="the Python of a venv with ir-sim installed (default: $IRSIM_PYTHON)")
    parser.add_argument("--irsim-script", default=str(IRSIM_SCRIPT),
                        help="IR-SIM's benchmark script (default: ../shared/bench/irsim_hospital.py)")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    irsim, python_from = args.irsim_python, "--irsim-python"
    if irsim is None and os.environ.get(IRSIM_ENV):
        irsim, python_from = os.environ[IRSIM_ENV], f"${IRSIM_ENV}"
    if args.no_irsim:
        irsim = None
    if irsim is not None:
        problem = check_irsim(irsim, args.irsim_script, python_from)
        if problem is not None:
            print(f"error: {problem}", file=sys.stderr)
            return 2
    repeats = QUICK if args.quick else FULL
    config = load_config()
    started = time.perf_counter()

    base = case_2019()
    scale = [generated_case(*spec) for spec in SCALE_HOSPITALS]
    big = generated_case(*BIG_HOSPITAL)
    cases = [base, *scale, big]
    print(f"scale benchmark ({'quick' if args.quick else 'full'}): {len(cases)} maps, simulator seed {SEED}")
    print_maps(cases)

    runs, irsim_rtfs, irsim_note = alternate_2019(base, config, repeats.rounds_2019, irsim, args.irsim_script)
    irsim_note = irsim_note or "skipped: " + ("--no-irsim" if args.no_irsim else f"no --irsim-python and no ${IRSIM_ENV}")
    for case in cases[1:]:
        progress(f"{case.name}: whole run")
        runs[case.name] = [whole_run(case, config)]
    costs = {}
    for case in cases:
        progress(f"{case.name}: simulator, first fit, roadmap")
        costs[case.name] = measure_costs(case, config, repeats)
        tracking = [t for r in runs[case.name] for t in r["tracking"]]
        costs[case.name].update(tracking=tracking, tracking_note=f"{len(tracking)} ticks")

    for title, key in ((f"simulator step ({TICK_S * 1000:.0f} ms simulated, {repeats.sim_ticks} ticks)", "sim"),
                       ("perceptor tick (tracking, in the whole runs)", "tracking"),
                       (f"distance field ({repeats.fits} builds)", "field"),
                       (f"first fit, start area (global_fit on a fresh field, {repeats.fits} fits)", "fit"),
                       (f"roadmap build ({repeats.roadmaps} builds)", "roadmap")):
        print_cost(title, cases, costs, key, scale)
    print_runs(cases, runs, scale)
    print_targets(base, big, runs, irsim_rtfs, irsim_note)
    progress("")
    print(f"done in {time.perf_counter() - started:.0f} s wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
