"""Fault campaign: hospital runs, each with one or two random faults the robot must survive.

Run k takes a world in turn from the generated hospitals (seeds 0, 1, 2, ...) and, every
fifth run, the 2019 map's variants (sim/variants.py, cabinets 0 1 3), draws one or two faults
for it with sim/fault_gen.random_faults (fault seed k) and runs it whole (emc.app.run_trial,
simulator seed k). Per run one line: the world, the faults, won or not, why it ended,
collisions, time over the physical bound of the world without faults (sim/hospital_bound.py),
the worst localisation error and the longest standstill. Then the totals: won, losses by
reason and by fault kind, collisions, time / bound of the won runs.

    python benchmarks/faults.py [--runs N] [--jobs J] [--kinds KIND,...] [--save-failures DIR]

Results come back in task order, so they do not depend on --jobs. Each failing world written
by --save-failures (its faults included) re-runs with the command printed beside it,
`python -m emc.hospital ORDER... --world FILE --seed S`. Exit status is always 0: it prints.
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import statistics
import sys
import time
import traceback
from collections import Counter
from pathlib import Path

import numpy as np

from emc.app import run_trial
from emc.config import load_config
from sim.fault_gen import ALL_KINDS, random_faults, with_faults
from sim.hospital_bound import hospital_bound
from sim.hospital_gen import generate_hospital
from sim.variants import hospital_2019_variants
from sim.world import parse_world

VARIANT_EVERY = 5              # every fifth run is a 2019 variant
ORDER_2019 = [0, 1, 3]
STANDSTILL_LIMIT = 30.0        # s: the course's limit on standing still

_CONFIG = None
_VARIANTS: dict | None = None


def tasks(runs: int, kinds: tuple[str, ...]) -> list[dict]:
    """The runs in the order they are reported: world, fault seed (= simulator seed), how many faults."""
    names = list(hospital_2019_variants())
    out = []
    for k in range(runs):
        if k % VARIANT_EVERY == VARIANT_EVERY - 1:
            world = names[(k // VARIANT_EVERY) % len(names)]
        else:
            world = f"seed {k - k // VARIANT_EVERY}"
        count = 1 + int(np.random.default_rng([k, 7]).random() < 0.5)
        out.append({"run": k, "world": world, "seed": k, "kinds": kinds, "count": min(count, len(kinds))})
    return out


def world_and_order(name: str) -> tuple[dict, list[int]]:
    global _VARIANTS
    if name.startswith("seed "):
        data = generate_hospital(int(name.split()[1]))
        return data, list(data["_cabinet_order"])
    if _VARIANTS is None:
        _VARIANTS = hospital_2019_variants()
    return _VARIANTS[name], list(ORDER_2019)


def faulted_world(task: dict) -> tuple[dict, list[int], dict]:
    """The world file of one run, faults included, its order and the bound without faults."""
    data, order = world_and_order(task["world"])
    bound = hospital_bound(parse_world(data, task["world"], "hospital"), order)
    faults = random_faults(data, order, task["seed"], task["kinds"], task["count"], bound=bound)
    return {**with_faults(data, faults), "_cabinet_order": order}, order, bound


def run_one(task: dict) -> dict:
    """One trial. Never raises: a harness failure is reported as aborted."""
    global _CONFIG
    if _CONFIG is None:  # once per worker process
        _CONFIG = load_config()
    out = dict(task, kinds_placed=[], described=[], starts=[], bound_s=math.nan)
    try:
        data, order, bound = faulted_world(task)
        f = data["scenario"]["faults"]
        out.update(order=order, bound_s=bound["bound_s"], kinds_placed=f["_kinds"], described=f["_described"],
                   starts=f["_starts"])
        trial = run_trial("hospital", parse_world(data, task["world"], "hospital"), task["seed"], _CONFIG, order)
        rep = trial.report
        out.update({k: rep[k] for k in ("success", "reason", "sim_time_s", "wall_time_s", "collisions",
                                        "max_standstill_s", "visited", "message")})
        out["loc_max"] = rep["localization"]["max_pos_err_m"]
        out["spoken_last"] = rep["spoken"][-1] if rep["spoken"] else None
        if trial.error is not None:
            out["error"] = "".join(traceback.format_exception_only(trial.error)).strip()
    except Exception as exc:  # the harness itself failed on this world: count it, keep going
        out.update(success=False, reason="aborted", sim_time_s=0.0, wall_time_s=0.0, collisions=0,
                   max_standstill_s=0.0, visited=[], message="", loc_max=None,
                   error="".join(traceback.format_exception_only(exc)).strip())
    out["ratio"] = out["sim_time_s"] / out["bound_s"] if out["success"] and out["bound_s"] > 0 else math.inf
    return out


def run_line(r: dict) -> str:
    ratio = f"{r['ratio']:4.2f}" if math.isfinite(r["ratio"]) else "   -"
    loc = "   -   " if r["loc_max"] is None else f"{r['loc_max'] * 100:5.1f} cm"
    line = (f"  {r['run']:3d} {r['world']:<16} {'WON ' if r['success'] else 'LOST'} {r['reason']:<9} "
            f"coll={r['collisions']} t={r['sim_time_s']:6.1f} s time/bound={ratio} loc max {loc} "
            f"standstill {r['max_standstill_s']:4.1f} s | " + "; ".join(r["described"]))
    if not r["success"]:
        line += f"\n        visited {r.get('visited')} of {r.get('order')}; robot: {r.get('message', '')[:160]!r}"
    if "error" in r:
        line += f"\n        error: {r['error']}"
    return line


def _begun(r: dict, kind: str) -> bool:
    """The run's fault of this kind had begun when the run ended (else it cannot be the cause)."""
    return r["starts"][r["kinds_placed"].index(kind)] <= r["sim_time_s"]


