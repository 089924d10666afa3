"""One campaign run's draw: a world dict randomized afresh from a seed, the scenario only
(the map stays as it is), in the contract's format (shared/reference/world-format.md).

- the laser's geometry: the 2019 course simulator's (the contract's default) or the real PICO's;
- the realism profile (`ideal` or `pico`) and the wheel-mismatch drift;
- hospitals: the cabinet order (2 to ORDER_MAX cabinets, never one twice in a row), the start
  pose and heading anywhere in the start area's free region, shut doorways and request
  doors, boxes, and with `faults` one or two of sim/fault_gen.py's faults;
- escape rooms: the generator already draws the start pose and heading; with `faults`, one
  sensor fault (invalid beams, a laser dropout or an odometry jump).

A doorway is shut, or a box placed, only where every requested cabinet's visit square stays
reachable (request doors count open: the robot may ask for them) for the contract's 0.1 m disc
and, when the world allows it, the generator's 0.25 m one (sim/fault_gen.py `unreachable`), and
a box keeps fault_gen's STOP_CLEAR from the start and every visit square. Each function also
returns what it drew (a dict: laser, profile, drift, order, start, doors, boxes, faults), which
the campaign puts in the run's report. Deterministic in (world, seed).
"""
from __future__ import annotations

import copy
import math

import numpy as np

from emc.global_map import convex_contains
from emc.segments import segment_distance
from sim import fault_gen
from sim.fault_gen import STOP_CLEAR, STRICT_RADIUS, path_legs, unreachable
from sim.world import World, parse_world

# the laser's geometry (the profile decides its realism): the 2019 course simulator's, or the real PICO's
LASER_GEOMETRY = {"2019": {"beams": 1000, "angle_min": -2.0, "angle_max": 2.0},
                  "pico": {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}}
PICO_LASER = LASER_GEOMETRY["pico"]
LASERS = tuple(LASER_GEOMETRY)
PROFILES = ("ideal", "pico")
DRIFT_MAX = 0.01               # wheel-radius mismatch drawn up to this (the contract's default is 0.002)
ORDER_MAX = 5                  # cabinets in one run's order at most
DOOR_SHUT_P = 0.2              # chance that an open doorway is shut for a run ...
DOOR_REQUEST_P = 0.2           # ... or made a request door
BOXES_MAX = 2                  # boxes added to a hospital run at most
BOX_SIDE = (0.3, 0.5)          # m, a box's side
BOX_TRIES = 40                 # random spots tried per box
PATH_CLEAR = 0.1               # m a box keeps from a person (their radius and this), along all their path:
                               # people walk through boxes (kinematic), and a world where they do is unreal
START_TRIES = 200              # random spots tried for the start
START_CLEAR = 0.3              # m from the start's centre to anything: the footprint (0.224 m round its
                               # centre) clears it at any heading, with room to turn
PERSON_CLEAR = 0.6             # m from the start's centre to where any person starts walking
FAULTS_MAX = 2                 # faults drawn per hospital run at most
ESCAPE_FAULTS = ("invalid", "dropout", "odometry_jump")
# the draws' own random streams, apart from the generators' and the simulator's for the same seed
HOSPITAL_STREAM, ESCAPE_STREAM = 0x5EED, 0xE5C
ESCAPE_FAULT_WINDOW = (2.0, 8.0)   # s: an escape run's fault begins in this span (runs take 10-20 s)


