"""The built roadmap connects every cabinet of a map of any size: generated course-like
hospitals (outlined 0.2 m walls, furniture, 0.6-1.0 m doorways) from 10 to 30 m across, and the
course's own maze heightmap."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from emc.config import load_config
from emc.map.world import load_any_world
from emc.planner.roadmap import build_roadmap
from sim.world import parse_world
from sim.hospital_gen import generate_hospital

CFG = load_config().roadmap
MAZE = "maps/course/maze_legacy.yaml"


def _component_of(roadmap) -> np.ndarray:
    n = len(roadmap.nodes)
    links = roadmap.links
    graph = coo_matrix((np.ones(len(links)), (links[:, 0], links[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _nearest_node(roadmap, xy) -> int:
    return int(np.argmin(np.linalg.norm(roadmap.nodes - np.asarray(xy), axis=1)))


@pytest.mark.parametrize("seed", [0, 3, 8, 16, 19, 42])     # 10 x 8 m to 29 x 26 m, 158 to 1,265 faces
def test_every_cabinet_of_a_generated_hospital_is_on_the_start_s_component(seed):
    world = parse_world(generate_hospital(seed), f"generated {seed}", "hospital")
    rm = build_roadmap(world.map, CFG)
    label = _component_of(rm)
    start = rm.start_node
    assert start is not None
    for cabinet, node in rm.cabinet_nodes.items():
        assert label[node] == label[start], f"cabinet {cabinet} is cut off from the start area"
    # and a doorway's two sides are linked through it
    for door, (a, b) in rm.door_nodes.items():
        assert label[a] == label[b], f"doorway {door}"


def test_the_course_maze_is_connected_from_its_start_to_its_cabinet():
    world = load_any_world(MAZE, "hospital")
    rm = build_roadmap(world.map, CFG)
    label = _component_of(rm)
    start = _nearest_node(rm, (world.scenario.start.x, world.scenario.start.y))
    assert all(label[node] == label[start] for node in rm.cabinet_nodes.values())
