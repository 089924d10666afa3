"""How long the physical bounds take to compute (sim/bound.py, sim/hospital_bound.py).

Worlds: maps/escape_2019.json (escape bound), maps/hospital_2019.json (cabinets 0 1 3), a
generated 30 m x 15 m hospital (sim/hospital_gen.py, its own cabinet order), and a 30 m x
15 m hall with 1000 faces: its four walls, four cabinets against them and a jittered grid
of 0.2 m square pillars (`pillar_hall`, the same hall for the same seed). The hall's route
visits all four cabinets, one near each wall, so it crosses the whole map. Each bound is
computed a few times; the median and the worst call are printed with the bound itself.

    python benchmarks/bound.py [--calls N] [--seed S]
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from sim.world import World, load_world, parse_world
from sim.bound import escape_bound
from sim.hospital_bound import hospital_bound, hospital_obstacles
from sim.hospital_gen import generate_hospital

ROOT = Path(__file__).resolve().parent.parent
CALLS = 5
HALL_SIZE = (30.0, 15.0)     # m
HALL_FACES = 1000            # wall faces, cabinet edges included
PILLAR_SIDE = 0.2            # m, a 0.2 m block of wall
PILLAR_JITTER = 0.3          # m each way from the grid point
KEEP_CLEAR = 0.8             # m of floor kept free round the start area and in front of each cabinet
CABINET_SIDE = 0.4           # m, as in 2019
START_AREA = ((1.0, 1.0), (2.0, 2.0))  # its lower-left and upper-right corners


def _cabinets(width: float, height: float) -> list[list[tuple[float, float]]]:
    """Four cabinets against the walls, each as its corners with the front (facing into the
    hall) first: mid east wall, mid north wall, two thirds along the south wall, three
    quarters up the west wall (spread so that the route crosses the hall every way)."""
    s = CABINET_SIDE
    return [
        [(width - s, height / 2 + s / 2), (width - s, height / 2 - s / 2), (width, height / 2 - s / 2), (width, height / 2 + s / 2)],
        [(width / 2 - s / 2, height - s), (width / 2 + s / 2, height - s), (width / 2 + s / 2, height), (width / 2 - s / 2, height)],
        [(2 * width / 3 + s / 2, s), (2 * width / 3 - s / 2, s), (2 * width / 3 - s / 2, 0.0), (2 * width / 3 + s / 2, 0.0)],
        [(s, 3 * height / 4 - s / 2), (s, 3 * height / 4 + s / 2), (0.0, 3 * height / 4 + s / 2), (0.0, 3 * height / 4 - s / 2)],
    ]


def pillar_hall(seed: int, size: tuple[float, float] = HALL_SIZE, faces: int = HALL_FACES) -> dict:
    """A hospital world dict: a hall of `size` with four cabinets and as many 0.2 m pillars
    (4 faces each) on a jittered grid as make about `faces` faces, none near the start area
    or in front of a cabinet."""
    rng = np.random.default_rng(seed)
    width, height = size
    cabinets = _cabinets(width, height)
    wanted = (faces - 4 - 4 * len(cabinets)) // 4
    keep_out = [np.array(START_AREA)]
    for corners in cabinets:
        c = np.array(corners)
        keep_out.append(np.array([c.min(axis=0), c.max(axis=0)]))
    cols = int(round(np.sqrt(wanted * width / height))) + 1
    rows = int(np.ceil(wanted / cols)) + 1
    xs, ys = np.meshgrid((np.arange(cols) + 0.5) * width / cols, (np.arange(rows) + 0.5) * height / rows)
    centres = np.column_stack((xs.ravel(), ys.ravel()))
    centres += rng.uniform(-PILLAR_JITTER, PILLAR_JITTER, centres.shape)
    clear = np.ones(len(centres), dtype=bool)
    for lo, hi in keep_out:
        clear &= ~np.all((centres > lo - KEEP_CLEAR) & (centres < hi + KEEP_CLEAR), axis=1)
    centres = centres[clear][:wanted]

    points: list[tuple[float, float]] = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    walls = [[0, 1], [1, 2], [2, 3], [3, 0]]
    half = PILLAR_SIDE / 2
    for cx, cy in centres:
        k = len(points)
        points += [(cx - half, cy - half), (cx + half, cy - half), (cx + half, cy + half), (cx - half, cy + half)]
        walls += [[k, k + 1], [k + 1, k + 2], [k + 2, k + 3], [k + 3, k]]
    cabinet_segments = []
    for corners in cabinets:
        k = len(points)
        points += corners
        cabinet_segments.append([[k + i, k + (i + 1) % 4] for i in range(4)])
    k = len(points)
    (x0, y0), (x1, y1) = START_AREA
    points += [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    return {"_comment": f"benchmarks/bound.py pillar hall, seed {seed}",
            "points": [{"x": float(x), "y": float(y)} for x, y in points], "walls": walls,
            "cabinets": cabinet_segments, "start_area": [[k + i, k + (i + 1) % 4] for i in range(4)],
            "scenario": {"start": {"x": (x0 + x1) / 2, "y": (y0 + y1) / 2, "a": 0.0}}}


def _time(call, calls: int) -> tuple[dict, list[float]]:
    times, result = [], None
    for _ in range(calls):
        started = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - started)
    return result, times


def _report(name: str, world: World, result: dict, times: list[float]) -> None:
    faces = len(hospital_obstacles(world)) if world.challenge == "hospital" else len(world.map.walls)
    print(f"{name}: {faces} faces, bound {result['bound_s']:.2f} s ({result['path_length_m']:.2f} m), "
          f"computed in median {statistics.median(times) * 1000:.0f} ms, worst {max(times) * 1000:.0f} ms "
          f"({len(times)} calls)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=CALLS, help=f"calls per bound (default {CALLS})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the generated hospital and the pillar hall (default 0)")
    args = parser.parse_args()
    if args.calls < 1:
        parser.error(f"--calls {args.calls}: must be at least 1")

    escape = load_world(ROOT / "maps" / "escape_2019.json", "escape")
    _report("escape_2019", escape, *_time(lambda: escape_bound(escape), args.calls))
    hospital = load_world(ROOT / "maps" / "hospital_2019.json", "hospital")
    _report("hospital_2019 [0, 1, 3]", hospital, *_time(lambda: hospital_bound(hospital, [0, 1, 3]), args.calls))
    data = generate_hospital(args.seed, width=HALL_SIZE[0], height=HALL_SIZE[1])
    generated = parse_world(data, f"hospital_gen {args.seed}", "hospital")
    order = data["_cabinet_order"]
    _report(f"hospital_gen {args.seed} {HALL_SIZE[0]:g} x {HALL_SIZE[1]:g} m {order}", generated,
            *_time(lambda: hospital_bound(generated, order), args.calls))
    hall = parse_world(pillar_hall(args.seed), f"pillar hall {args.seed}", "hospital")
    _report(f"pillar hall {HALL_SIZE[0]:g} x {HALL_SIZE[1]:g} m [0, 1, 2, 3]", hall,
            *_time(lambda: hospital_bound(hall, [0, 1, 2, 3]), args.calls))


if __name__ == "__main__":
    main()
