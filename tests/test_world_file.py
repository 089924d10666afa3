"""World files: the 2019 map loads unchanged, the project's maps load, defaults follow the
contract, and every rule rejects a broken file with a message naming the key and the index."""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from emc.geometry import Pose
from emc.global_map import GlobalMap, WorldFileError, parse_map
from sim.scenario import LaserSpec
from sim.world import load_world, parse_world

ROOT = Path(__file__).resolve().parents[1]
FINALMAP = Path(__file__).resolve().parents[1] / "maps" / "reference" / "finalmap_2019.json"
HOSPITAL = ROOT / "maps" / "hospital_2019.json"
ESCAPE = ROOT / "maps" / "escape_2019.json"
SRC = "maps/x.json"


def _finalmap() -> dict:
    return json.loads(FINALMAP.read_text())


def _inside(p: np.ndarray, poly: np.ndarray) -> bool:
    """Point strictly inside a convex polygon of either winding."""
    edges = np.roll(poly, -1, axis=0) - poly
    cross = edges[:, 0] * (p[1] - poly[:, 1]) - edges[:, 1] * (p[0] - poly[:, 0])
    return bool(np.all(cross > 1e-9) or np.all(cross < -1e-9))


def minimal() -> dict:
    """A 4 m square room with a 1 m doorway in its right wall into a 1 m alcove (a doorway
    counts as open, so a door to nowhere would leak), one cabinet, a start area, a roadmap."""
    pts = [(0, 0), (4, 0), (4, 4), (0, 4),                 # 0-3 room corners
           (1.0, 3.6), (1.4, 3.6), (1.4, 4.0), (1.0, 4.0),  # 4-7 cabinet, front at y = 3.6
           (2, 1), (3, 1), (3, 2), (2, 2),                  # 8-11 start area
           (4, 1.5), (4, 2.5),                              # 12-13 doorway jambs
           (5, 1.5), (5, 2.5)]                              # 14-15 the alcove's far corners
    return {
        "_comment": "minimal valid hospital map",
        "points": [{"x": x, "y": y} for x, y in pts],
        "walls": [[0, 1], [1, 12], [13, 2], [2, 3], [3, 0], [12, 14], [14, 15], [15, 13]],
        "cabinets": [[[4, 5], [5, 6], [6, 7], [7, 4]]],
        "doors": [[12, 13]],
        "start_area": [[8, 9], [9, 10], [10, 11], [11, 8]],
        "nodes": [{"x": 2.5, "y": 1.5}, {"x": 1.2, "y": 3.0, "a": 1.0}],
        "nodelinks": [[0, 1]],
    }


def minimal_escape() -> dict:
    d = minimal()
    for key in ("cabinets", "start_area", "nodes", "nodelinks"):
        del d[key]
    d["scenario"] = {"start": {"x": 1.0, "y": 1.0, "a": 0.0}, "finish_line": [[4.0, 1.5], [4.0, 2.5]]}
    return d


# --- the 2019 map and the project's maps ---------------------------------------------------------

def test_finalmap_2019_loads_unchanged():
    data = _finalmap()
    w = load_world(FINALMAP, "hospital")
    m = w.map
    assert m.points.shape == (60, 2) and m.walls.shape == (40, 2)
    assert len(m.cabinets) == 4 and all(c.shape == (4, 2) for c in m.cabinets)
    assert m.start_area.tolist() == [[4.5, 2.0], [4.5, 3.0], [5.5, 3.0], [5.5, 2.0]]
    assert m.nodes.shape == (20, 2) and m.nodelinks.shape == (31, 2)
    assert m.doors.shape == (0, 2)
    assert m.walls.tolist() == data["walls"]
    assert m.points[52].tolist() == [6.1, 2.6]
    assert m.nodes[19].tolist() == [3.3, 2.3]
    assert m.bounds() == (0.0, 0.0, 6.7, 6.4)
    assert w.robot_view == data  # the file has no scenario: the robot sees all of it


