"""Median time of each perception stage on maps/escape_2019.json, seen from its start pose.

Every stage is a function ``stage(scene, repeats) -> (median seconds, note)`` listed in
STAGES; add one (identify, the whole stack's real-time factor, ...) by writing it and
appending it there. The scene is built once: the world's walls ray cast with the world's
laser (1000 beams by default, ±1 cm uniform noise, fixed seed) from the start pose, and a
local map that already holds the room (the robot turned a full circle on the spot).

    python benchmarks/perception.py [--world W] [--repeats R]
"""
from __future__ import annotations

import argparse
import math
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import sys
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # benchmarks/timing.py, also when loaded by path
from timing import median_time  # noqa: E402

from emc.config import Config, load_config
from emc.geometry import Pose
from emc.io import LaserData
from emc.perceptor.features import identify
from emc.perceptor.merge import merge
from emc.perceptor.scan import fit_walls
from emc.perceptor.types import LocalMap, Wall
from sim.world import World, load_world
from sim.laser import cast
from sim.settings import SimSettings

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class Scene:
    world: World
    config: Config
    pose: Pose                 # the robot in the zero frame (= the world frame here)
    scan: LaserData            # what it sees from there
    walls: list[Wall]          # fit_walls(scan)
    local: LocalMap            # the room, merged from a full turn on the spot
    time: float                # the time of `scan`


def laser_scan(world: World, pose: Pose, rng: np.random.Generator, t: float = 0.0) -> LaserData:
    spec = world.scenario.laser
    inc = (spec.angle_max - spec.angle_min) / (spec.beams - 1)
    true = cast((pose.x, pose.y), pose.a, spec.angle_min, inc, spec.beams, world.map.wall_segments())
    ranges = true + rng.uniform(-spec.noise, spec.noise, spec.beams)
    ranges[true > spec.range_max] = np.inf
    ranges[ranges < spec.range_min] = -np.inf
    return LaserData(spec.range_min, spec.range_max, spec.angle_min, spec.angle_max, inc, t,
                     ranges.astype(np.float32))


def build_scene(world_path: str, turn_scans: int = 40) -> Scene:
    config = load_config()
    world = load_world(world_path, "escape" if "escape" in Path(world_path).name else "hospital")
    rng = np.random.default_rng(0)
    start = world.scenario.start
    dt = 1.0 / SimSettings().laser_rate_hz
    local, t = LocalMap(), 0.0
    for k in range(turn_scans + 1):
        pose = Pose(start.x, start.y, start.a + 2.0 * math.pi * k / turn_scans)
        local = merge(local, fit_walls(laser_scan(world, pose, rng, t), config.scan), pose, t, config.merge)
        t += dt
    scan = laser_scan(world, start, rng, t)
    return Scene(world, config, start, scan, fit_walls(scan, config.scan), local, t)


_median = median_time


def stage_fit_walls(scene: Scene, repeats: int) -> tuple[float, str]:
    cfg = scene.config.scan
    seconds = _median(lambda: fit_walls(scene.scan, cfg), repeats)
    return seconds, f"{len(scene.scan.ranges)} beams -> {len(scene.walls)} walls"


def stage_merge(scene: Scene, repeats: int) -> tuple[float, str]:
    cfg = scene.config.merge
    seconds = _median(lambda: merge(scene.local, scene.walls, scene.pose, scene.time, cfg), repeats)
    return seconds, f"{len(scene.walls)} scan walls into a local map of {len(scene.local.walls)} walls"


def stage_identify(scene: Scene, repeats: int) -> tuple[float, str]:
    cfg = scene.config.features
    merged = merge(scene.local, scene.walls, scene.pose, scene.time, scene.config.merge)
    angles, ranges = scene.scan.angles(), scene.scan.ranges.astype(float)
    seconds = _median(lambda: identify(merged, scene.pose, angles, ranges, scene.time, cfg), repeats)
    found = identify(merged, scene.pose, angles, ranges, scene.time, cfg)
    return seconds, f"{len(found.corners)} corners, {len(found.doors)} openings"


def stage_perception(scene: Scene, repeats: int) -> tuple[float, str]:
    """All three, as the perceptor runs them on every new scan."""
    c = scene.config
    angles, ranges = scene.scan.angles(), scene.scan.ranges.astype(float)

    def once() -> None:
        walls = fit_walls(scene.scan, c.scan)
        identify(merge(scene.local, walls, scene.pose, scene.time, c.merge), scene.pose, angles, ranges,
                 scene.time, c.features)
    return _median(once, repeats), "fit_walls + merge + identify (target <= 1 ms)"


STAGES: list[tuple[str, Callable[[Scene, int], tuple[float, str]]]] = [
    ("fit_walls", stage_fit_walls),
    ("merge", stage_merge),
    ("identify", stage_identify),
    ("all three", stage_perception),
]


def real_time_factor(world_path: str, runs: int) -> list[float]:
    """Simulated seconds per wall second of whole escape runs (simulator + every block)."""
    from emc.app import run_trial
    config = load_config()
    world = load_world(world_path, "escape")
    factors = []
    for seed in range(runs):
        report = run_trial("escape", world, seed, config).report
        factors.append(report["sim_time_s"] / report["wall_time_s"])
    return factors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=str(ROOT / "maps" / "escape_2019.json"))
    parser.add_argument("--repeats", type=int, default=1000, help="timed calls per stage (>= 200)")
    parser.add_argument("--runs", type=int, default=5, help="whole escape runs for the real-time factor")
    args = parser.parse_args()
    repeats = max(args.repeats, 200)
    scene = build_scene(args.world)
    print(f"world {Path(args.world).name}, start pose ({scene.pose.x:g}, {scene.pose.y:g}, {scene.pose.a:g}), "
          f"median of {repeats} calls per stage")
    for name, stage in STAGES:
        seconds, note = stage(scene, repeats)
        print(f"  {name:<10} {seconds * 1000:8.3f} ms   ({note})")
    if "escape" in Path(args.world).name:
        factors = real_time_factor(args.world, args.runs)
        print(f"whole stack on {Path(args.world).name}: real-time factor {statistics.median(factors):.1f}x "
              f"(median of {args.runs} runs, seeds 0-{args.runs - 1}: {', '.join(f'{f:.1f}' for f in factors)}; "
              f"the speed target is set on the hospital map, against IR-SIM: benchmarks/scale.py)")


if __name__ == "__main__":
    main()
