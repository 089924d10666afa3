"""Campaign throughput: runs per minute per core, the local process pool against a Dask
cluster (a scheduler and the same number of worker processes on loopback) on the same
machine and the same runs, and whether both gave the same per-run results.

    python benchmarks/campaign_throughput.py [--escape 10] [--hospital 4] [--workers 2] [--repeats 1]

Each repeat runs the pool, then Dask (distributed's LocalCluster with processes, started
before the clock runs: a cluster's start-up is paid once per campaign, not per run). Prints
the wall time of each, the medians and worst over the repeats, and runs/min/core. A run's
cost grows with its world: an escape room takes 1-3 s, a generated hospital 5-20 s on one core
(the map's size and the route), so the mix sets the rate.
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from emc.campaign.__main__ import run_campaign
from emc.campaign.runs import plan, simulated


def _timed(specs, out: Path, workers: int, scheduler: str | None) -> tuple[float, list[dict]]:
    started = time.perf_counter()
    records = run_campaign(specs, out, workers=workers, scheduler=scheduler)
    return time.perf_counter() - started, records


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--escape", type=int, default=10)
    p.add_argument("--hospital", type=int, default=4)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--repeats", type=int, default=1)
    args = p.parse_args()
    from distributed import LocalCluster

    specs = plan(args.escape, args.hospital, [])
    n, cores = len(specs), args.workers
    walls: dict[str, list[float]] = {"process pool": [], "dask": []}
    same = True
    with tempfile.TemporaryDirectory() as tmp, \
            LocalCluster(n_workers=cores, threads_per_worker=1, processes=True, host="127.0.0.1",
                         scheduler_port=0, dashboard_address=None) as cluster:
        for k in range(args.repeats):
            pool_s, pool = _timed(specs, Path(tmp) / f"pool{k}", cores, None)
            dask_s, dask = _timed(specs, Path(tmp) / f"dask{k}", cores, cluster.scheduler_address)
            walls["process pool"].append(pool_s)
            walls["dask"].append(dask_s)
            same &= [simulated(r) for r in pool] == [simulated(r) for r in dask]
            print(f"repeat {k + 1}: process pool {pool_s:.1f} s, dask {dask_s:.1f} s", flush=True)
    print(f"\n{n} runs ({args.escape} escape, {args.hospital} hospital) on {cores} workers, "
          f"{args.repeats} repeat(s)")
    for name, times in walls.items():
        median, worst = statistics.median(times), max(times)
        print(f"  {name:<13} median {median:6.1f} s, worst {worst:6.1f} s: "
              f"{n / (median / 60) / cores:5.2f} runs/min/core (median), {n / (worst / 60) / cores:5.2f} (worst)")
    print(f"  same per-run results on both: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