def test_finalmap_cabinet_front_and_visit_square():
    _finalmap()
    m = load_world(FINALMAP, "hospital").map
    assert m.cabinet_front(0).tolist() == [[0.2, 3.4], [0.6, 3.4]]
    assert m.cabinet_polygon(0).tolist() == [[0.2, 3.4], [0.6, 3.4], [0.6, 3.8], [0.2, 3.8]]
    sq = m.cabinet_visit_square(0)
    assert sq.shape == (4, 2)
    np.testing.assert_allclose(sq[:, 1].min(), 3.0)
    np.testing.assert_allclose(sq[:, 1].max(), 3.4)
    np.testing.assert_allclose(sorted(set(sq[:, 0].round(9))), [0.2, 0.6])
    # cabinet 3's front faces up (y = 3.0), its square is above it; cabinet 1's front is its top side
    np.testing.assert_allclose(m.cabinet_visit_square(3)[:, 1].min(), 3.0)
    np.testing.assert_allclose(m.cabinet_visit_square(3)[:, 1].max(), 3.4)
    np.testing.assert_allclose(m.cabinet_visit_square(1)[:, 1].min(), 0.6)
    for i in range(4):
        sq, cab, front = m.cabinet_visit_square(i), m.cabinet_polygon(i), m.cabinet_front(i)
        assert not _inside(sq.mean(axis=0), cab), f"cabinet {i}: square on the inside"
        side = np.linalg.norm(sq[2] - sq[1])
        np.testing.assert_allclose(side, np.linalg.norm(front[1] - front[0]))


def test_finalmap_default_start_is_start_area_centre():
    _finalmap()
    s = load_world(FINALMAP, "hospital").scenario
    assert s.start == Pose(5.0, 2.5, 0.0)
    assert s.time_limit == 600.0


def test_hospital_2019_map_keeps_the_2019_map_and_adds_doors():
    ref = _finalmap()
    w = load_world(HOSPITAL, "hospital")
    raw = json.loads(HOSPITAL.read_text())
    for key in ref:  # byte-for-byte the same values, same indices
        assert raw[key] == ref[key], key
    assert w.map.doors.tolist() == [[2, 31], [6, 35], [27, 30], [39, 12], [22, 17]]
    np.testing.assert_allclose(w.map.door_segments()[3], [[2.7, 5.2], [2.7, 6.0]])
    assert w.scenario.start == Pose(5.0, 2.5, 1.5708)
    assert w.scenario.closed_doors == (3,)
    assert len(w.scenario.objects) == 1 and w.scenario.objects[0].shape == (4, 2)
    (person,) = w.scenario.people
    assert person.path.tolist() == [[3.3, 0.6], [3.3, 5.4]] and person.speed == 0.4 and person.radius == 0.2
    assert w.scenario.laser == LaserSpec() and w.scenario.time_limit == 600.0
    assert "scenario" not in w.robot_view and "scenario" in raw
    assert w.robot_view == {k: v for k, v in raw.items() if k != "scenario"}


def test_hospital_2019_doors_span_wall_gaps():
    """Every doorway's ends touch walls and its inside is free of them (a real gap)."""
    m = load_world(HOSPITAL, "hospital").map
    walls = m.wall_segments()

    def dist(p, a, b):
        t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        return float(np.linalg.norm(p - (a + t * (b - a))))

    for k, (a, b) in enumerate(m.door_segments()):
        assert 0.5 <= np.linalg.norm(b - a) <= 1.0, k
        mid = (a + b) / 2
        assert min(dist(mid, *w) for w in walls) >= 0.39, k


def test_escape_2019_loads():
    w = load_world(ESCAPE, "escape")
    assert w.challenge == "escape" and w.map.cabinets == ()
    assert w.scenario.finish_line.tolist() == [[3.0, -3.0], [4.0, -3.0]]
    assert w.scenario.start == Pose(1.5, 2.2, 0.4)
    assert w.scenario.time_limit == 300.0
    assert "scenario" not in w.robot_view
    xmin, ymin, xmax, ymax = w.map.bounds()
    assert (xmin, ymin, xmax, ymax) == (-0.05, -4.0, 5.0, 3.5)


