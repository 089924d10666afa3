"""Round a corner or through a doorway the planner heads for the farthest point of the route
that the robot can drive to straight, partway along a leg when the leg's end node is out of
reach (path_planner._shortcut): on the 2019 map without its roadmap, leaving cabinet 0 for
cabinet 1 through door 0, a robot that drives straight at each target in turn goes round the
doorway's corners on a shorter way than through the route's nodes."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from emc.config import load_config
from emc.geometry import Pose
from emc.global_map import parse_map
from emc.planner.path_planner import PathPlanner
from emc.planner.route import straight_reach
from emc.world_model import Mode, WorldModel
from sim.variants import HOSPITAL_2019, without_roadmap

CONFIG = load_config()


def _in_door_0() -> tuple[PathPlanner, WorldModel, Pose]:
    data = without_roadmap(json.loads(Path(HOSPITAL_2019).read_text()))
    world = WorldModel(cabinets_to_visit=[1], current_cabinet=1)
    world.global_map = parse_map(data, source="2019 without nodes", challenge="hospital")
    pose = world.pose = world.map_pose = Pose(0.6, 3.0, math.pi)         # at cabinet 0, facing it
    planner = PathPlanner(CONFIG)
    world.planner_mode = Mode.PP_MODE_PLAN
    planner.step(world)
    world.planner_mode = Mode.PP_MODE_FOLLOW
    for _ in range(CONFIG.hospital.shortcut_every):
        planner.step(world)
    return planner, world, pose


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def test_the_target_is_a_point_partway_along_a_leg_that_can_be_driven_to_straight():
    planner, world, pose = _in_door_0()
    nodes = planner.graph.roadmap.nodes
    target = np.array((world.next_node.x, world.next_node.y))
    assert np.linalg.norm(nodes - target, axis=1).min() > 0.05          # not a node
    a, b = nodes[planner._route[planner._index - 1]], nodes[planner._route[planner._index]]
    along = float(np.dot(target - a, b - a) / np.dot(b - a, b - a))
    off = (b - a)[0] * (target - a)[1] - (b - a)[1] * (target - a)[0]
    assert 0.0 < along < 1.0 and abs(off) / np.linalg.norm(b - a) < 1e-9      # on the leg
    here = np.array((pose.x, pose.y))
    assert straight_reach(planner.graph.roadmap.clearance, here, target[None], CONFIG.hospital.shortcut_clearance,
                          np.zeros((0, 2, 2))) == 1


def test_driven_target_by_target_the_way_is_shorter_than_through_the_nodes():
    planner, world, pose = _in_door_0()
    nodes = planner.graph.roadmap.nodes
    by_nodes = np.vstack([[pose.x, pose.y], nodes[planner._route], [[world.destination.x, world.destination.y]]])
    by_nodes = np.delete(by_nodes, -2, axis=0)            # the cabinet's node is its visit pose
    step = 0.7 / CONFIG.loop.rate_hz                       # full speed, one tick at a time
    here, driven, cuts = np.array((pose.x, pose.y)), 0.0, 0
    for _ in range(400):
        goal = np.array((world.destination.x, world.destination.y))
        if np.hypot(*(goal - here)) < CONFIG.drive.arrive_distance:
            break
        target = np.array((world.next_node.x, world.next_node.y))
        cuts += int(np.linalg.norm(nodes - target, axis=1).min() > 0.05 and not np.allclose(target, goal))
        move = target - here
        dist = float(np.hypot(*move))
        here = here + move * min(1.0, step / max(dist, 1e-9))
        driven += min(step, dist)
        world.pose = world.map_pose = Pose(float(here[0]), float(here[1]), world.next_node.a)
        planner.step(world)
    else:
        raise AssertionError("never reached cabinet 1")
    assert cuts > 0                                        # some targets were points partway along a leg
    assert driven < _length(by_nodes) - 0.15
