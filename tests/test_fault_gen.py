"""sim/fault_gen.py: random faults parse, are deterministic, and never make a run impossible.

No whole runs here: only the generator and its raster reachability, on small generated
hospitals and the 2019 map (the bound of each world is computed once and handed in).
"""
from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

from emc.global_map import convex_contains
from sim.fault_gen import ALL_KINDS, random_faults, unreachable, with_faults
from sim.hospital_bound import hospital_bound
from sim.hospital_gen import generate_hospital
from sim.variants import hospital_2019_variants
from sim.world import parse_world

WORLDS = ("seed 0", "seed 2", "seed 5", "2019")    # the small ones: the bound takes < 1 s each


@functools.lru_cache(maxsize=None)
def _world(name: str):
    if name == "2019":
        data, order = hospital_2019_variants()["2019"], [0, 1, 3]
    else:
        data = generate_hospital(int(name.split()[1]))
        order = data["_cabinet_order"]
    w = parse_world(data, name, "hospital")
    return data, order, w, hospital_bound(w, order)


def faults_of(name: str, seed: int, kinds=ALL_KINDS, count=None) -> dict:
    data, order, _, bound = _world(name)
    return random_faults(data, order, seed, kinds, count, bound=bound)


def _blocks(faults: dict) -> list[np.ndarray]:
    return [np.array(b["polygon"], dtype=float) for b in faults.get("block", [])]


def _boxes(faults: dict) -> list[np.ndarray]:
    return [p for p in _blocks(faults) if len(p) == 4]


def _footprint(w) -> np.ndarray:
    s = w.scenario.start
    c, si = math.cos(s.a), math.sin(s.a)
    corners = np.array([[0.1, 0.2], [-0.1, 0.2], [-0.1, -0.2], [0.1, -0.2]])
    return corners @ np.array([[c, si], [-si, c]]) + [s.x, s.y]


def _cross(u: np.ndarray, v: np.ndarray) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


def _convex_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Independent of the generator's test: a vertex of one inside the other, or crossing edges."""
    if convex_contains(a, b).any() or convex_contains(b, a).any():
        return True
    for p, q in zip(a, np.roll(a, -1, axis=0)):
        for r, s in zip(b, np.roll(b, -1, axis=0)):
            d1 = _cross(q - p, r - p) * _cross(q - p, s - p)
            d2 = _cross(s - r, p - r) * _cross(s - r, q - r)
            if d1 < 0 and d2 < 0:
                return True
    return False


def _gap(a: np.ndarray, b: np.ndarray) -> float:
    """Vertex-to-edge distance between two disjoint convex polygons (or a point)."""
    def seg(p, q, r):
        d = r - q
        t = 0.0 if not d.any() else float(np.clip((p - q) @ d / (d @ d), 0.0, 1.0))
        return float(np.linalg.norm(p - q - t * d))
    return min(seg(p, q, r) for one, other in ((a, b), (b, a)) for p in one
               for q, r in zip(other, np.roll(other, -1, axis=0)))


@pytest.mark.parametrize("name", WORLDS)
def test_every_faults_object_parses(name):
    data = _world(name)[0]
    for seed in range(3):
        faults = faults_of(name, seed)
        world = parse_world(with_faults(data, faults), name, "hospital")
        f = world.scenario.faults
        assert f.laser_invalid == pytest.approx(0.05)
        assert len(f.laser_dropout) == 1 and f.laser_dropout[0][1] - f.laser_dropout[0][0] == pytest.approx(1.0)
        assert f.laser_dropout[0][0] >= 5.0
        (jump,) = f.odometry_jump
        assert math.hypot(jump.dx, jump.dy) == pytest.approx(0.3, abs=1e-3) and abs(jump.da) == pytest.approx(0.3)
        assert len(faults["_described"]) == len(faults["_kinds"]) == len(faults["_starts"]) >= 5  # door_shuts
        # may find no door; a box or a person may find no place on a small map
        assert json.loads(json.dumps(faults)) == faults                   # plain JSON


