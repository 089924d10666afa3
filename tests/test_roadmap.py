"""The hospital roadmap (nodes and links), the graph over it (Dijkstra, break and reset
links) and the hospital bound, on the 2019 map: with Group 2's own nodes, built from the map,
and built with the doors found as wall gaps."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from emc.config import RoadmapConfig, load_config
from emc.planner.graph import Graph
from emc.planner.roadmap import Roadmap, build_roadmap, map_obstacles
from emc.global_map import map_free_region
from emc.global_map import parse_map
from sim.world import parse_world
from sim.bound import PICO_TOP_SPEED
from sim.hospital_bound import hospital_bound, hospital_obstacles
from sim.visibility import CAST_TOL, relaxed_clearance
from sim.judge import is_visit, point_in_polygon, side_of_line

MAP_PATH = Path(__file__).resolve().parents[1] / "maps" / "hospital_2019.json"
CFG: RoadmapConfig = load_config().roadmap
# the built roadmap checks clearance on a raster: up to half a cell's diagonal closer than exact
RASTER_SLACK = 0.5 * 2 ** 0.5 * CFG.resolution + 1e-6
START = np.array([5.0, 2.5])          # the centre of the 2019 start area (and the scenario's start)
DOOR3 = 3                             # the top-left room's entrance from the top corridor, [39, 12]


def _data() -> dict:
    return json.loads(MAP_PATH.read_text())


def _without(*keys: str) -> dict:
    data = _data()
    for k in keys:
        data.pop(k)
    return data


@pytest.fixture(scope="module")
def group2():
    gmap = parse_map(_data(), "group2")
    return gmap, build_roadmap(gmap, CFG)


@pytest.fixture(scope="module")
def built():
    gmap = parse_map(_without("nodes", "nodelinks"), "built")
    return gmap, build_roadmap(gmap, CFG)


@pytest.fixture(scope="module")
def gaps():
    gmap = parse_map(_without("nodes", "nodelinks", "doors"), "gaps")
    return gmap, build_roadmap(gmap, CFG)


def _graph(gmap, roadmap) -> Graph:
    return Graph(roadmap, map_obstacles(gmap), CFG.clearance)


# ------------------------------------------------------------------------ brute-force checks

def _point_distance(p: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """(N,) distance from points (N, 2) to the nearest segment, one segment at a time."""
    best = np.full(len(p), np.inf)
    for a, b in segs:
        ab = b - a
        t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (a + t[:, None] * ab), axis=1))
    return best


def _samples(a: np.ndarray, b: np.ndarray, step: float = 0.005) -> np.ndarray:
    n = max(2, int(math.ceil(np.linalg.norm(b - a) / step)) + 1)
    return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)


def _crosses(p1, p2, q1, q2) -> bool:
    """Segments p1p2 and q1q2 share a point (orientation test, touching included)."""
    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 0 if abs(v) < 1e-12 else (1 if v > 0 else -1)

    def on(a, b, c):
        return min(a[0], b[0]) - 1e-12 <= c[0] <= max(a[0], b[0]) + 1e-12 and \
            min(a[1], b[1]) - 1e-12 <= c[1] <= max(a[1], b[1]) + 1e-12
    o1, o2, o3, o4 = orient(p1, p2, q1), orient(p1, p2, q2), orient(q1, q2, p1), orient(q1, q2, p2)
    if o1 != o2 and o3 != o4:
        return True
    return (o1 == 0 and on(p1, p2, q1)) or (o2 == 0 and on(p1, p2, q2)) or \
        (o3 == 0 and on(q1, q2, p1)) or (o4 == 0 and on(q1, q2, p2))


def _wall_free(points: list[np.ndarray], segs: np.ndarray) -> bool:
    return not any(_crosses(a, b, q1, q2) for a, b in zip(points, points[1:]) for q1, q2 in segs)


def _components(roadmap: Roadmap) -> np.ndarray:
    n = len(roadmap.nodes)
    adj = coo_matrix((np.ones(len(roadmap.links)), (roadmap.links[:, 0], roadmap.links[:, 1])), shape=(n, n))
    return connected_components(adj, directed=False)[1]


def _uses_door(roadmap: Roadmap, path: list[int], door: int) -> bool:
    through = {tuple(roadmap.links[k]) for k in roadmap.door_links[door]}
    return any((min(a, b), max(a, b)) in through for a, b in zip(path, path[1:]))


# ------------------------------------------------------------------------ the map's own nodes

def test_group2_nodes_are_kept(group2):
    gmap, rm = group2
    assert rm.source == "map"
    assert len(rm.nodes) == 20 and np.array_equal(rm.nodes, gmap.nodes)
    file_links = {tuple(sorted(map(int, link))) for link in gmap.nodelinks}
    assert {tuple(link) for link in rm.links} == file_links          # none of Group 2's crosses a wall
    assert set(rm.kinds) == {"map"}


def test_group2_every_cabinet_has_a_node_in_its_square(group2):
    gmap, rm = group2
    assert sorted(rm.cabinet_nodes) == [0, 1, 2, 3]
    assert rm.cabinet_nodes == {0: 0, 1: 1, 2: 2, 3: 3}               # Group 2 numbered them so
    for c, k in rm.cabinet_nodes.items():
        assert point_in_polygon(rm.nodes[k], gmap.cabinet_visit_square(c))
        x, y = rm.nodes[k]
        assert is_visit(x, y, rm.cabinet_headings[c], gmap.cabinet_visit_square(c), gmap.cabinet_front(c))


def test_group2_door_links(group2):
    _, rm = group2
    # each doorway of the 2019 map has exactly one of Group 2's links through it
    assert {d: [tuple(rm.links[k]) for k in ks] for d, ks in rm.door_links.items()} == \
        {0: [(6, 7)], 1: [(8, 9)], 2: [(4, 5)], 3: [(10, 11)], 4: [(12, 13)]}


def test_a_missing_cabinet_node_is_added_and_linked():
    data = _data()
    data["nodes"][3] = {"x": 6.3, "y": 3.7}             # cabinet 3's node moved out of its square
    gmap = parse_map(data, "moved")
    rm = build_roadmap(gmap, CFG)
    assert len(rm.nodes) == 21 and rm.cabinet_nodes[3] == 20 and rm.kinds[20] == "cabinet"
    square = gmap.cabinet_visit_square(3)
    assert np.allclose(rm.nodes[20], square.mean(axis=0))           # the square's centre
    linked = {int(j) for i, j in rm.links if i == 20} | {int(i) for i, j in rm.links if j == 20}
    assert 3 in linked                                              # straight above it, in plain sight
    assert 17 not in linked             # (5.6, 3.2): that link would skim along the front, 0.2 m off
    g = _graph(gmap, rm)
    path = g.plan(START, 20)
    assert path is not None and path[-1] == 20


def test_a_map_link_through_a_wall_is_dropped():
    data = _data()
    data["nodelinks"].append([0, 1])                    # (0.4, 3.2) to (0.4, 0.8): through the wall at y = 2
    gmap = parse_map(data, "bad link")
    rm = build_roadmap(gmap, CFG)
    assert (0, 1) not in {tuple(link) for link in rm.links}
    assert len(rm.links) == 31


# ------------------------------------------------------------------------ built from the map

@pytest.mark.parametrize("name", ["built", "gaps"])
def test_built_every_doorway_has_a_node_on_each_side_and_a_link_through(name, request):
    gmap, rm = request.getfixturevalue(name)
    assert rm.source == "built"
    assert len(rm.doors) == 5 and sorted(rm.door_nodes) == [0, 1, 2, 3, 4]
    links = {tuple(link) for link in rm.links}
    for d, (a, b) in rm.door_nodes.items():
        sides = side_of_line(rm.nodes[[a, b]], rm.doors[d])
        assert sides[0] * sides[1] == -1                             # one on each side
        assert (min(a, b), max(a, b)) in links
        k = [tuple(rm.links[k]) for k in rm.door_links[d]]
        assert (min(a, b), max(a, b)) in k


def test_gaps_are_the_maps_doors(gaps):
    gmap, rm = gaps
    assert len(rm.doors) == 5
    listed = gmap.points[np.array(_data()["doors"])]                # (5, 2, 2), the doors we removed
    for door in rm.doors:
        d = np.linalg.norm(listed.mean(axis=1) - door.mean(axis=0), axis=1)
        k = int(np.argmin(d))
        assert d[k] < 0.15
        u = door[1] - door[0]
        v = listed[k][1] - listed[k][0]
        assert abs(u[0] * v[1] - u[1] * v[0]) / (np.linalg.norm(u) * np.linalg.norm(v)) < 0.05   # parallel
        assert 0.75 < np.linalg.norm(u) < 0.95


@pytest.mark.parametrize("name", ["built", "gaps"])
def test_built_cabinets_and_start_are_connected(name, request):
    gmap, rm = request.getfixturevalue(name)
    assert sorted(rm.cabinet_nodes) == [0, 1, 2, 3]
    for c, k in rm.cabinet_nodes.items():
        square = gmap.cabinet_visit_square(c)
        assert point_in_polygon(rm.nodes[k], square)
        assert np.allclose(rm.nodes[k], square.mean(axis=0))         # at the centre (depth 0.5)
        x, y = rm.nodes[k]
        assert is_visit(x, y, rm.cabinet_headings[c], square, gmap.cabinet_front(c))
    assert rm.start_node is not None and np.allclose(rm.nodes[rm.start_node], START)
    label = _components(rm)
    assert len({label[k] for k in [*rm.cabinet_nodes.values(), rm.start_node]}) == 1


@pytest.mark.parametrize("name", ["built", "gaps"])
def test_built_links_keep_clearance(name, request):
    gmap, rm = request.getfixturevalue(name)
    walls = gmap.wall_segments().astype(float)
    obstacles = map_obstacles(gmap)
    own = np.minimum(_point_distance(rm.nodes, obstacles), CFG.clearance)
    narrow = np.array([k == "narrow" for k in rm.kinds])
    # every node is clear of the walls (a narrow node, in a passage too tight for that, by
    # door_clearance) and reachable from the start area
    node_need = np.where(narrow, CFG.door_clearance, CFG.clearance)
    assert np.all(_point_distance(rm.nodes, walls) >= node_need - RASTER_SLACK)
    assert np.all(map_free_region(gmap, gmap.start_area).contains(rm.nodes))
    door_pairs = {tuple(sorted(p)) for p in rm.door_nodes.values()}
    for i, j in rm.links:
        p = _samples(rm.nodes[i], rm.nodes[j])
        tight = narrow[i] or narrow[j] or (min(i, j), max(i, j)) in door_pairs
        link_need = CFG.door_clearance if tight else CFG.clearance
        assert _point_distance(p, walls).min() >= link_need - RASTER_SLACK
        # cabinets: the full clearance, but near a cabinet node only the node's own distance
        d = _point_distance(p, obstacles)
        need = np.full(len(p), link_need)
        for end in (i, j):
            near = np.linalg.norm(p - rm.nodes[end], axis=1) <= link_need
            need[near] = np.minimum(need[near], own[end])
        assert np.all(d >= need - RASTER_SLACK)


@pytest.mark.parametrize("name", ["built", "gaps", "group2"])
def test_door_links_are_exactly_the_links_through_each_door(name, request):
    _, rm = request.getfixturevalue(name)
    for d, door in enumerate(rm.doors):
        through = {k for k, (i, j) in enumerate(rm.links) if _crosses(rm.nodes[i], rm.nodes[j], *door)}
        assert set(rm.door_links[d]) == through and through


def test_free_region_on_the_2019_map(built):
    gmap, _ = built
    pts = np.array([[1.25, 3.1], [3.5, 3.0], [5.5, 5.5], [0.4, 2.1], [5.5, 1.0], [4.4, 3.0], [-1.0, 3.0]])
    assert map_free_region(gmap, gmap.start_area).contains(pts).tolist() == [True, True, True, False, False,
                                                                              False, False]


def test_a_narrow_door_still_gets_its_link():
    # two 2 m rooms joined by a 0.5 m door in a 0.2 m wall: too narrow for clearance 0.27 (each
    # jamb 0.25 from the centre line), wide enough for door_clearance 0.22
    pts = [(0, 0), (4.2, 0), (4.2, 2), (0, 2), (2, 0), (2, 0.75), (2.2, 0.75), (2.2, 0),
           (2, 2), (2, 1.25), (2.2, 1.25), (2.2, 2)]
    data = {"points": [{"x": float(x), "y": float(y)} for x, y in pts],
            "walls": [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [8, 9], [9, 10], [10, 11]],
            "doors": [[5, 9]]}
    gmap = parse_map(data, "narrow", challenge="escape")
    rm = build_roadmap(gmap, CFG)
    a, b = rm.door_nodes[0]
    assert (min(a, b), max(a, b)) in {tuple(link) for link in rm.links}
    assert len(set(_components(rm))) == 1
    # and without the fallback the two rooms would not be joined
    strict = build_roadmap(gmap, dataclasses.replace(CFG, door_clearance=CFG.clearance))
    assert len(set(_components(strict))) == 2


def test_config_section():
    c = load_config().roadmap
    assert c.clearance == 0.27 and c.door_side_distance == 0.4 and c.spread_spacing == 0.8
    assert c.max_link_length == 2.5 and c.cabinet_node_depth == 0.5


# ------------------------------------------------------------------------ the graph

@pytest.mark.parametrize("name", ["group2", "built", "gaps"])
def test_plan_from_the_start_area_to_every_cabinet(name, request):
    gmap, rm = request.getfixturevalue(name)
    g = _graph(gmap, rm)
    walls = map_obstacles(gmap)
    for c, goal in rm.cabinet_nodes.items():
        path = g.plan(START, goal)
        assert path is not None and path[-1] == goal
        pts = [START, *rm.nodes[path]]
        assert _wall_free(pts, walls)
        assert g.path_length(path, START) >= np.linalg.norm(rm.nodes[goal] - START)


@pytest.mark.parametrize("name", ["group2", "built"])
def test_breaking_door_3_goes_the_other_way_and_reset_restores(name, request):
    gmap, rm = request.getfixturevalue(name)
    g = _graph(gmap, rm)
    goal = rm.cabinet_nodes[2]
    short = g.plan(START, goal)
    assert _uses_door(rm, short, DOOR3)
    for k in rm.door_links[DOOR3]:
        g.break_link(*rm.links[k])
    around = g.plan(START, goal)
    assert around is not None and not _uses_door(rm, around, DOOR3)
    assert _uses_door(rm, around, 1)                          # into the room from below instead
    assert g.path_length(around, START) > g.path_length(short, START) + 2.0
    g.reset_links()
    assert g.broken == set() and g.plan(START, goal) == short


@pytest.mark.parametrize("name", ["group2", "built", "gaps"])
def test_break_links_crossing_door_3_breaks_exactly_its_links(name, request):
    gmap, rm = request.getfixturevalue(name)
    g = _graph(gmap, rm)
    door = gmap.door_segments()[DOOR3] if len(gmap.doors) else rm.doors[DOOR3]
    broken = g.break_links_crossing(door[0], door[1])
    expected = {tuple(int(x) for x in rm.links[k]) for k in rm.door_links[DOOR3]}
    assert set(broken) == expected == g.broken and len(broken) == len(expected)
    assert g.break_links_crossing(door[0], door[1]) == []     # nothing new the second time
    path = g.plan(START, rm.cabinet_nodes[2])
    assert path is not None and not _uses_door(rm, path, DOOR3)


def test_a_start_in_front_of_a_shut_door_does_not_plan_through_it(built):
    gmap, rm = built
    g = _graph(gmap, rm)
    door = gmap.door_segments()[DOOR3]
    here = np.array([3.2, 5.6])                               # in the corridor, facing door 3
    before = g.plan(here, rm.cabinet_nodes[2])
    assert not _wall_free([here, *rm.nodes[before]], door[None])    # straight through door 3
    g.break_links_crossing(door[0], door[1])
    path = g.plan(here, rm.cabinet_nodes[2])
    assert path is not None
    pts = [here, *rm.nodes[path]]
    assert _wall_free(pts, np.concatenate([map_obstacles(gmap), door[None]]))
    g.reset_links()
    assert g.blocked == []


@pytest.mark.parametrize("name", ["group2", "built"])
def test_no_path_after_breaking_every_link_into_a_room(name, request):
    gmap, rm = request.getfixturevalue(name)
    g = _graph(gmap, rm)
    goal = rm.cabinet_nodes[2]                                # in the top-left room: doors 1 and 3
    for d in (1, DOOR3):
        for k in rm.door_links[d]:
            g.break_link(*rm.links[k])
    assert g.plan(START, goal) is None
    assert g.path_length(None, START) == math.inf
    g.reset_links()
    assert g.plan(START, goal) is not None


def test_break_link_needs_a_link(group2):
    gmap, rm = group2
    g = _graph(gmap, rm)
    with pytest.raises(ValueError):
        g.break_link(0, 1)
    with pytest.raises(IndexError):
        g.plan(START, 99)


def test_the_start_falls_back_to_a_smaller_clearance():
    # a room with a wall stub from (2, 0) to (2, 2); the only node is seen past the stub's end
    pts = [(0, 0), (4, 0), (4, 4), (0, 4), (2, 0), (2, 2)]
    gmap = parse_map({"points": [{"x": float(x), "y": float(y)} for x, y in pts],
                      "walls": [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5]]}, "stub", challenge="escape")
    rm = Roadmap(nodes=np.array([[3.0, 2.15]]), links=np.zeros((0, 2), dtype=int), cabinet_nodes={},
                 cabinet_headings={}, door_links={}, source="built")
    g = _graph(gmap, rm)
    first, used = g.start_links(np.array([1.0, 2.15]))        # passes the stub's end 0.15 m away
    assert first.tolist() == [0] and used == pytest.approx(CFG.clearance / 2)
    assert g.plan(np.array([1.0, 2.15]), 0) == [0]
    first, used = g.start_links(np.array([1.0, 2.05]))        # 0.05 m away: only "not through it"
    assert first.tolist() == [0] and used == 0.0
    assert g.plan(np.array([1.0, 1.0]), 0) is None            # the only line goes through the stub
    assert g.plan(np.array([3.0, 3.0]), 0) == [0]             # in plain sight


# ------------------------------------------------------------------------ the hospital bound

@pytest.fixture(scope="module")
def world():
    return parse_world(_data(), "hospital_2019", "hospital")


def _bound_checks(world, result, requested, clearance=0.1):
    path = np.array(result["path"])
    assert np.allclose(path[0], START)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    assert result["path_length_m"] == pytest.approx(seg.sum())
    assert sum(result["legs"]) == pytest.approx(result["path_length_m"])
    assert len(result["legs"]) == len(requested) == len(result["visits"])
    for c, v in zip(requested, result["visits"]):
        assert point_in_polygon(np.array(v), world.map.cabinet_visit_square(c))
    obstacles = hospital_obstacles(world)
    # the graph bends on rings inscribed in the clearance circles (a lower bound): its legs keep
    # the rings' inradius; the visit points keep the full clearance
    for a, b in zip(path, path[1:]):
        assert _point_distance(_samples(a, b), obstacles).min() >= relaxed_clearance(clearance) - CAST_TOL
    assert _point_distance(np.array(result["visits"]).reshape(-1, 2), obstacles).min() >= clearance - 1e-9
    # at PICO's top speed, the diagonal of its per-axis caps; turning costs a holonomic base nothing
    assert result["bound_s"] == pytest.approx(result["path_length_m"] / PICO_TOP_SPEED)


def test_hospital_bound_0_1_3(world):
    r = hospital_bound(world, [0, 1, 3])
    assert math.isfinite(r["bound_s"]) and r["turn_rad"] > 0
    _bound_checks(world, r, [0, 1, 3])
    # a route that keeps the full 0.1 m everywhere is 19.044 m long (bent on rings round the
    # clearance circles instead of inside them): the bound's is a little shorter, never longer
    assert 18.9 < r["path_length_m"] < 19.044
    assert r["bound_s"] == pytest.approx(26.83, abs=0.01)
    stops = [START, *map(np.array, r["visits"])]
    straight = sum(np.linalg.norm(b - a) for a, b in zip(stops, stops[1:]))
    assert r["path_length_m"] > straight + 1.0                 # walls force the way round


def test_hospital_bound_door_3_shut_is_longer(world):
    data = _data()
    data["scenario"]["closed_doors"] = []
    open_world = parse_world(data, "open", "hospital")
    shut = hospital_bound(world, [2])                          # the default scenario shuts door 3
    opened = hospital_bound(open_world, [2])
    _bound_checks(world, shut, [2])
    _bound_checks(open_world, opened, [2])
    assert shut["path_length_m"] > opened["path_length_m"] + 2.0
    door3 = world.map.door_segments()[DOOR3]
    assert _wall_free([np.array(p) for p in shut["path"]], door3[None])
    assert not _wall_free([np.array(p) for p in opened["path"]], door3[None])


def test_hospital_bound_edge_cases(world):
    assert hospital_bound(world, [])["path_length_m"] == 0.0
    with pytest.raises(ValueError):
        hospital_bound(world, [7])
    # a box over cabinet 3's whole visit square makes the visit impossible
    data = _data()
    data["scenario"]["objects"].append({"polygon": [[6.05, 3.02], [6.55, 3.02], [6.55, 3.5], [6.05, 3.5]]})
    blocked = parse_world(data, "blocked", "hospital")
    assert hospital_bound(blocked, [3])["bound_s"] == math.inf