def _pct(values: list[float], q: float) -> float:
    return values[min(len(values) - 1, int(q * len(values)))]


def summary(results: list[dict]) -> list[str]:
    won = [r for r in results if r["success"]]
    lost = [r for r in results if not r["success"]]
    hit = [r for r in results if r["collisions"] > 0]
    lines = [f"won {len(won)}/{len(results)} ({100.0 * len(won) / max(1, len(results)):.0f} %), "
             f"collisions {sum(r['collisions'] for r in results)} (in {len(hit)} runs)"]
    by_reason = Counter(r["reason"] for r in lost)
    lines.append("  losses by reason: " + (", ".join(f"{k} {v}" for k, v in by_reason.most_common()) or "none"))
    parts = []
    for kind in ALL_KINDS:
        with_kind = [r for r in results if kind in r["kinds_placed"]]
        if with_kind:
            lost_to = [r for r in with_kind if not r["success"] and _begun(r, kind)]
            parts.append(f"{kind} {len(lost_to)}/{len(with_kind)}")
    lines.append("  losses by fault kind (lost with that fault begun before the end / runs with it): "
                 + ", ".join(parts))
    ratios = sorted(r["ratio"] for r in won)
    if ratios:
        lines.append(f"  time / bound (won): median {statistics.median(ratios):.2f}, "
                     f"p90 {_pct(ratios, 0.9):.2f}, worst {ratios[-1]:.2f}")
    stand = [r["max_standstill_s"] for r in results]
    locs = [r["loc_max"] for r in results if r["loc_max"] is not None]
    lines.append(f"  longest standstill: max {max(stand, default=0.0):.1f} s, "
                 f"runs over {STANDSTILL_LIMIT:.0f} s: {sum(s > STANDSTILL_LIMIT for s in stand)}")
    if locs:
        lines.append(f"  localisation max error: median {statistics.median(locs) * 100:.1f} cm, "
                     f"worst {max(locs) * 100:.1f} cm")
    return lines


def save_failures(results: list[dict], folder: Path) -> list[str]:
    """Every lost run's world (faults included) as a JSON file, with the command that re-runs it."""
    folder.mkdir(parents=True, exist_ok=True)
    lines = []
    for r in results:
        if r["success"]:
            continue
        data, order, _ = faulted_world(r)
        path = folder / f"run{r['run']:03d}_{r['world'].replace(' ', '')}.json"
        path.write_text(json.dumps(data, indent=1) + "\n")
        lines.append(f"  {r['reason']:<9} python -m emc.hospital {' '.join(map(str, order))} "
                     f"--world {path} --seed {r['seed']}")
    return lines


def _kinds(text: str) -> tuple[str, ...]:
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in kinds if k not in ALL_KINDS]
    if bad or not kinds:
        raise argparse.ArgumentTypeError(f"unknown fault kinds {bad} (known: {', '.join(ALL_KINDS)})")
    return kinds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100, help="number of runs (default 100)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--kinds", type=_kinds, default=ALL_KINDS,
                        help=f"comma-separated fault kinds to draw from (default all: {','.join(ALL_KINDS)})")
    parser.add_argument("--save-failures", metavar="DIR", help="write every lost run's world file here")
    args = parser.parse_args(argv)
    todo = tasks(max(0, args.runs), args.kinds)
    started = time.perf_counter()
    print(f"fault campaign: {len(todo)} runs, kinds {', '.join(args.kinds)}, {args.jobs} jobs", flush=True)
    results = []

    def collect(stream) -> None:
        for r in stream:
            results.append(r)
            print(run_line(r), flush=True)

    if args.jobs <= 1:
        collect(map(run_one, todo))
    else:
        # imap keeps task order, so the output is the same for any number of jobs
        with multiprocessing.Pool(args.jobs) as pool:
            collect(pool.imap(run_one, todo, chunksize=1))
    print(f"{len(todo)} runs in {time.perf_counter() - started:.0f} s wall")
    for line in summary(results):
        print(line)
    if args.save_failures:
        lines = save_failures(results, Path(args.save_failures))
        print(f"failing worlds: {len(lines)} written to {args.save_failures}")
        for line in lines:
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
