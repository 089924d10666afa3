"""Random hospitals like the course's later maps (2020 on): rooms off hallways, thick
walls, doorways, furniture, cabinets. `generate_hospital(seed)` draws one world as a
world-file dict (the contract of shared/reference/world-format.md), the same dict for the
same arguments; `render_heightmap` gives its course-simulator heightmap (sim/heightmap.py).

How a hospital is drawn:

- its longer side is 10-30 m, spread over the range by the seed itself (the golden-ratio
  sequence, so that any run of seeds such as 0-49 covers it evenly), the other side a
  drawn share of it (SHORT_SHARE, at least SHORT_MIN); either may be given instead;
- the floor plan (sim/hospital_layout.py: hallways, 4-12 rooms, doorways, which doorways
  are closed and which are request doors) and what stands on it (sim/hospital_furnish.py:
  start area, cabinets, furniture, objects, people) are drawn on a 0.05 m grid in the
  plan's own frame (its long side along x), which is then mirrored and, when the world
  is taller than wide, has its axes swapped;
- the walls are the outline of the union of the wall cells, furniture included
  (sim/grid_outline.py), plus each plant's own outline; every coordinate is on the grid,
  the building's outer corner at (ORIGIN, ORIGIN);
- the world is checked on a raster (sim/hospital_check.py): the start must reach every
  cabinet's visit square with a 0.25 m disc, closed doors shut and request doors open,
  and no floor may be cut off. A world that fails is drawn again from the same generator,
  so the answer still depends only on the arguments.

`_cabinet_order` (a top-level key the loader ignores) is a visiting order of 3-5 cabinets,
no cabinet twice in a row. Run `python -m sim.hospital_gen SEED --out FILE.json` to write one.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import cv2
import numpy as np
import yaml

from sim.grid_outline import trace_outlines
from sim.heightmap import render_heightmap
from sim.hospital_check import solvability_problems
from sim.hospital_furnish import CABINETS_TOTAL, Furnishing, furnish
from sim.hospital_layout import (GRID, HALL_WIDTH, ROOM_MIN_DEPTH, ROOM_MIN_WIDTH, ROOMS_DRAWN, Plan,
                                 draw_plan)

LONG_SIDE = (10.0, 30.0)           # m, the longer side when drawn
SHORT_SHARE = (0.45, 1.0)          # the other side as a share of it
SHORT_MIN = 8.0                    # m: two rows of rooms and a hallway
SIDE_LIMITS = (6.0, 60.0)          # m: sides a caller may ask for
ROOMS_LIMITS = (2, 40)             # rooms a caller may ask for
FURNITURE_MAX = 50.0
PEOPLE_MAX = 6
GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
ORIGIN = 0.5                       # m: the building's bottom-left corner (the heightmap wants x, y >= 0)
ORDER_LENGTH = (3, 5)
MAX_DRAWS = 200                    # draws of a plan and its furnishing before giving up
DECIMALS = 4


def _side_lengths(rng: np.random.Generator, seed: int, width: float | None, height: float | None):
    if width is None and height is None:
        long = LONG_SIDE[0] + (LONG_SIDE[1] - LONG_SIDE[0]) * ((seed * GOLDEN) % 1.0)
        short = min(long, max(SHORT_MIN, long * rng.uniform(*SHORT_SHARE)))
        return (long, short) if rng.random() < 0.5 else (short, long)
    if width is not None and height is not None:
        return float(width), float(height)
    given = width if width is not None else height
    other = min(given, max(SIDE_LIMITS[0], given * rng.uniform(*SHORT_SHARE)))
    return (width, other) if width is not None else (other, height)


def _check_arguments(seed, width, height, rooms, furniture, people) -> None:
    def integer(v):
        return isinstance(v, (int, np.integer)) and not isinstance(v, bool)

    def number(v):
        return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)

    if not integer(seed) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    for name, v in (("width", width), ("height", height)):
        if v is not None and not (number(v) and SIDE_LIMITS[0] <= v <= SIDE_LIMITS[1]):
            lo, hi = SIDE_LIMITS
            raise ValueError(f"{name} must be a number of metres in [{lo:g}, {hi:g}], got {v!r}")
    if rooms is not None and not (integer(rooms) and ROOMS_LIMITS[0] <= rooms <= ROOMS_LIMITS[1]):
        raise ValueError(f"rooms must be an integer in [{ROOMS_LIMITS[0]}, {ROOMS_LIMITS[1]}], got {rooms!r}")
    if not (number(furniture) and 0 <= furniture <= FURNITURE_MAX):
        raise ValueError(f"furniture must be a number in [0, {FURNITURE_MAX:g}], got {furniture!r}")
    if people is not None and not (integer(people) and 0 <= people <= PEOPLE_MAX):
        raise ValueError(f"people must be an integer in [0, {PEOPLE_MAX}], got {people!r}")


class _Frame:
    """Plan cells to world metres: mirror within the plan, swap the axes, scale, shift."""

    def __init__(self, plan: Plan, mirror_x: bool, mirror_y: bool, swap: bool):
        self.size = np.array([plan.length, plan.depth])
        self.flip = np.array([mirror_x, mirror_y])
        self.swap = swap

    def cells(self, p) -> np.ndarray:
        p = np.asarray(p)
        p = np.where(self.flip, self.size - p, p)
        return p[..., ::-1] if self.swap else p

    def metres(self, p) -> np.ndarray:
        return np.round(ORIGIN + self.cells(p) * GRID, DECIMALS)

    def heading(self, a: float) -> float:
        d = np.where(self.flip, -1.0, 1.0) * np.array([math.cos(a), math.sin(a)])
        d = d[::-1] if self.swap else d
        return round(math.atan2(d[1], d[0]), DECIMALS)


def _order(rng: np.random.Generator, cabinets: int) -> list[int]:
    order = [int(rng.integers(cabinets))]
    for _ in range(int(rng.integers(ORDER_LENGTH[0], ORDER_LENGTH[1] + 1)) - 1):
        others = [c for c in range(cabinets) if c != order[-1]]
        order.append(others[int(rng.integers(len(others)))])
    return order


def _assemble(plan: Plan, stuff: Furnishing, frame: _Frame, order: list[int]) -> dict:
    solid = plan.solid()
    for b in stuff.blocks:
        solid[b.y0:b.y1, b.x0:b.x1] = True
    loops = trace_outlines(solid) + stuff.plants
    points: list[dict] = []
    index: dict[tuple[int, int], int] = {}

    def point(p) -> int:
        key = tuple(int(v) for v in frame.cells(p))
        if key not in index:
            index[key] = len(points)
            x, y = frame.metres(p)
            points.append({"x": float(x), "y": float(y)})
        return index[key]

    def chain(vertices) -> list[list[int]]:
        ids = [point(v) for v in vertices]
        return [[ids[k], ids[(k + 1) % len(ids)]] for k in range(len(ids))]

    walls = [seg for loop in loops for seg in chain(loop)]
    doors = [[point(a), point(b)] for a, b in (d.segment for d in plan.doors)]
    cabinets = [chain(c) for c in stuff.cabinets]
    s = stuff.start_area
    start_area = chain([(s.x0, s.y0), (s.x1, s.y0), (s.x1, s.y1), (s.x0, s.y1)])
    sx, sy, sa = stuff.start
    x, y = frame.metres((sx, sy))
    scenario = {
        "start": {"x": float(x), "y": float(y), "a": frame.heading(sa)},
        "closed_doors": list(plan.closed),
        "request_doors": list(plan.requests),
        "objects": [{"polygon": frame.metres(o).tolist()} for o in stuff.objects],
        "people": [{"path": frame.metres(p["path"]).tolist(), "speed": round(p["speed"], DECIMALS),
                    "radius": p["radius"]} for p in stuff.people],
    }
    size = (frame.size[::-1] if frame.swap else frame.size) * GRID
    comment = (f"Generated hospital: {size[0]:.2f} x {size[1]:.2f} m, {len(plan.rooms)} rooms off "
               f"{len(plan.halls)} hallway(s), {len(doors)} doorways, {len(cabinets)} cabinets, "
               f"{len(walls)} wall faces.")
    return {"_comment": comment, "points": points, "walls": walls, "doors": doors, "cabinets": cabinets,
            "start_area": start_area, "scenario": scenario, "_cabinet_order": order}


def generate_hospital(seed: int, *, width: float | None = None, height: float | None = None,
                      rooms: int | None = None, furniture: float = 1.0, people: int | None = None) -> dict:
    """A random hospital world (a world-file dict with `scenario` and `_cabinet_order`), the
    same for the same arguments. None draws a value from the seed; `furniture` scales how
    much furniture stands in the rooms (0: none). ValueError for arguments out of range or
    a size that cannot hold the rooms."""
    _check_arguments(seed, width, height, rooms, furniture, people)
    rng = np.random.default_rng(seed)
    w, h = _side_lengths(rng, int(seed), width, height)
    cells = (int(round(w / GRID)), int(round(h / GRID)))
    swap = cells[1] > cells[0]
    length, depth = max(cells), min(cells)
    unplanned = unfurnished = 0
    for _ in range(MAX_DRAWS):
        plan = draw_plan(rng, length, depth, rooms)
        if plan is None:
            unplanned += 1
            continue
        frame = _Frame(plan, bool(rng.random() < 0.5), bool(rng.random() < 0.5), swap)
        stuff = furnish(rng, plan, float(furniture), people)
        if stuff is None:
            unfurnished += 1
            continue
        world = _assemble(plan, stuff, frame, _order(rng, len(stuff.cabinets)))
        if not solvability_problems(world):
            return world
    if unplanned == MAX_DRAWS:
        wanted = f"{rooms} rooms" if rooms is not None else f"{ROOMS_DRAWN[0]}-{ROOMS_DRAWN[1]} rooms"
        raise ValueError(f"a {w:g} x {h:g} m hospital cannot hold {wanted} (each at least "
                         f"{ROOM_MIN_WIDTH * GRID:g} x {ROOM_MIN_DEPTH * GRID:g} m, off a "
                         f"{HALL_WIDTH[0] * GRID:g}-{HALL_WIDTH[1] * GRID:g} m hallway)")
    if unplanned + unfurnished == MAX_DRAWS:
        raise ValueError(f"a {w:g} x {h:g} m hospital has no room for its start area, "
                         f"{CABINETS_TOTAL[0]} cabinets and {people if people is not None else 'its'} people")
    raise RuntimeError(f"seed {seed}: no solvable hospital in {MAX_DRAWS} draws")


def write_world(world: dict, path: str | Path, heightmap: str | Path | None = None) -> None:
    """The world as JSON at `path`; with `heightmap`, also its PNG there and the map_server
    YAML beside it (same name, .yaml)."""
    Path(path).write_text(json.dumps(world) + "\n", encoding="utf-8")
    if heightmap is not None:
        write_heightmap(world, heightmap)


def write_heightmap(world: dict, png: str | Path) -> None:
    """The world's heightmap as a PNG and its map_server YAML beside it (same name, .yaml)."""
    png = Path(png)
    img, meta = render_heightmap(world, image=png.name)
    if not cv2.imwrite(str(png), img):
        raise OSError(f"{png}: cannot write the heightmap image")
    png.with_suffix(".yaml").write_text(yaml.safe_dump(meta, sort_keys=False, default_flow_style=None),
                                        encoding="utf-8")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):   # one line, exit 2 (argparse would print the usage too)
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def main(argv: list[str] | None = None) -> int:
    parser = _Parser(prog="python -m sim.hospital_gen", description="Write a random hospital world.")
    parser.add_argument("seed", type=int, help="random seed (an integer >= 0)")
    parser.add_argument("--out", help="world file to write (default: print it)")
    parser.add_argument("--heightmap", help="also write its heightmap here (.png) and the YAML beside it")
    parser.add_argument("--width", type=float, help="size along x (m)")
    parser.add_argument("--height", type=float, help="size along y (m)")
    parser.add_argument("--rooms", type=int, help="number of rooms")
    parser.add_argument("--furniture", type=float, default=1.0, help="furniture scale (0: none, default 1)")
    parser.add_argument("--people", type=int, help="number of people walking the hallways")
    args = parser.parse_args(argv)
    try:
        for name, target in (("--out", args.out), ("--heightmap", args.heightmap)):
            if target is not None and not Path(target).resolve().parent.is_dir():
                raise ValueError(f"{name} {target}: folder {Path(target).resolve().parent} does not exist")
        if args.heightmap is not None and Path(args.heightmap).suffix.lower() != ".png":
            raise ValueError(f"--heightmap {args.heightmap}: must be a .png file")
        world = generate_hospital(args.seed, width=args.width, height=args.height, rooms=args.rooms,
                                  furniture=args.furniture, people=args.people)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.out is None:
        print(json.dumps(world))
        if args.heightmap is not None:
            write_heightmap(world, args.heightmap)
    else:
        write_world(world, args.out, args.heightmap)
        print(f"{args.out}: {world['_comment']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