def test_robot_view_is_a_deep_copy():
    data = minimal()
    data["scenario"] = {"closed_doors": [0]}
    w = parse_world(data, SRC, "hospital")
    assert "scenario" not in w.robot_view
    w.robot_view["points"][0]["x"] = 99
    assert data["points"][0]["x"] == 0


# --- defaults and parsed values --------------------------------------------------------------------

def test_defaults():
    w = parse_world(minimal(), SRC, "hospital")
    s = w.scenario
    assert s.start == Pose(2.5, 1.5, 0.0)
    assert s.laser.beams == 1000 and s.laser.angle_min == -2.0 and s.laser.angle_max == 2.0
    assert s.laser == LaserSpec(1000, -2.0, 2.0, 0.01, 10.0, 0.01)
    assert s.odometry.drift == 0.002 and s.odometry.offset is None
    assert s.time_limit == 600.0
    assert s.closed_doors == () and s.objects == () and s.people == () and s.finish_line is None
    assert s.faults.laser_dropout == () and s.faults.laser_invalid == 0.0 and s.faults.block == ()
    assert s.footprint.tolist() == [[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]]
    assert parse_world(minimal_escape(), SRC, "escape").scenario.time_limit == 300.0


def test_map_arrays_and_ignored_keys():
    m = parse_map(minimal(), SRC)
    assert isinstance(m, GlobalMap)
    assert m.points.dtype == float and m.walls.dtype.kind == "i"
    assert m.wall_segments().shape == (8, 2, 2)
    assert m.wall_segments()[1].tolist() == [[4.0, 0.0], [4.0, 1.5]]
    assert m.door_segments().tolist() == [[[4.0, 1.5], [4.0, 2.5]]]
    assert m.nodes.tolist() == [[2.5, 1.5], [1.2, 3.0]]  # "a" ignored
    with pytest.raises(ValueError):
        m.points[0, 0] = 1.0  # shared by every block: read-only
    d = minimal()
    del d["doors"], d["nodes"], d["nodelinks"]
    m = parse_map(d, SRC)
    assert m.doors.shape == (0, 2) and m.door_segments().shape == (0, 2, 2)
    assert m.nodes is None and m.nodelinks is None


def test_start_and_start_area_mean_the_same():
    d = minimal()
    d["start"] = [d.pop("start_area")]
    a = parse_map(d, SRC).start_area
    b = parse_map(minimal(), SRC).start_area
    assert a.tolist() == b.tolist() == [[2, 1], [3, 1], [3, 2], [2, 2]]


def test_full_scenario_is_parsed():
    d = minimal()
    d["scenario"] = {
        "_comment": "ignored",
        "start": {"x": 1.0, "y": 2.0, "a": -0.5},
        "closed_doors": [0],
        "objects": [{"polygon": [[1, 1], [1, 1.5], [1.5, 1.5], [1.5, 1]]}],  # clockwise is fine
        "people": [{"path": [[0.5, 0.5]]}],
        "laser": {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356},
        "odometry": {"drift": 0.0, "offset": {"x": 10.0, "y": -3.0, "a": 1.0}},
        "time_limit": 120,
        "footprint": [[-0.2, -0.2], [0.2, -0.2], [0.0, 0.25]],
        "faults": {"laser_dropout": [[1, 2.5]], "laser_invalid": 0.1,
                   "odometry_jump": [{"t": 5, "dx": 0.1, "dy": 0, "da": 0.2}],
                   "close_door": [{"t": 7, "door": 0}],
                   "block": [{"t0": 1, "t1": 9, "polygon": [[2, 2], [2.5, 2], [2.5, 2.5]]}]},
    }
    s = parse_world(d, SRC, "hospital").scenario
    assert s.start == Pose(1.0, 2.0, -0.5) and s.closed_doors == (0,)
    assert s.people[0].path.tolist() == [[0.5, 0.5]] and s.people[0].speed == 0.4
    assert s.laser == LaserSpec(1081, -2.356, 2.356, 0.01, 10.0, 0.01)
    assert s.odometry.drift == 0.0 and s.odometry.offset == Pose(10.0, -3.0, 1.0)
    assert s.time_limit == 120.0 and s.footprint.shape == (3, 2)
    f = s.faults
    assert f.laser_dropout == ((1.0, 2.5),) and f.laser_invalid == 0.1
    assert (f.odometry_jump[0].t, f.odometry_jump[0].dx, f.odometry_jump[0].da) == (5.0, 0.1, 0.2)
    assert (f.close_door[0].t, f.close_door[0].door) == (7.0, 0)
    assert (f.block[0].t0, f.block[0].t1) == (1.0, 9.0) and f.block[0].polygon.shape == (3, 2)


