"""Median time of one simulation step on maps/hospital_2019.json.

One step is one control tick of simulated time (50 ms at the default 20 Hz): the
physics sub-steps (pymunk, people walking, the judge), one laser scan of the world's
beams (1000 by default) and the odometry. The robot drives a slow circle so that
nothing is cached by standing still.

    python benchmarks/sim_step.py [--world W] [--steps N] [--repeats R]
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from emc.config import load_config
from sim.world import load_world
from sim.simulator import Simulator

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=str(ROOT / "maps" / "hospital_2019.json"))
    parser.add_argument("--steps", type=int, default=400, help="steps per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    config = load_config()
    world = load_world(args.world, "hospital")
    tick = 1.0 / config.loop.rate_hz
    medians = []
    for repeat in range(args.repeats):
        sim = Simulator(world, seed=repeat)
        times = []
        for _ in range(args.steps):
            sim.send_base_reference(0.1, 0.0, 0.3)
            t0 = time.perf_counter()
            sim.clock.sleep_until(sim.time + tick)
            sim.read_laser_data()
            sim.read_odometry_data()
            times.append(time.perf_counter() - t0)
            if sim.ended:
                break
        medians.append(statistics.median(times))
    substeps = round(tick / sim.settings.physics_dt)
    print(f"world {Path(args.world).name}: {world.scenario.laser.beams} beams, "
          f"{substeps} physics sub-steps per {tick * 1000:.0f} ms step")
    print(f"median time of one simulation step: {statistics.median(medians) * 1000:.3f} ms "
          f"(medians of {args.repeats} runs of {args.steps} steps: "
          f"{', '.join(f'{m * 1000:.3f}' for m in medians)} ms)")


if __name__ == "__main__":
    main()