def randomize_hospital(world: dict, seed: int, faults: bool = False) -> tuple[dict, list[int], dict]:
    """(world dict, cabinet order, what was drawn) for one hospital run."""
    rng = np.random.default_rng([seed, HOSPITAL_STREAM])
    out = copy.deepcopy(world)
    out.pop("_cabinet_order", None)
    sc = out.setdefault("scenario", {})
    sc.pop("faults", None)
    drawn = _sensors(rng, sc)
    n = len(world["cabinets"])
    order = _order(rng, n)
    w = parse_world(copy.deepcopy(out), "<randomize>", "hospital")
    strict = not unreachable(w, order, radius=STRICT_RADIUS)
    radii = (fault_gen.FREE_RADIUS, STRICT_RADIUS) if strict else (fault_gen.FREE_RADIUS,)

    def reachable(shut, boxes) -> bool:
        return all(not unreachable(w, order, shut, boxes, r) for r in radii)

    # doorways: each one open in the file may be shut or made a request door
    closed, requests = set(sc.get("closed_doors", [])), set(sc.get("request_doors", []))
    shut: list[int] = []
    for door in range(len(world.get("doors", []))):
        if door in closed or door in requests:
            continue
        u = rng.random()
        if u < DOOR_SHUT_P and reachable(shut + [door], []):
            shut.append(door)
        elif DOOR_SHUT_P <= u < DOOR_SHUT_P + DOOR_REQUEST_P:
            requests.add(door)
    sc["closed_doors"] = sorted(closed | set(shut))
    sc["request_doors"] = sorted(requests)
    w = parse_world(copy.deepcopy(out), "<randomize>", "hospital")
    start = _start(rng, w, sc)
    sc["start"] = start
    w = parse_world(copy.deepcopy(out), "<randomize>", "hospital")
    boxes = _boxes(rng, w, order, int(rng.integers(0, BOXES_MAX + 1)), lambda b: reachable([], b))
    sc["objects"] = list(sc.get("objects", [])) + [{"polygon": b.round(4).tolist()} for b in boxes]
    drawn.update(order=order, start=start, closed_doors=sc["closed_doors"], request_doors=sc["request_doors"],
                 shut_drawn=shut, boxes=len(boxes), people=len(sc.get("people", [])), faults=[])
    if faults:
        made = fault_gen.random_faults(out, order, seed, count=int(rng.integers(1, FAULTS_MAX + 1)))
        drawn["faults"] = list(made["_described"])
        sc["faults"] = {k: v for k, v in made.items() if not k.startswith("_")}
    return out, order, drawn


def randomize_escape(world: dict, seed: int, faults: bool = False) -> tuple[dict, dict]:
    """(world dict, what was drawn) for one escape run: the laser, profile and drift, and
    with `faults` one sensor fault. The room's generator has drawn its start already."""
    rng = np.random.default_rng([seed, ESCAPE_STREAM])
    out = copy.deepcopy(world)
    sc = out.setdefault("scenario", {})
    sc.pop("faults", None)
    drawn = _sensors(rng, sc)
    drawn.update(start=dict(sc["start"]) if "start" in sc else None, faults=[])
    if faults:
        kind = ESCAPE_FAULTS[int(rng.integers(len(ESCAPE_FAULTS)))]
        t0 = round(float(rng.uniform(*ESCAPE_FAULT_WINDOW)), 2)
        if kind == "invalid":
            sc["faults"] = {"laser_invalid": fault_gen.INVALID_SHARE}
            drawn["faults"] = [f"{fault_gen.INVALID_SHARE:.0%} of the beams invalid"]
        elif kind == "dropout":
            sc["faults"] = {"laser_dropout": [[t0, t0 + fault_gen.DROPOUT_S]]}
            drawn["faults"] = [f"a {fault_gen.DROPOUT_S:g} s laser dropout at t={t0} s"]
        else:
            a = float(rng.uniform(-math.pi, math.pi))
            da = fault_gen.JUMP_RAD * (1 if rng.random() < 0.5 else -1)
            sc["faults"] = {"odometry_jump": [{"t": t0, "dx": round(fault_gen.JUMP_M * math.cos(a), 4),
                                               "dy": round(fault_gen.JUMP_M * math.sin(a), 4), "da": da}]}
            drawn["faults"] = [f"an odometry jump of {fault_gen.JUMP_M} m and {da:+} rad at t={t0} s"]
    return out, drawn


def _sensors(rng: np.random.Generator, sc: dict) -> dict:
    """Draw the laser, the profile and the drift into the scenario `sc`; what was drawn."""
    laser = LASERS[int(rng.integers(len(LASERS)))]
    profile = PROFILES[int(rng.integers(len(PROFILES)))]
    drift = round(float(rng.uniform(0.0, DRIFT_MAX)), 5)
    sc["laser"] = {**sc.get("laser", {}), **LASER_GEOMETRY[laser]}
    sc["profile"] = profile
    sc["odometry"] = {**sc.get("odometry", {}), "drift": drift}
    return {"laser": laser, "profile": profile, "drift": drift}


