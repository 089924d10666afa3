"""A doorway seen shut and not yet asked is a bet (emc/planner/door_toll.py): its toll is the
asking plus the unopened share of the way round from its near side; with no way round it is
only the asking. On the 2019 map without its roadmap, door 3 seen shut from the start room's
door is gone round at once (the way south is hardly longer), and asked from right in front."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from emc.config import load_config
from emc.geometry import Pose
from emc.global_map import parse_map
from emc.planner.door_toll import door_toll
from emc.planner.graph import Graph
from emc.planner.path_planner import PathPlanner
from emc.planner.roadmap import Roadmap
from emc.segments import segment_distance
from emc.world_model import Mode, WorldModel
from sim.variants import HOSPITAL_2019, without_roadmap

CONFIG = load_config()
DOOR3 = 3


def _ring_graph(door_links: dict[int, list[int]]) -> Graph:
    """Four nodes on a unit square, 0-1-2-3-0; link k joins node k to node k+1."""
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    links = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    roadmap = Roadmap(nodes=nodes, links=links, cabinet_nodes={}, cabinet_headings={}, door_links=door_links,
                      source="built", doors=np.zeros((len(door_links), 2, 2)))
    return Graph(roadmap, np.zeros((0, 2, 2)), 0.1)


def test_the_toll_is_the_asking_plus_the_unopened_share_of_the_way_round():
    graph = _ring_graph({0: [0]})          # the doorway on link 0-1; the goal is node 1
    # near side: node 0 (1 m through the doorway, 3 m round by 3-2-1): detour 2 m
    assert door_toll(graph, 0, 1, 0.5, 1.5) == pytest.approx(1.5 + 0.5 * 2.0)
    assert door_toll(graph, 0, 1, 0.0, 1.5) == pytest.approx(1.5 + 2.0)
    assert door_toll(graph, 0, 1, 1.0, 1.5) == pytest.approx(1.5)    # sure to open: only the asking


def test_with_no_way_round_only_the_asking_is_charged():
    graph = _ring_graph({0: [0]})
    graph.break_link(1, 2)
    graph.break_link(0, 3)                 # node 1 is reached only through the doorway
    assert door_toll(graph, 0, 1, 0.5, 1.5) == pytest.approx(1.5)


def test_computing_a_toll_leaves_the_graph_as_it_was():
    graph = _ring_graph({0: [0], 1: [2]})
    graph.set_toll(0, 7.0)
    graph.set_toll(1, 0.25)
    door_toll(graph, 0, 1, 0.5, 1.5)
    assert graph.toll == {0: 7.0, 1: 0.25} and not graph.broken


def _planned(pose: Pose, shut: set[int], config=CONFIG) -> tuple[PathPlanner, WorldModel]:
    """A route to cabinet 0 on the 2019 map without its roadmap, planned at `pose` with the
    doorways `shut` seen shut."""
    data = without_roadmap(json.loads(Path(HOSPITAL_2019).read_text()))
    world = WorldModel(cabinets_to_visit=[0], current_cabinet=0)
    world.global_map = parse_map(data, source="2019 without nodes", challenge="hospital")
    world.pose = world.map_pose = pose
    world.shut_doors = set(shut)
    planner = PathPlanner(config)
    world.planner_mode = Mode.PP_MODE_PLAN
    planner.step(world)
    return planner, world


def _planner_seeing_door_3_shut(pose: Pose, config=CONFIG) -> tuple[PathPlanner, WorldModel]:
    return _planned(pose, {DOOR3}, config)


def _through_door_3(planner: PathPlanner, pose: Pose) -> bool:
    """Whether the planned polyline, from the robot through the route's nodes, crosses door 3."""
    door = planner.graph.roadmap.doors[DOOR3]
    points = np.vstack([[pose.x, pose.y], planner.graph.roadmap.nodes[planner._route]])
    return bool(np.any(segment_distance(points[:-1], points[1:], door[0], door[1]) < 1e-9))


def test_seen_shut_from_afar_with_a_way_round_hardly_longer_it_is_gone_round():
    pose = Pose(5.47, 4.47, math.pi / 2)                                      # leaving the start room
    planner, _ = _planner_seeing_door_3_shut(pose)
    assert not _through_door_3(planner, pose)


def test_a_door_likelier_to_open_is_asked_from_in_front_and_still_gone_round_from_afar():
    # through door 3 saves 3.0 m from its near side: at a chance of 0.8 the bet is worth it
    # from in front (4.8 m + toll 2.1 m against 7.8 m round) but not from the start room's
    # door (7.6 m + 2.1 m against 9.6 m)
    likely = dataclasses.replace(CONFIG, hospital=dataclasses.replace(CONFIG.hospital, door_open_chance=0.8))
    front, far = Pose(3.1, 5.6, math.pi), Pose(5.47, 4.47, math.pi / 2)     # 0.4 m from its line; 2.8 m
    assert _through_door_3(_planner_seeing_door_3_shut(front, likely)[0], front)
    assert not _through_door_3(_planner_seeing_door_3_shut(far, likely)[0], far)


def test_a_route_planned_before_the_doorway_was_seen_shut_is_planned_again():
    pose = Pose(5.47, 4.47, math.pi / 2)
    planner, world = _planned(pose, set())
    assert _through_door_3(planner, pose)            # open, the short way is through door 3
    world.shut_doors = {DOOR3}                       # seen shut while following
    world.planner_mode = Mode.PP_MODE_FOLLOW
    planner.step(world)
    assert not _through_door_3(planner, pose)


def test_a_doorway_seen_shut_and_open_by_turns_does_not_swing_the_route():
    pose = Pose(5.47, 4.47, math.pi / 2)
    planner, world = _planned(pose, set())
    world.planner_mode = Mode.PP_MODE_FOLLOW
    world.shut_doors = {DOOR3}
    planner.step(world)
    round_route = list(planner._route)
    assert not _through_door_3(planner, pose)
    for seen in (set(), {DOOR3}, set(), {DOOR3}):   # at a slant, one scan shut, the next open
        world.shut_doors = seen
        planner.step(world)
        assert planner._route is not None and list(planner._route) == round_route