# --- rejections: one case per rule, each naming the key and the index -----------------------------

def _set(path, value):
    def edit(d):
        *head, last = path
        for k in head:
            d = d[k]
        d[last] = value
    return edit


def _del(*path):
    def edit(d):
        *head, last = path
        for k in head:
            d = d[k]
        del d[last]
    return edit


def _scn(**kw):
    def edit(d):
        d.setdefault("scenario", {}).update(kw)
    return edit


def _both(*edits):
    def edit(d):
        for e in edits:
            e(d)
    return edit


def _outside_l(d):
    """Move the finalmap's start area below the right room: inside the bounding box, outside the walls."""
    for k, (x, y) in zip(range(56, 60), [(5, 0.5), (5, 1.5), (6, 1.5), (6, 0.5)]):
        d["points"][k] = {"x": x, "y": y}


OPEN_CAB = [[4, 5], [5, 6], [7, 4], [6, 7]]
STAR = [[0, 1], [0.59, -0.81], [-0.95, 0.31], [0.95, 0.31], [-0.59, -0.81]]
CONCAVE = [[0, 0], [2, 0], [1, 0.5], [2, 2], [0, 2]]

CASES = [
    # (id, edit, challenge, expected message parts)
    ("points-missing", _del("points"), "hospital", ["points: required"]),
    ("walls-missing", _del("walls"), "hospital", ["walls: required"]),
    ("unknown-top-key", _set(["wals"], []), "hospital", ["wals: unknown top-level key"]),
    ("point-not-number", _set(["points", 5, "x"], "abc"), "hospital",
     ["points[5].x: expected a number, got 'abc'"]),
    ("point-bool", _set(["points", 1, "y"], True), "hospital", ["points[1].y: expected a number"]),
    ("point-nan", _set(["points", 0, "x"], float("nan")), "hospital", ["points[0].x: expected a finite"]),
    ("point-inf", _set(["points", 2, "y"], float("inf")), "hospital", ["points[2].y: expected a finite"]),
    ("point-no-y", _del("points", 3, "y"), "hospital", ["points[3]: missing key 'y'"]),
    ("point-not-object", _set(["points", 4], [1, 2]), "hospital", ["points[4]: expected an object"]),
    ("wall-out-of-range", _set(["walls", 1], [1, 72]), "hospital",
     ["walls[1]: index 72 out of range (16 points)"]),
    ("wall-negative", _set(["walls", 0], [-1, 1]), "hospital", ["walls[0]: index -1 out of range"]),
    ("wall-same-index", _set(["walls", 2], [3, 3]), "hospital", ["walls[2]: zero-length"]),
    ("wall-same-coords", _both(lambda d: d["points"].append({"x": 0, "y": 0}),
                               lambda d: d["walls"].append([0, 16])), "hospital", ["walls[8]: zero-length"]),
    ("wall-not-pair", _set(["walls", 3], [1]), "hospital", ["walls[3]: expected an index pair"]),
    ("wall-float-index", _set(["walls", 4], [3, 0.0]), "hospital", ["walls[4]: expected an integer index"]),
    ("wall-bool-index", _set(["walls", 4], [True, 0]), "hospital", ["walls[4]: expected an integer index"]),
    ("walls-empty", _set(["walls"], []), "hospital", ["walls: needs at least 1"]),
    ("cabinets-missing", _del("cabinets"), "hospital", ["cabinets: a hospital map needs at least one cabinet"]),
    ("cabinets-empty", _set(["cabinets"], []), "hospital", ["cabinets: a hospital map needs at least one cabinet"]),
    ("cabinet-not-closed", lambda d: d["cabinets"].append(OPEN_CAB), "hospital",
     ["cabinets[1]: not closed (segment 1 ends at point 6, segment 2 starts at 7)"]),
    ("cabinet-not-closed-at-end", _set(["cabinets", 0, 3], [7, 5]), "hospital",
     ["cabinets[0]: not closed (segment 3 ends at point 5, segment 0 starts at 4)"]),
    ("cabinet-two-segments", _set(["cabinets", 0], [[4, 5], [5, 4]]), "hospital",
     ["cabinets[0]: a closed polygon needs at least 3 segments, got 2"]),
    ("cabinet-out-of-range", _set(["cabinets", 0, 2], [6, 99]), "hospital",
     ["cabinets[0][2]: index 99 out of range"]),
    ("cabinet-flat", _set(["cabinets", 0], [[1, 12], [12, 2], [2, 1]]), "hospital",
     ["cabinets[0]: encloses no area"]),
    ("door-out-of-range", _set(["doors", 0], [12, 16]), "hospital", ["doors[0]: index 16 out of range"]),
    ("door-zero-length", _set(["doors", 0], [12, 12]), "hospital", ["doors[0]: zero-length"]),
    ("start-and-start-area", _set(["start"], [[[8, 9], [9, 10], [10, 8]]]), "hospital",
     ["start: give start_area or start"]),
    ("start-area-not-closed", _set(["start_area", 3], [11, 9]), "hospital", ["start_area: not closed"]),
    ("start-two-polygons", _both(_del("start_area"), _set(["start"], [[[8, 9], [9, 10], [10, 8]]] * 2)),
     "hospital", ["start: expected a list holding one polygon"]),
    ("start-area-out-of-box", _both(*(_set(["points", k], {"x": x, "y": y}) for k, (x, y) in
                                      zip(range(8, 12), [(5, 1), (6, 1), (6, 2), (5, 2)]))),
     "hospital", ["start_area: its free region is not enclosed: it leaks out past the walls"]),
    ("nodes-without-links", _del("nodelinks"), "hospital", ["nodelinks: nodes and nodelinks come together"]),
    ("links-without-nodes", _del("nodes"), "hospital", ["nodes: nodes and nodelinks come together"]),
    ("nodelink-out-of-range", _set(["nodelinks", 0], [0, 2]), "hospital",
     ["nodelinks[0]: index 2 out of range (2 nodes)"]),
    ("node-not-number", _set(["nodes", 1, "x"], None), "hospital", ["nodes[1].x: expected a number"]),
    ("scenario-not-object", _set(["scenario"], []), "hospital", ["scenario: expected an object"]),
    ("scenario-unknown-key", _scn(strat={}), "hospital", ["scenario.strat: unknown key"]),
    ("start-missing-a", _scn(start={"x": 1, "y": 1}), "hospital", ["scenario.start: missing key 'a'"]),
    ("start-bad-x", _scn(start={"x": "1", "y": 1, "a": 0}), "hospital", ["scenario.start.x: expected a number"]),
    ("start-required", _del("start_area"), "hospital", ["scenario.start: required when the map has no start_area"]),
    ("closed-door-missing", _scn(closed_doors=[0, 7]), "hospital",
     ["scenario.closed_doors[1]: door 7 does not exist (1 doors)"]),
    ("closed-door-not-int", _scn(closed_doors=["0"]), "hospital",
     ["scenario.closed_doors[0]: expected an integer index"]),
    ("object-concave", _scn(objects=[{"polygon": CONCAVE}]), "hospital",
     ["scenario.objects[0].polygon: not a convex polygon"]),
    ("object-star", _scn(objects=[{"polygon": [[0, 0], [1, 0], [1, 1]]}, {"polygon": STAR}]), "hospital",
     ["scenario.objects[1].polygon: not a convex polygon"]),
    ("object-two-vertices", _scn(objects=[{"polygon": [[0, 0], [1, 0]]}]), "hospital",
     ["scenario.objects[0].polygon: needs at least 3"]),
    ("object-bad-vertex", _scn(objects=[{"polygon": [[0, 0], ["x", 0], [1, 1]]}]), "hospital",
     ["scenario.objects[0].polygon[1][0]: expected a number"]),
    ("object-no-polygon", _scn(objects=[{"poly": [[0, 0], [1, 0], [1, 1]]}]), "hospital",
     ["scenario.objects[0].poly: unknown key"]),
    ("person-speed-zero", _scn(people=[{"path": [[1, 1]], "speed": 0}]), "hospital",
     ["scenario.people[0].speed: must be > 0"]),
    ("person-radius-negative", _scn(people=[{"path": [[1, 1]]}, {"path": [[1, 1]], "radius": -0.1}]),
     "hospital", ["scenario.people[1].radius: must be > 0"]),
    ("person-empty-path", _scn(people=[{"path": []}]), "hospital", ["scenario.people[0].path: needs at least 1"]),
    ("person-unknown-key", _scn(people=[{"path": [[1, 1]], "speeed": 1}]), "hospital",
     ["scenario.people[0].speeed: unknown key"]),
    ("finish-degenerate", _scn(finish_line=[[1, 1], [1, 1]]), "hospital", ["scenario.finish_line: its two ends"]),
    ("finish-three-points", _scn(finish_line=[[1, 1], [2, 1], [3, 1]]), "hospital",
     ["scenario.finish_line: expected [[x1, y1], [x2, y2]]"]),
    ("laser-unknown-key", _scn(laser={"beam": 10}), "hospital", ["scenario.laser.beam: unknown key"]),
    ("laser-one-beam", _scn(laser={"beams": 1}), "hospital", ["scenario.laser.beams: expected an integer >= 2"]),
    ("laser-float-beams", _scn(laser={"beams": 10.5}), "hospital", ["scenario.laser.beams"]),
    ("laser-angles", _scn(laser={"angle_min": 1.0, "angle_max": 1.0}), "hospital",
     ["scenario.laser.angle_max: must be greater than angle_min"]),
    ("laser-range-min", _scn(laser={"range_min": -0.1}), "hospital", ["scenario.laser.range_min: must be >= 0"]),
    ("laser-range-max", _scn(laser={"range_min": 5, "range_max": 4}), "hospital",
     ["scenario.laser.range_max: must be greater than range_min"]),
    ("laser-noise", _scn(laser={"noise": -0.01}), "hospital", ["scenario.laser.noise: must be >= 0"]),
    ("odometry-drift", _scn(odometry={"drift": -1}), "hospital", ["scenario.odometry.drift: must be >= 0"]),
    ("odometry-offset", _scn(odometry={"offset": {"x": 0, "y": 0}}), "hospital",
     ["scenario.odometry.offset: missing key 'a'"]),
    ("odometry-unknown", _scn(odometry={"nosie": 1}), "hospital", ["scenario.odometry.nosie: unknown key"]),
    ("time-limit-zero", _scn(time_limit=0), "hospital", ["scenario.time_limit: must be > 0"]),
    ("footprint-two", _scn(footprint=[[0, 0], [1, 1]]), "hospital", ["scenario.footprint: needs at least 3"]),
    ("faults-unknown", _scn(faults={"laser_drop": []}), "hospital", ["scenario.faults.laser_drop: unknown key"]),
    ("dropout-reversed", _scn(faults={"laser_dropout": [[0, 1], [5, 3]]}), "hospital",
     ["scenario.faults.laser_dropout[1]: t0 must be before t1"]),
    ("dropout-not-pair", _scn(faults={"laser_dropout": [5]}), "hospital",
     ["scenario.faults.laser_dropout[0]: expected [t0, t1]"]),
    ("invalid-fraction", _scn(faults={"laser_invalid": 1.5}), "hospital",
     ["scenario.faults.laser_invalid: must be <= 1"]),
    ("jump-missing-da", _scn(faults={"odometry_jump": [{"t": 1, "dx": 0, "dy": 0}]}), "hospital",
     ["scenario.faults.odometry_jump[0]: missing key 'da'"]),
    ("jump-negative-t", _scn(faults={"odometry_jump": [{"t": -1, "dx": 0, "dy": 0, "da": 0}]}), "hospital",
     ["scenario.faults.odometry_jump[0].t: must be >= 0"]),
    ("close-door-missing", _scn(faults={"close_door": [{"t": 1, "door": 0}, {"t": 2, "door": 3}]}), "hospital",
     ["scenario.faults.close_door[1].door: door 3 does not exist (1 doors)"]),
    ("block-reversed", _scn(faults={"block": [{"t0": 5, "t1": 5, "polygon": [[0, 0], [1, 0], [1, 1]]}]}),
     "hospital", ["scenario.faults.block[0]: t0 must be before t1"]),
    ("block-concave", _scn(faults={"block": [{"t0": 0, "t1": 5, "polygon": CONCAVE}]}), "hospital",
     ["scenario.faults.block[0].polygon: not a convex polygon"]),
    ("escape-no-finish", _del("scenario", "finish_line"), "escape",
     ["scenario.finish_line: an escape world needs a finish line"]),
    ("escape-no-start", _del("scenario", "start"), "escape",
     ["scenario.start: required when the map has no start_area"]),
]


