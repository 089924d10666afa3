"""Hospitals the stack never saw: generated ones of every size, and the 2019 map's variants.

For each world: won or not, collisions, the run time against the physical bound (the
shortest route through the cabinets in order at PICO's top speed, 0.71 m/s:
sim/hospital_bound.py), the worst localisation error, the exhaustive pose searches
(one is the first fit; more mean tracking was lost), door requests, and the real-time
factor. Then the totals the course-map issue asks for.

    python benchmarks/hospitals.py [--seeds 0-49] [--variants] [--no-generated] [--heightmap SEED...]
                                   [--profile ideal|pico] [--jobs J]

`--profile pico` runs every world with the realism profile (the real PICO's laser and
odometry, docs/world-format.md). `--jobs J` runs J worlds at a time (rows come back in order).

`--heightmap SEED` also runs that generated hospital imported from its heightmap form (as
`python -m emc.map import` would), beside its JSON.
"""
from __future__ import annotations

import argparse
import multiprocessing
import statistics
import sys
import tempfile

from emc.app import run_trial
from emc.config import load_config
from sim.world import parse_world
from sim.hospital_bound import hospital_bound
from emc.map.twin import heightmap_twin
from sim.hospital_gen import generate_hospital
from sim.variants import hospital_2019_variants


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def _size(world: dict) -> str:
    xs = [p["x"] for p in world["points"]]
    ys = [p["y"] for p in world["points"]]
    return f"{max(xs) - min(xs):4.1f} x {max(ys) - min(ys):4.1f} m"


def run_one(name: str, data: dict, order: list[int], config, profile: str | None = None) -> dict:
    world = parse_world(data, name, "hospital", profile=profile)
    trial = run_trial("hospital", world, 0, config, order)
    r = trial.report
    bound = hospital_bound(world, order)["bound_s"]
    loc = r["localization"]
    row = {"name": name, "faces": len(data["walls"]), "size": _size(data), "won": r["success"],
           "reason": r["reason"], "collisions": r["collisions"], "time": r["sim_time_s"], "bound": bound,
           "ratio": r["sim_time_s"] / bound, "loc_max": loc["max_pos_err_m"], "searches": trial.model.fit_searches,
           "rtf": r["sim_time_s"] / max(r["wall_time_s"], 1e-9), "doors": len(r.get("door_requests", [])),
           "message": trial.model.message}
    return row


def print_row(row: dict) -> None:
    loc_cm = "-" if row["loc_max"] is None else f"{row['loc_max'] * 100:.1f} cm"
    print(f"  {row['name']:<18} {row['faces']:5d} faces {row['size']}  {row['reason']:<8} t={row['time']:6.1f} s  "
          f"ratio={row['ratio']:.2f}  coll={row['collisions']}  loc max {loc_cm}  searches={row['searches']}  "
          f"door requests={row['doors']}  rtf={row['rtf']:.0f}x"
          + ("" if row["won"] else f"  [{row['message'][:120]}]"), flush=True)


def _run_task(task: tuple) -> dict:
    name, data, order, profile = task
    return run_one(name, data, order, load_config(), profile)


def run_all(tasks: list[tuple], jobs: int) -> list[dict]:
    """Every (name, data, order, profile) run, rows printed and returned in task order."""
    rows = []
    if jobs > 1:
        with multiprocessing.Pool(jobs) as pool:
            for row in pool.imap(_run_task, tasks):
                print_row(row)
                rows.append(row)
    else:
        for task in tasks:
            rows.append(_run_task(task))
            print_row(rows[-1])
    return rows


def summary(label: str, rows: list[dict]) -> None:
    if not rows:
        return
    won = [r for r in rows if r["won"]]
    ratios = sorted(r["ratio"] for r in won)
    locs = [r["loc_max"] for r in rows if r["loc_max"] is not None]
    print(f"{label}: {len(won)}/{len(rows)} won, {sum(r['collisions'] for r in rows)} collisions")
    if ratios:
        print(f"  time / bound (won): median {statistics.median(ratios):.2f}, "
              f"90th percentile {ratios[min(len(ratios) - 1, int(0.9 * len(ratios)))]:.2f}, worst {ratios[-1]:.2f}")
    if locs:
        print(f"  localisation max error: median {statistics.median(locs) * 100:.1f} cm, worst {max(locs) * 100:.1f} cm")
    print(f"  exhaustive searches per run: median {statistics.median(r['searches'] for r in rows):.0f}, "
          f"worst {max(r['searches'] for r in rows)}")
    print(f"  real-time factor: median {statistics.median(r['rtf'] for r in rows):.1f}x, "
          f"slowest {min(r['rtf'] for r in rows):.1f}x")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-49", help="generated hospitals, e.g. 0-49 or 0,3,7 (default 0-49)")
    parser.add_argument("--no-generated", action="store_true")
    parser.add_argument("--variants", action="store_true", help="also the 2019 map's variants")
    parser.add_argument("--heightmap", type=int, nargs="*", default=[], help="seeds also run from their heightmap")
    parser.add_argument("--profile", choices=("ideal", "pico"), default=None, help="realism profile of every run")
    parser.add_argument("--jobs", type=int, default=1, help="worlds run at a time")
    args = parser.parse_args()
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    config = load_config()
    print(f"profile: {args.profile or 'as each world says (ideal)'}")
    if args.variants:
        print("the 2019 hospital and its variants (cabinets 0 1 3):")
        summary("2019 variants", run_all([(name, data, [0, 1, 3], args.profile)
                                          for name, data in hospital_2019_variants().items()], args.jobs))
    if not args.no_generated:
        print("generated hospitals:")
        tasks = []
        for seed in _seeds(args.seeds):
            data = generate_hospital(seed)
            tasks.append((f"seed {seed}", data, data["_cabinet_order"], args.profile))
        summary("generated hospitals", run_all(tasks, args.jobs))
    if args.heightmap:
        print("generated hospitals imported from their heightmaps:")
        with tempfile.TemporaryDirectory() as tmp:
            rows = []
            for seed in args.heightmap:
                data = generate_hospital(seed)
                rows.append(run_one(f"seed {seed} json", data, data["_cabinet_order"], config, args.profile))
                print_row(rows[-1])
                twin, order = heightmap_twin(data, data["_cabinet_order"], tmp, f"h{seed}")
                rows.append(run_one(f"seed {seed} heightmap", twin, order, config, args.profile))
                print_row(rows[-1])
        summary("JSON and heightmap twins", rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
