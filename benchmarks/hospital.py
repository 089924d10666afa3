"""The hospital against its physical bound, the first fit, and the whole stack's speed.

For maps/hospital_2019.json (default scenario: door 3 shut, a box, a person in the
hallway) and cabinets 0 1 3, seeds 0..N-1: the run time against the physical bound (the
shortest collision-free route through the cabinets in order at PICO's top speed, 0.5 m/s
on each axis = 0.71 m/s: sim/hospital_bound.py), the simulated time until the first fit, the
localisation errors, and the real-time factor (simulated seconds per wall second).

    python benchmarks/hospital.py [--seeds N] [--world W] [--cabinets 0 1 3]
"""
from __future__ import annotations

import argparse
import math
import statistics
from pathlib import Path

from emc.app import run_trial
from emc.config import load_config
from sim.world import load_world
from sim.bound import PICO_TOP_SPEED
from sim.hospital_bound import hospital_bound

ROOT = Path(__file__).resolve().parent.parent


def _seconds(t) -> str:
    return "never" if t is None else f"{t:.2f} s"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=str(ROOT / "maps" / "hospital_2019.json"))
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--cabinets", type=int, nargs="+", default=[0, 1, 3])
    args = parser.parse_args()
    config = load_config()
    world = load_world(args.world, "hospital")
    bound = hospital_bound(world, args.cabinets)
    rows = []
    for seed in range(args.seeds):
        trial = run_trial("hospital", world, seed, config, args.cabinets)
        r = trial.report
        loc = r["localization"]
        rows.append((seed, r, trial.model.fit_time))
        print(f"  seed {seed}: {r['reason']:<8} t={r['sim_time_s']:6.1f} s  ratio={r['sim_time_s'] / bound['bound_s']:.2f}  "
              f"collisions={r['collisions']}  visited={r['visited']}  fit at t={_seconds(trial.model.fit_time)}  "
              f"loc mean {(loc['mean_pos_err_m'] or math.nan) * 100:.1f} cm / "
              f"{math.degrees(loc['mean_heading_err_rad'] or math.nan):.2f} deg, max "
              f"{(loc['max_pos_err_m'] or math.nan) * 100:.1f} cm / {math.degrees(loc['max_heading_err_rad'] or math.nan):.2f} deg  "
              f"rtf={r['sim_time_s'] / r['wall_time_s']:.0f}x", flush=True)
    won = [r for _, r, _ in rows if r["success"]]
    print(f"hospital {Path(args.world).name}, cabinets {args.cabinets}, {args.seeds} seeds: "
          f"{len(won)} won, {sum(r['collisions'] for _, r, _ in rows)} collisions")
    print(f"  physical bound {bound['bound_s']:.1f} s ({bound['path_length_m']:.2f} m at {PICO_TOP_SPEED:.4f} m/s; "
          f"turning while driving costs nothing)")
    if won:
        times = [r["sim_time_s"] for r in won]
        print(f"  run time (won): median {statistics.median(times):.1f} s = "
              f"{statistics.median(times) / bound['bound_s']:.2f} x the bound (target <= 1.5)")
    fits = [f for _, _, f in rows if f is not None]
    if fits:
        print(f"  first fit: median at t = {statistics.median(fits):.2f} s simulated (every seed fitted: "
              f"{len(fits) == len(rows)})")
    locs = [r["localization"] for _, r, _ in rows if r["localization"]["ticks"]]
    if locs:
        print(f"  localisation over all runs: mean {statistics.mean(l['mean_pos_err_m'] for l in locs) * 100:.2f} cm / "
              f"{math.degrees(statistics.mean(l['mean_heading_err_rad'] for l in locs)):.2f} deg, worst max "
              f"{max(l['max_pos_err_m'] for l in locs) * 100:.1f} cm / "
              f"{math.degrees(max(l['max_heading_err_rad'] for l in locs)):.2f} deg")
    rtf = [r["sim_time_s"] / r["wall_time_s"] for _, r, _ in rows]
    print(f"  real-time factor of the whole stack: median {statistics.median(rtf):.1f}x "
          f"(the target: >= 2x IR-SIM's bare simulator on the 2019 map, benchmarks/scale.py)")


if __name__ == "__main__":
    main()
