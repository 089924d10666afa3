"""`Graph.shut_doorway` (emc/planner/graph.py) on maps/hospital_2019.json, with the roadmap of
the file's own nodes (as `load_world` hands it to the planner) and one built from the map:
shutting door 3 breaks exactly the links through it, adds its segment to the obstacles the
temporary start's links avoid (so a start right in front of it does not plan straight
through), `reset_links` forgets it, and a door that does not exist is an IndexError."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from emc.config import load_config
from emc.planner.graph import Graph
from emc.planner.roadmap import build_roadmap
from emc.segments import segment_distance
from sim.world import load_world

MAP_PATH = Path(__file__).resolve().parents[1] / "maps" / "hospital_2019.json"
CFG = load_config().roadmap
DOOR3 = 3
DOOR3_SEGMENT = np.array([[2.7, 5.2], [2.7, 6.0]])
EAST_OF_DOOR3 = np.array([3.0, 5.6])           # in the top corridor, facing the doorway


@pytest.fixture(scope="module", params=["file", "built"])
def roadmap_and_walls(request):
    gmap = load_world(MAP_PATH, "hospital").map
    if request.param == "built":
        gmap = dataclasses.replace(gmap, nodes=None, nodelinks=None)
    return build_roadmap(gmap, CFG), gmap.wall_segments()


def _graph(roadmap_and_walls) -> Graph:           # as PathPlanner._build_graph makes it
    roadmap, walls = roadmap_and_walls
    return Graph(roadmap, walls, CFG.clearance)


def _west_goal(g: Graph) -> int:
    """The node just west of door 3 (in the top-left room, level with the doorway)."""
    nodes = g.nodes
    west = np.flatnonzero((nodes[:, 0] < 2.7) & (np.abs(nodes[:, 1] - 5.6) < 0.05))
    return int(west[np.argmax(nodes[west, 0])])


def _through_door3(a: np.ndarray, b: np.ndarray) -> bool:
    return float(segment_distance(a[None], b[None], DOOR3_SEGMENT[0], DOOR3_SEGMENT[1])[0]) < 1e-9


def test_door_3_is_the_doorway_of_the_file(roadmap_and_walls):
    roadmap, _ = roadmap_and_walls
    assert len(roadmap.doors) == 5
    np.testing.assert_allclose(roadmap.doors[DOOR3], DOOR3_SEGMENT)
    assert roadmap.door_links[DOOR3]                    # some links go through it


def test_shutting_door_3_breaks_its_links_and_adds_its_segment(roadmap_and_walls):
    g = _graph(roadmap_and_walls)
    walls = g.obstacles()
    assert walls.shape == (len(g.walls), 2, 2)
    g.shut_doorway(DOOR3)
    through = {tuple(sorted(int(v) for v in g.links[k])) for k in g.roadmap.door_links[DOOR3]}
    assert g.broken == through and g.shut == {DOOR3}
    for i, j in through:                               # each really crosses the doorway
        assert _through_door3(g.nodes[i], g.nodes[j])
    obstacles = g.obstacles()
    assert obstacles.shape == (len(g.walls) + 1, 2, 2)
    np.testing.assert_array_equal(obstacles[:-1], walls)
    np.testing.assert_allclose(obstacles[-1], DOOR3_SEGMENT)


def test_a_start_in_front_of_shut_door_3_does_not_plan_through_it(roadmap_and_walls):
    g = _graph(roadmap_and_walls)
    goal = _west_goal(g)
    open_path = g.plan(EAST_OF_DOOR3, goal)
    assert open_path is not None and g.nodes[open_path[0], 0] < 2.7     # open: straight through
    g.shut_doorway(DOOR3)
    path = g.plan(EAST_OF_DOOR3, goal)
    assert path is not None and path[-1] == goal
    assert g.nodes[path[0], 0] > 2.7                   # the first node is on this side
    assert not _through_door3(EAST_OF_DOOR3, g.nodes[path[0]])
    for a, b in zip(path, path[1:]):
        assert not _through_door3(g.nodes[a], g.nodes[b])
    assert g.path_length(path, EAST_OF_DOOR3) > g.path_length(open_path, EAST_OF_DOOR3) + 5.0


def test_reset_links_forgets_the_shut_door(roadmap_and_walls):
    g = _graph(roadmap_and_walls)
    goal = _west_goal(g)
    open_path = g.plan(EAST_OF_DOOR3, goal)
    g.shut_doorway(DOOR3)
    g.reset_links()
    assert g.broken == set() and g.shut == set()
    np.testing.assert_array_equal(g.obstacles(), g.walls)
    assert g.plan(EAST_OF_DOOR3, goal) == open_path


@pytest.mark.parametrize("door", [5, -1, 99])
def test_a_door_that_does_not_exist_is_an_index_error(roadmap_and_walls, door):
    g = _graph(roadmap_and_walls)
    with pytest.raises(IndexError):
        g.shut_doorway(door)
    assert g.broken == set() and g.shut == set()