def _order(rng: np.random.Generator, cabinets: int) -> list[int]:
    """2 to ORDER_MAX cabinets (never more than there are, at least 1), none twice in a row."""
    if cabinets <= 1:
        return [0] * cabinets
    length = int(rng.integers(2, min(ORDER_MAX, cabinets) + 1))
    return [int(c) for c in rng.permutation(cabinets)[:length]]


def _start(rng: np.random.Generator, w: World, sc: dict) -> dict:
    """A start pose anywhere in the start area, START_CLEAR from anything and PERSON_CLEAR from
    every person's first step, any heading (the file's own start if no such spot is found)."""
    area = w.map.start_area
    free = fault_gen.flood(w, None, START_CLEAR)   # where a disc of START_CLEAR goes from the start area
    people = np.array([p["path"][0] for p in sc.get("people", [])], dtype=float).reshape(-1, 2)
    lo, hi = area.min(axis=0), area.max(axis=0)
    for _ in range(START_TRIES):
        p = rng.uniform(lo, hi)
        if not convex_contains(area, p[None])[0]:
            continue
        if not free.contains(p[None])[0]:
            continue
        if len(people) and np.min(np.linalg.norm(people - p, axis=1)) < PERSON_CLEAR:
            continue
        return {"x": round(float(p[0]), 4), "y": round(float(p[1]), 4),
                "a": round(float(rng.uniform(-math.pi, math.pi)), 4)}
    s = w.scenario.start
    return {"x": s.x, "y": s.y, "a": s.a}


def _boxes(rng: np.random.Generator, w: World, order: list[int], count: int, keeps_reachable) -> list[np.ndarray]:
    """Up to `count` square boxes on the free floor, each clear of walls, furniture, doorways and
    the boxes before it, STOP_CLEAR from the start and every visit square, PATH_CLEAR from every
    person wherever they walk, and keeping every requested cabinet reachable (`keeps_reachable(boxes)`)."""
    placed: list[np.ndarray] = []
    squares = [w.map.cabinet_visit_square(c) for c in range(len(w.map.cabinets))]
    start = np.array([w.scenario.start.x, w.scenario.start.y])
    doors = w.map.door_segments().astype(float).reshape(-1, 2, 2)
    walks = [(path_legs(p.path), p.radius + PATH_CLEAR) for p in w.scenario.people]
    for _ in range(count):
        # where a disc round the biggest box goes from the start area: on the floor, clear of
        # walls, furniture and the boxes before
        free = fault_gen.flood(w, fault_gen.fault_faces(w, (), placed), BOX_SIDE[1] / math.sqrt(2))
        rows, cols = np.nonzero(free.region)
        if not len(rows):
            break
        for _ in range(BOX_TRIES):
            k = int(rng.integers(len(rows)))
            centre = free.grid.centres(rows[k:k + 1], cols[k:k + 1])[0]
            side = float(rng.uniform(*BOX_SIDE))
            turn = float(rng.uniform(0.0, math.pi / 2))
            corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * side / 2
            rot = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
            box = centre + corners @ rot.T
            if np.linalg.norm(centre - start) < STOP_CLEAR + side:
                continue
            if any(convex_contains(sq, centre[None])[0] or np.min(np.linalg.norm(sq - centre, axis=1)) < STOP_CLEAR + side
                   for sq in squares):
                continue
            if len(doors) and np.min(np.linalg.norm(doors.mean(axis=1) - centre, axis=1)) < STOP_CLEAR + side:
                continue  # not in a doorway: that is the person_in_doorway fault's job
            if any(_polygon_near(box, legs, reach) for legs, reach in walks):
                continue  # on a person's way
            if not keeps_reachable(placed + [box]):
                continue
            placed.append(box)
            break
    return placed


def _polygon_near(polygon: np.ndarray, legs: np.ndarray, reach: float) -> bool:
    """Whether a convex polygon (k, 2) comes within `reach` of any leg (K, 2, 2), or holds one."""
    edges = np.stack((polygon, np.roll(polygon, -1, axis=0)), axis=1)                 # (k, 2, 2)
    gaps = segment_distance(edges[:, None, 0], edges[:, None, 1], legs[None, :, 0], legs[None, :, 1])
    return bool(gaps.min() < reach or convex_contains(polygon, legs[:, 0]).any())
