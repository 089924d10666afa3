"""Every order of a hospital's cabinets: how many are won, and how fast against the bound.

For maps/hospital_2019.json (default scenario: door 3 shut, a box, a person walking up and
down the hallway) every permutation of its cabinets is run with each seed. The person makes
these runs hard in a way the default order does not show: some orders cross the hallway
several times, and a person who waits for the robot next to the box leaves no way past.
Each run is priced against its own physical bound (sim/hospital_bound.py).

    python benchmarks/hospital_orders.py [--seeds N] [--world W] [--jobs J]

Results come back in task order, so they do not depend on --jobs. Exit status is always 0.
"""
from __future__ import annotations

import argparse
import itertools
import multiprocessing
import statistics
from pathlib import Path

from emc.app import run_trial
from emc.config import load_config
from sim.world import load_world
from sim.hospital_bound import hospital_bound

ROOT = Path(__file__).resolve().parent.parent
STANDSTILL_LIMIT = 30.0  # s: the 2019 rules' limit on standing still


def run_one(task: tuple[str, tuple[int, ...], int]) -> dict:
    path, order, seed = task
    world = load_world(path, "hospital")
    report = run_trial("hospital", world, seed, load_config(), list(order)).report
    bound = hospital_bound(world, list(order))["bound_s"]
    return {"order": order, "seed": seed, "bound_s": bound, **report}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=str(ROOT / "maps" / "hospital_2019.json"))
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    cabinets = range(len(load_world(args.world, "hospital").map.cabinets))
    tasks = [(args.world, order, seed) for order in itertools.permutations(cabinets) for seed in range(args.seeds)]
    with multiprocessing.Pool(args.jobs) as pool:
        rows = pool.map(run_one, tasks)
    for r in rows:
        print(f"  order {'-'.join(map(str, r['order']))} seed {r['seed']}: {r['reason']:<9} "
              f"t={r['sim_time_s']:6.1f} s  bound={r['bound_s']:5.1f} s  ratio={r['sim_time_s'] / r['bound_s']:.2f}  "
              f"collisions={r['collisions']}  longest standstill={r['max_standstill_s']:.1f} s", flush=True)
    won = [r for r in rows if r["success"]]
    ratios = sorted(r["sim_time_s"] / r["bound_s"] for r in won)
    print(f"hospital {Path(args.world).name}: {len(rows)} runs (every order of {len(cabinets)} cabinets x "
          f"{args.seeds} seeds): {len(won)} won, {sum(r['collisions'] for r in rows)} collisions, "
          f"{sum(r['max_standstill_s'] > STANDSTILL_LIMIT for r in rows)} runs with a standstill over 30 s")
    if ratios:
        print(f"  time / bound (won): median {statistics.median(ratios):.2f}, worst {ratios[-1]:.2f}; "
              f"longest standstill {max(r['max_standstill_s'] for r in rows):.1f} s")


if __name__ == "__main__":
    main()