def test_deterministic_per_seed_and_seeds_differ():
    for name in ("seed 0", "2019"):
        assert faults_of(name, 4) == faults_of(name, 4)
        assert faults_of(name, 4) != faults_of(name, 5)
    data, order, _, _ = _world("seed 2")
    assert random_faults(data, order, 1) == faults_of("seed 2", 1)        # with or without the bound handed in


def test_kinds_and_count_restrict():
    assert faults_of("seed 0", 0, kinds=("invalid",))["_kinds"] == ["invalid"]
    assert set(faults_of("seed 0", 0, kinds=("invalid",))) == {"laser_invalid", "_kinds", "_described", "_starts"}
    for seed in range(6):
        assert len(faults_of("seed 2", seed, count=2)["_kinds"]) == 2
    assert {tuple(faults_of("seed 2", s, count=1)["_kinds"]) for s in range(12)} != {("invalid",)}
    with pytest.raises(ValueError, match="unknown fault kinds"):
        faults_of("seed 0", 0, kinds=("meteor",))


@pytest.mark.parametrize("name", WORLDS)
def test_door_and_box_keep_every_requested_cabinet_reachable(name):
    _, order, w, _ = _world(name)
    placed = 0
    for seed in range(4):
        faults = faults_of(name, seed, kinds=("door_shuts", "box"))
        doors = [c["door"] for c in faults.get("close_door", [])]
        boxes = _boxes(faults)
        placed += len(doors) + len(boxes)
        assert all(d not in w.scenario.closed_doors and d not in w.scenario.request_doors for d in doors)
        for radius in (0.1, 0.25):   # the contract's disc and the generator's
            assert unreachable(w, order, doors, boxes, radius) == [], (name, seed, faults["_described"])
    assert placed >= 4


@pytest.mark.parametrize("name", WORLDS)
def test_box_never_covers_the_start_or_a_visit_square(name):
    _, order, w, _ = _world(name)
    squares = [w.map.cabinet_visit_square(i) for i in range(len(w.map.cabinets))]
    foot = _footprint(w)
    placed = 0
    for seed in range(5):
        faults = faults_of(name, seed, kinds=("box",))
        if not faults["_kinds"]:   # a small hospital's hallway may leave no room clear of people and stops
            continue
        (box,) = _boxes(faults)
        placed += 1
        sides = np.linalg.norm(np.roll(box, -1, axis=0) - box, axis=1)
        assert np.all((sides > 0.3 - 1e-3) & (sides < 0.4 + 1e-3)) and np.ptp(sides) < 1e-3
        assert not _convex_overlap(box, foot)
        assert not any(_convex_overlap(box, sq) for sq in squares)
        start = np.array([w.scenario.start.x, w.scenario.start.y])
        assert min(_gap(box, sq) for sq in squares + [start[None]]) >= 0.8 - 1e-6   # STOP_CLEAR
        (block,) = faults["block"]
        assert block["t1"] >= w.scenario.time_limit and block["t0"] >= 3.0
    assert placed >= 2


@pytest.mark.parametrize("name", WORLDS)
def test_person_octagon_stands_in_a_doorway_for_20_s(name):
    _, _, w, _ = _world(name)
    doors = w.map.door_segments().astype(float)
    for seed in range(4):
        (block,) = faults_of(name, seed, kinds=("person_in_doorway",))["block"]
        octagon = np.array(block["polygon"])
        assert len(octagon) == 8
        centre = octagon.mean(axis=0)
        assert np.allclose(np.linalg.norm(octagon - centre, axis=1), 0.2, atol=1e-3)
        assert np.min(np.linalg.norm(doors.mean(axis=1) - centre, axis=1)) < 1e-3
        assert block["t1"] - block["t0"] == pytest.approx(20.0)
