"""Variants of a hand-made world: the same hospital mirrored, rotated, without its roadmap,
or with other doorways shut, so that nothing measured on the 2019 map alone passes for
general. Each variant is a world dict in the contract's format (scenario included).

A rigid transform moves every coordinate of the world (map points, nodes, the scenario's
start, objects, people's paths, finish line) and turns every heading with it. A mirror
reverses every polygon's winding, which the contract allows (a cabinet's visit square is
found from its winding, its front stays its first segment).
"""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
HOSPITAL_2019 = ROOT / "maps" / "hospital_2019.json"


def transform_world(world: dict, matrix: np.ndarray, offset: np.ndarray) -> dict:
    """world with every point p moved to matrix @ p + offset (matrix orthogonal: a rotation
    or a mirror) and every heading turned with it."""
    out = copy.deepcopy(world)
    m = np.asarray(matrix, dtype=float)

    def xy(p):
        q = m @ np.asarray(p, dtype=float) + offset
        return [round(float(q[0]), 6), round(float(q[1]), 6)]

    def heading(a: float) -> float:
        d = m @ np.array([math.cos(a), math.sin(a)])
        return round(math.atan2(d[1], d[0]), 6)

    for key in ("points", "nodes"):
        for p in out.get(key, []):
            p["x"], p["y"] = xy((p["x"], p["y"]))
            if "a" in p:
                p["a"] = heading(p["a"])
    sc = out.get("scenario", {})
    if "start" in sc:
        s = sc["start"]
        s["x"], s["y"] = xy((s["x"], s["y"]))
        s["a"] = heading(s["a"])
    for o in sc.get("objects", []):
        o["polygon"] = [xy(p) for p in o["polygon"]]
    for person in sc.get("people", []):
        person["path"] = [xy(p) for p in person["path"]]
    if sc.get("finish_line") is not None:
        sc["finish_line"] = [xy(p) for p in sc["finish_line"]]
    for block in sc.get("faults", {}).get("block", []):
        block["polygon"] = [xy(p) for p in block["polygon"]]
    return out   # odometry offsets and jumps are in the odometry's own frame: unchanged


def _bounds(world: dict) -> tuple[float, float, float, float]:
    xs = [p["x"] for p in world["points"]]
    ys = [p["y"] for p in world["points"]]
    return min(xs), min(ys), max(xs), max(ys)


def mirrored(world: dict) -> dict:
    """Mirrored left to right, within the same bounding box."""
    x0, _, x1, _ = _bounds(world)
    return transform_world(world, np.array([[-1.0, 0.0], [0.0, 1.0]]), np.array([x0 + x1, 0.0]))


def rotated(world: dict) -> dict:
    """Turned a quarter turn counter-clockwise, its bounding box starting at the origin."""
    x0, y0, x1, y1 = _bounds(world)
    return transform_world(world, np.array([[0.0, -1.0], [1.0, 0.0]]), np.array([y1, -x0]))


def without_roadmap(world: dict) -> dict:
    """Without Group 2's nodes and nodelinks: the planner builds its own."""
    out = copy.deepcopy(world)
    out.pop("nodes", None)
    out.pop("nodelinks", None)
    return out


def with_doors_shut(world: dict, doors: list[int]) -> dict:
    out = copy.deepcopy(world)
    out.setdefault("scenario", {})["closed_doors"] = sorted(doors)
    return out


def hospital_2019_variants() -> dict[str, dict]:
    """The 2019 hospital (door 3 shut, a box and a person in the hallway) as it is, mirrored,
    rotated, without its roadmap, and with door 0 shut instead of door 3 (the bottom-left
    room's door on the short route to cabinet 0; the room keeps its door to the top-left
    room), each of the last four without the roadmap too, since a hand-made roadmap fits one
    map only."""
    base = json.loads(HOSPITAL_2019.read_text())
    bare = without_roadmap(base)
    return {
        "2019": base,
        "2019-no-nodes": bare,
        "2019-mirrored": mirrored(bare),
        "2019-rotated": rotated(bare),
        "2019-door0-shut": with_doors_shut(bare, [0]),
    }
