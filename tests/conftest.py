"""Shared helpers for the simulator, IO/loop and config tests: small worlds built as dicts.

Import them in a test module with ``from conftest import square_room, make_world, ...``
(pytest puts this folder on sys.path). Everything here is plain functions: a world is a
dict until `make_world` checks it with `parse_world`, exactly as a world file would be.
"""
from __future__ import annotations

import copy
import math

import numpy as np

from emc.config import load_config
from emc.geometry import Pose
from sim.world import parse_world

# A finish line no robot in these tests can reach: escape worlds need one.
FAR_FINISH_LINE = [[-1000.0, 1000.0], [1000.0, 1000.0]]

CONFIG = load_config()


def square_room(size: float = 4.0, *, extra_points=(), extra_walls=(), cabinets=None, doors=None,
                **scenario) -> dict:
    """A world dict: four walls around (0, 0)-(size, size), points 0-3 its corners
    (counter-clockwise from the origin). Keyword arguments become `scenario` keys; the
    start defaults to the centre, heading 0. `extra_points` are appended after the corners
    (index 4 on), `extra_walls`, `cabinets` and `doors` index into the whole list."""
    pts = [(0.0, 0.0), (size, 0.0), (size, size), (0.0, size), *extra_points]
    data = {
        "points": [{"x": float(x), "y": float(y)} for x, y in pts],
        "walls": [[0, 1], [1, 2], [2, 3], [3, 0], *[list(w) for w in extra_walls]],
    }
    if cabinets is not None:
        data["cabinets"] = [[list(s) for s in c] for c in cabinets]
    if doors is not None:
        data["doors"] = [list(d) for d in doors]
    scenario.setdefault("start", {"x": size / 2, "y": size / 2, "a": 0.0})
    data["scenario"] = copy.deepcopy(scenario)
    return data


def pose(x: float, y: float, a: float = 0.0) -> dict:
    return {"x": float(x), "y": float(y), "a": float(a)}


def make_world(data: dict, challenge: str = "escape"):
    """parse_world on a copy of `data`; an escape world without a finish line gets one far away."""
    data = copy.deepcopy(data)
    if challenge == "escape":
        data.setdefault("scenario", {}).setdefault("finish_line", FAR_FINISH_LINE)
    return parse_world(data, "<test>", challenge)


def make_sim(data: dict, challenge: str = "escape", seed: int = 0, settings=None, **kwargs):
    """A Simulator over `make_world(data, challenge)` with the simulator's default settings (never real time)."""
    from sim.simulator import Simulator
    return Simulator(make_world(data, challenge), seed, settings, realtime=False, **kwargs)


def drive(sim, vx: float, vy: float, va: float, duration: float) -> None:
    """Send one base reference and simulate `duration` seconds."""
    sim.send_base_reference(vx, vy, va)
    sim.run_until(sim.time + duration)


def stop(sim, duration: float = 1.0) -> None:
    """Zero reference, then simulate until the robot has surely come to rest."""
    drive(sim, 0.0, 0.0, 0.0, duration)
    assert np.all(sim.velocity == 0.0)


def fresh_scan(sim, duration: float = 0.05):
    """Simulate until a new scan arrives (up to `duration` at a time, at most 2 s) and return it."""
    sim.read_laser_data()
    end = sim.time + 2.0
    while sim.time < end:
        sim.run_until(sim.time + duration)
        scan = sim.read_laser_data()
        if scan is not None:
            return scan
    raise AssertionError("no scan within 2 s")


def beam_nearest(scan, angle: float) -> int:
    return int(np.argmin(np.abs(scan.angles() - angle)))


def ray_segment(origin, theta: float, a, b) -> float:
    """Brute force: distance along the unit ray from origin at theta to segment ab (+inf: miss)."""
    ox, oy = origin
    dx, dy = math.cos(theta), math.sin(theta)
    ex, ey = b[0] - a[0], b[1] - a[1]
    wx, wy = a[0] - ox, a[1] - oy
    denom = dx * ey - dy * ex
    if denom == 0.0:
        return math.inf
    t = (wx * ey - wy * ex) / denom
    u = (wx * dy - wy * dx) / denom
    return t if t > 0.0 and 0.0 <= u <= 1.0 else math.inf


def ray_circle(origin, theta: float, cx: float, cy: float, r: float) -> float:
    """Brute force: distance along the unit ray to the first hit on a circle (origin outside)."""
    dx, dy = math.cos(theta), math.sin(theta)
    wx, wy = cx - origin[0], cy - origin[1]
    along = wx * dx + wy * dy
    perp2 = wx * wx + wy * wy - along * along
    if perp2 > r * r or along <= 0.0:
        return math.inf
    return along - math.sqrt(r * r - perp2)


def odom_pose(reading) -> Pose:
    return Pose(reading.x, reading.y, reading.a)
