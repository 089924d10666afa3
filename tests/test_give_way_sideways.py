"""Giving way sideways (planner/give_way.py): a person in a hallway leaves less than PICO's
0.4 m width on either side, but PICO is only 0.2 m long, so it turns across the way and
passes through the gap; where even that is too narrow, it does not try."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from emc.config import load_config
from emc.geometry import FOOTPRINT_HALF_X, Pose
from emc.global_map import parse_map
from emc.planner.give_way import detour_points, sideways_lane
from emc.planner.path_planner import PathPlanner
from emc.world_model import Mode, Status, WorldModel

CONFIG = load_config()
MAP_PATH = Path(__file__).resolve().parents[1] / "maps" / "hospital_2019.json"


def hallway(west: float, east: float, person: tuple[float, float]) -> np.ndarray:
    """What the laser sees, map frame: two hallway walls running north-south and a person."""
    ys = np.arange(0.5, 4.5, 0.01)
    angles = np.linspace(0.0, 2.0 * math.pi, 90, endpoint=False)
    ring = np.column_stack((person[0] + 0.2 * np.cos(angles), person[1] + 0.2 * np.sin(angles)))
    return np.vstack((np.column_stack((np.full(len(ys), west), ys)), np.column_stack((np.full(len(ys), east), ys)),
                      ring))


def give_way(pose: Pose, seen: np.ndarray):
    toward = Pose(pose.x, 0.5, -math.pi / 2)        # the way is south, down the hallway
    return detour_points(pose, toward, pose.inverse().transform_points(seen), [], CONFIG)


def test_a_person_leaving_0_4_m_either_side_is_passed_sideways_through_the_gap():
    # walls at x = 2.7 and 3.9, a person at (3.3, 2.6): 0.4 m to each wall, PICO is 0.4 m wide
    seen = hallway(2.7, 3.9, (3.3, 2.6))
    pose = Pose(3.0, 3.2, -math.pi / 2)
    points, retreating, heading = give_way(pose, seen)
    assert heading is not None and not retreating
    assert abs(math.cos(heading)) > 0.99                      # across the way: its 0.2 m length across the gap
    lane_x = points[-1][0]
    margin = CONFIG.hospital.pass_side_margin
    assert 2.7 + FOOTPRINT_HALF_X + margin - 1e-6 <= lane_x <= 3.1 - FOOTPRINT_HALF_X - margin + 1e-6
    assert points[-1][1] < 2.6 - 0.2                          # on past the person
    # it faces what it passes: the person is in front of it, not behind
    facing = np.array((math.cos(heading), math.sin(heading)))
    assert float((np.array((3.3, 2.6)) - np.array(points[-1])) @ facing) > 0.0


def test_a_gap_too_narrow_even_sideways_is_not_tried():
    # 0.25 m between the wall and the person: less than PICO's 0.2 m length with the margins
    seen = hallway(2.85, 3.75, (3.3, 2.6))
    pose = Pose(3.3, 3.2, -math.pi / 2)
    points, retreating, heading = give_way(pose, seen)
    assert heading is None
    rel = seen - np.array((pose.x, pose.y))
    assert sideways_lane(rel, np.array((0.0, -1.0)), np.array((1.0, 0.0)), 1.0, CONFIG) is None


def test_no_room_to_turn_on_the_spot_means_no_sideways_lane():
    # the gap is wide enough, but a point within PICO's half-diagonal of where it would turn
    rel = np.array([[0.2, 0.05], [-0.6, 0.0], [0.6, 0.0]])
    assert sideways_lane(rel, np.array((0.0, -1.0)), np.array((1.0, 0.0)), 1.0, CONFIG) is None


def test_the_planner_turns_the_robot_on_the_spot_before_it_moves_into_the_gap():
    seen = hallway(2.7, 3.9, (3.3, 2.6))
    pose = Pose(3.0, 3.2, -math.pi / 2)
    world = WorldModel(cabinets_to_visit=[0], current_cabinet=0)
    world.global_map = parse_map(json.loads(MAP_PATH.read_text()), source=str(MAP_PATH), challenge="hospital")
    world.pose = world.map_pose = pose
    world.surroundings = world.proximity = pose.inverse().transform_points(seen)
    world.next_node = world.destination = Pose(pose.x, 0.5, -math.pi / 2)
    planner = PathPlanner(CONFIG)
    world.planner_mode = Mode.PP_MODE_EXPLORE
    planner.step(world)
    assert world.planner_status == Status.STATE_BUSY
    start = world.next_node
    assert math.hypot(start.x - pose.x, start.y - pose.y) < 0.3     # where it stands (or backed off a little)
    assert abs(math.cos(start.a)) > 0.99                           # turned across the way first
    # still facing south a tick later: the turning spot stays the target, though it is reached
    world.pose = world.map_pose = Pose(start.x, start.y, -math.pi / 2)
    planner.step(world)
    assert (world.next_node.x, world.next_node.y) == (start.x, start.y)
    # turned: on into the gap and along it
    world.pose = world.map_pose = Pose(start.x, start.y, start.a)
    planner.step(world)
    assert world.next_node.y < start.y - 0.5 and abs(world.next_node.a - start.a) < 1e-9
