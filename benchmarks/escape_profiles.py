"""Escape rooms under both realism profiles, side by side: generated 2019-rule rooms
(sim/rooms.py, room k with simulator seed k), per laser (the contract's default and the real
PICO's), each a whole run priced against its physical bound (sim/bound.py, 0.71 m/s).

    python benchmarks/escape_profiles.py [--rooms N] [--jobs J]

Prints, per profile and laser: won, collisions, median and worst time/bound, and the lost
rooms. Exit status 0 (it prints); 2 on bad options.
"""
from __future__ import annotations

import argparse
import multiprocessing
import statistics
import sys

from emc.app import run_trial
from emc.config import load_config
from sim.bound import escape_bound
from sim.rooms import generate_room
from sim.world import parse_world

LASERS = {"default": None, "pico": {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}}
PROFILES = ("ideal", "pico")


def run_room(task: tuple[int, str, str]) -> tuple[int, str, str, bool, str, int, float]:
    seed, laser, profile = task
    world = parse_world(generate_room(seed, LASERS[laser]), f"room {seed}", "escape", profile=profile)
    report = run_trial("escape", world, seed, load_config()).report
    ratio = report["sim_time_s"] / escape_bound(world)["bound_s"]
    return seed, laser, profile, report["success"], report["reason"], report["collisions"], ratio


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rooms", type=int, default=100)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    if args.rooms < 1 or args.jobs < 1:
        parser.error("--rooms and --jobs must be at least 1")
    tasks = [(s, laser, p) for p in PROFILES for laser in LASERS for s in range(args.rooms)]
    with multiprocessing.Pool(args.jobs) as pool:
        rows = pool.map(run_room, tasks)
    for profile in PROFILES:
        for laser in LASERS:
            runs = [r for r in rows if r[1] == laser and r[2] == profile]
            won = [r[6] for r in runs if r[3]]
            median = f"{statistics.median(won):.2f}" if won else "-"
            worst = f"{max(won):.2f}" if won else "-"
            print(f"{profile:<5} laser {laser:<7}: {len(won)}/{len(runs)} won, collisions {sum(r[5] for r in runs)}, "
                  f"time/bound median {median}, worst {worst}; lost: {[(r[0], r[4]) for r in runs if not r[3]]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
