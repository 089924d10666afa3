"""The worst tick: how long each tick of the stack computes, block by block, and when.

On the robot a tick that computes longer than the 50 ms period is driven blind at the last
command. For each world this runs a whole headless trial, times every block's `step` on the
wall clock in every tick, and prints the loop's tick_ms (median, p99, max, as the report
gives it), each block's median/p99/max, and the slowest ticks with the task's phase and
what took the time. With `--charged` the scenario's `compute` is "charged" (the simulated
world moves on while the stack computes, as on the robot; not deterministic), and
`--profile pico` runs the realism profile.

    python benchmarks/ticks.py [--charged] [--profile ideal|pico] [--worst N] [--generated SEED ...]

Worlds: maps/hospital_2019.json (0 1 3), maps/escape_2019.json, and generated hospitals
(default seed 3, 27 x 13 m). Exit status 0 (it prints); 2 on bad options.
"""
from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path

import numpy as np

from emc import stack
from emc.app import run_trial
from emc.config import load_config
from sim.hospital_gen import generate_hospital
from sim.world import parse_world

ROOT = Path(__file__).resolve().parent.parent
PERIOD_MS = 50.0                      # the 20 Hz loop's period
PERCENTILE = 99


class TimedBlock:
    """A block whose every step is timed, tick by tick."""

    def __init__(self, block, ticks: dict):
        self.block, self.ticks, self.name = block, ticks, type(block).__name__

    def step(self, world) -> None:
        started = time.perf_counter()
        self.block.step(world)
        entry = self.ticks.setdefault(world.tick, {"phase": world.phase, "t": world.time})
        entry[self.name] = (time.perf_counter() - started) * 1000.0


def run_timed(name: str, data: dict, challenge: str, order: list[int], config) -> tuple[dict, dict]:
    ticks: dict[int, dict] = {}
    build = stack.build_blocks

    def timed_blocks(which, cfg):
        return [TimedBlock(b, ticks) for b in build(which, cfg)]

    stack.build_blocks = timed_blocks
    try:
        trial = run_trial(challenge, parse_world(data, name, challenge), 0, config, order)
    finally:
        stack.build_blocks = build
    return trial.report, ticks


def _stats(values: list[float]) -> str:
    v = np.asarray(values)
    return f"median {np.median(v):6.2f}  p99 {np.percentile(v, PERCENTILE):6.2f}  max {v.max():7.2f} ms"


def report(name: str, result: dict, ticks: dict, worst: int) -> None:
    tm = result["tick_ms"]
    over = sum(1 for entry in ticks.values()
               if sum(v for k, v in entry.items() if k not in ("phase", "t")) > PERIOD_MS)
    print(f"{name}: {result['reason']} in {result['sim_time_s']:.1f} s, {result['ticks']} ticks; tick_ms median "
          f"{tm['median']:.2f}, p99 {tm['p99']:.2f}, max {tm['max']:.2f} ms; {over} ticks over the {PERIOD_MS:.0f} ms period")
    blocks = sorted({k for entry in ticks.values() for k in entry if k not in ("phase", "t")})
    for block in blocks:
        print(f"  {block:<22} {_stats([e[block] for e in ticks.values() if block in e])}")
    totals = sorted(ticks.items(), key=lambda kv: -sum(v for k, v in kv[1].items() if k not in ("phase", "t")))
    print(f"  slowest {worst} ticks:")
    for tick, entry in totals[:worst]:
        parts = ", ".join(f"{k} {v:.1f}" for k, v in entry.items() if k not in ("phase", "t") and v >= 1.0)
        total = sum(v for k, v in entry.items() if k not in ("phase", "t"))
        print(f"    tick {tick:5d} t={entry['t']:6.2f} s  phase {entry['phase']:<12} {total:7.1f} ms  ({parts})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--charged", action="store_true", help='scenario.compute = "charged"')
    parser.add_argument("--profile", choices=("ideal", "pico"), default="ideal")
    parser.add_argument("--worst", type=int, default=5, help="slowest ticks listed per world")
    parser.add_argument("--generated", type=int, nargs="*", default=[3], help="generated hospital seeds")
    args = parser.parse_args()
    if args.worst < 0 or any(s < 0 for s in args.generated):
        parser.error("--worst and seeds must not be negative")
    config = load_config()
    worlds = [("hospital_2019", json.loads((ROOT / "maps/hospital_2019.json").read_text()), "hospital", [0, 1, 3]),
              ("escape_2019", json.loads((ROOT / "maps/escape_2019.json").read_text()), "escape", [])]
    for seed in args.generated:
        data = generate_hospital(seed)
        worlds.append((f"generated_{seed}", data, "hospital", list(data["_cabinet_order"])))
    print(f"compute {'charged' if args.charged else 'free'}, profile {args.profile}")
    for name, data, challenge, order in worlds:
        data = copy.deepcopy(data)
        scenario = data.setdefault("scenario", {})
        scenario["profile"] = args.profile
        if args.charged:
            scenario["compute"] = "charged"
        result, ticks = run_timed(name, data, challenge, order, config)
        report(name, result, ticks, args.worst)
    return 0


if __name__ == "__main__":
    sys.exit(main())