@pytest.mark.parametrize("edit, challenge, parts", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_rejections(edit, challenge, parts):
    data = minimal_escape() if challenge == "escape" else minimal()
    parse_world(copy.deepcopy(data), SRC, challenge)  # the unbroken dict is valid
    edit(data)
    with pytest.raises(WorldFileError) as err:
        parse_world(data, SRC, challenge)
    msg = str(err.value)
    assert msg.startswith(f"{SRC}: "), msg
    for part in parts:
        assert part in msg, msg


def test_start_area_outside_an_l_shaped_outline():
    """Inside the bounding box but outside the walls: its free region leaks, named with Group 2's key."""
    data = _finalmap()
    _outside_l(data)
    with pytest.raises(WorldFileError, match=r"^maps/x\.json: start: its free region is not enclosed"):
        parse_world(data, SRC, "hospital")
    parse_map(data, SRC, "escape")  # escape maps are never checked for this


def test_escape_needs_no_cabinets_but_hospital_does():
    d = minimal_escape()
    assert parse_world(d, SRC, "escape").map.cabinets == ()
    with pytest.raises(WorldFileError, match="cabinets: a hospital map needs at least one cabinet"):
        parse_map(d, SRC, "hospital")


def test_unknown_challenge():
    with pytest.raises(WorldFileError, match="unknown challenge 'maze'"):
        parse_world(minimal(), SRC, "maze")


def test_load_world_file_errors(tmp_path):
    with pytest.raises(WorldFileError, match="no such file"):
        load_world(tmp_path / "nope.json", "hospital")
    bad = tmp_path / "bad.json"
    bad.write_text('{"points": [}')
    with pytest.raises(WorldFileError, match=r"bad\.json: invalid JSON at line 1"):
        load_world(bad, "hospital")
    dup = tmp_path / "dup.json"
    dup.write_text('{"walls": [], "walls": []}')
    with pytest.raises(WorldFileError, match="duplicate key 'walls'"):
        load_world(dup, "hospital")
    top = tmp_path / "top.json"
    top.write_text("[1, 2]")
    with pytest.raises(WorldFileError, match="expected a JSON object at the top level"):
        load_world(top, "hospital")
    nan = tmp_path / "nan.json"
    d = minimal()
    d["points"][6]["y"] = math.nan
    nan.write_text(json.dumps(d))  # Python's json writes and reads NaN; the contract does not
    with pytest.raises(WorldFileError, match=r"nan\.json: points\[6\]\.y: expected a finite number"):
        load_world(nan, "hospital")
