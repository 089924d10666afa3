"""The path planner block's hospital modes on the 2019 map, one mode at a time: what a reset
keeps (the doorways seen shut, unless they leave no path), when a blockage counts as a person
to give way to (nothing new to break, or only links already broken on this leg), and the
robot's trail (what a retreat goes back along)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from emc.config import load_config
from emc.geometry import Pose
from emc.planner.give_way import retreat_points
from emc.planner.path_planner import PathPlanner
from emc.global_map import parse_map
from emc.world_model import Mode, Status, WorldModel

MAP_PATH = Path(__file__).resolve().parents[1] / "maps" / "hospital_2019.json"
CONFIG = load_config()
DOOR3, DOOR4 = 3, 4     # top-left room to the top corridor; the start room's only way out


def world_at(pose: Pose, cabinet: int) -> WorldModel:
    world = WorldModel(cabinets_to_visit=[cabinet], current_cabinet=cabinet)
    world.global_map = parse_map(json.loads(MAP_PATH.read_text()), source=str(MAP_PATH), challenge="hospital")
    world.pose = world.map_pose = pose
    return world


def step(planner: PathPlanner, world: WorldModel, mode: Mode) -> Status:
    world.planner_mode = mode
    planner.step(world)
    return world.planner_status


def test_a_reset_keeps_a_shut_door_while_there_is_a_way_round():
    planner, world = PathPlanner(CONFIG), world_at(Pose(3.0, 5.6, math.pi), cabinet=2)
    world.shut_doors = {DOOR3}
    world.doors_requested, world.doors_refused = {DOOR3: 0.0}, {DOOR3}   # asked: it stayed shut
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE
    for _ in range(3):   # resets in a row (a person blocking the hallway again and again)
        assert step(planner, world, Mode.PP_MODE_RESETLINKS) == Status.STATE_DONE
    assert world.shut_doors == {DOOR3}                                # still known shut ...
    door_links = {tuple(sorted(map(int, planner.graph.roadmap.links[k])))
                  for k in planner.graph.roadmap.door_links[DOOR3]}
    assert door_links and door_links <= world.broken_links            # ... and its links still broken
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE
    first = world.path[0]
    assert first.x > 2.7, "the plan must not lead straight through the shut doorway (x = 2.7)"


def test_a_reset_forgets_shut_doors_that_leave_no_path():
    # door 4 shut: the start room has no way out; a person in the doorway looks just like that
    planner, world = PathPlanner(CONFIG), world_at(Pose(5.0, 2.5, math.pi / 2), cabinet=0)
    world.shut_doors = {DOOR4}
    world.doors_requested, world.doors_refused = {DOOR4: 0.0}, {DOOR4}   # asked: it stayed shut
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_ERROR   # no path
    assert step(planner, world, Mode.PP_MODE_RESETLINKS) == Status.STATE_DONE
    assert world.shut_doors == set() and world.broken_links == set()
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE


def test_blocked_again_on_links_broken_before_on_this_leg_means_give_way():
    # at the foot of the hallway, heading north to the top corridor (cabinet 3 is in the start
    # room): what blocks the way just ahead crosses the link from door 2 to the hallway
    planner, world = PathPlanner(CONFIG), world_at(Pose(3.3, 2.0, math.pi / 2), cabinet=3)
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE
    assert step(planner, world, Mode.PP_MODE_FOLLOW) in (Status.STATE_BUSY, Status.STATE_DONE)
    assert step(planner, world, Mode.PP_MODE_BREAKLINKS) == Status.STATE_DONE   # first time: replan
    assert world.broken_links == {(4, 19)}
    assert step(planner, world, Mode.PP_MODE_RESETLINKS) == Status.STATE_DONE
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE
    # the same blockage again: the same links would break, so it is something that moves
    assert step(planner, world, Mode.PP_MODE_BREAKLINKS) == Status.STATE_ERROR


def test_the_trail_is_dropped_every_spacing_and_kept_to_its_length():
    planner, world = PathPlanner(CONFIG), world_at(Pose(3.3, 0.8, math.pi / 2), cabinet=3)
    h = CONFIG.hospital
    step(planner, world, Mode.PP_MODE_PLAN)
    for k in range(1, 400):                            # 1 cm steps north up the hallway: 4 m
        world.pose = world.map_pose = Pose(3.3, 0.8 + 0.01 * k, math.pi / 2)
        step(planner, world, Mode.PP_MODE_FOLLOW)
    trail = np.array(planner._trail)
    assert len(trail) <= h.trail_length
    gaps = np.hypot(*np.diff(trail, axis=0).T)
    assert np.all(gaps >= h.trail_spacing - 1e-9) and np.all(gaps < h.trail_spacing + 0.011)


def test_the_retreat_goes_back_the_way_the_robot_came_skipping_its_loops():
    planner = PathPlanner(CONFIG)
    # north up the hallway, then to and fro three times around y = 3.0
    path = [np.array((3.3, 1.0 + 0.2 * k)) for k in range(11)]
    for _ in range(3):
        path += [np.array((3.3, 2.8)), np.array((3.3, 3.0))]
    planner._trail = path
    here = np.array((3.3, 3.05))
    back = retreat_points(planner._trail, here, 1.5, CONFIG.hospital.trail_spacing)
    assert back, "a 2 m trail leads 1.5 m back"
    assert np.hypot(*(back[-1] - here)) >= 1.5
    assert len(back) <= 9, f"the loops must be skipped: {len(back)} waypoints"
    ys = [p[1] for p in back]
    assert ys == sorted(ys, reverse=True), "always further back, never to and fro"
    assert retreat_points(planner._trail, here, 5.0, CONFIG.hospital.trail_spacing) == []    # the trail does not lead that far


def test_wedged_between_a_wall_and_a_person_with_no_trail_the_robot_backs_off():
    # the hallway's west wall at x = 2.7, a person at (3.42, 2.3) right beside the robot, the way
    # north: no room to either side, nothing to go back along. A step aside of nothing ended at
    # once and the robot was blocked in the same place again and again (minutes of BREAK and
    # GIVE_WAY in the relocation test); it backs off where there is room instead
    pose = Pose(2.94, 2.23, 0.66)
    planner, world = PathPlanner(CONFIG), world_at(pose, cabinet=3)
    wall = np.column_stack((np.full(80, 2.7), np.linspace(1.2, 3.2, 80)))
    angles = np.linspace(0.0, 2.0 * math.pi, 60, endpoint=False)
    person = np.column_stack((3.42 + 0.2 * np.cos(angles), 2.3 + 0.2 * np.sin(angles)))
    seen = np.vstack((wall, person))
    world.surroundings = world.proximity = pose.inverse().transform_points(seen)
    world.next_node = world.destination = Pose(3.0, 5.6, math.pi / 2)
    assert step(planner, world, Mode.PP_MODE_EXPLORE) == Status.STATE_BUSY
    goal = np.array((world.next_node.x, world.next_node.y))
    here = np.array((pose.x, pose.y))
    assert goal[1] < here[1] - 0.3                               # back, the way it came
    assert np.hypot(*(goal - here)) > 0.3
    assert np.min(np.hypot(*(seen - goal).T)) > CONFIG.drive.target_clearance   # to somewhere free


def arrived_beside_cabinet_3(offset: float) -> tuple[PathPlanner, WorldModel, np.ndarray, float]:
    """The planner following its route to cabinet 3, planned from 0.3 m behind the visit pose,
    one step with the robot `offset` m to the side of that pose on the square's heading: (the
    planner, the world after the step, where the robot stands, the square's heading)."""
    from emc.planner.roadmap import cabinet_visit_pose
    gmap = world_at(Pose(), cabinet=3).global_map
    node, square_heading = cabinet_visit_pose(gmap, 3, CONFIG.hospital.visit_depth)
    back = node - 0.3 * np.array((math.cos(square_heading), math.sin(square_heading)))
    planner, world = PathPlanner(CONFIG), world_at(Pose(float(back[0]), float(back[1]), square_heading), cabinet=3)
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE
    beside = node + offset * np.array((-math.sin(square_heading), math.cos(square_heading)))
    world.pose = world.map_pose = Pose(float(beside[0]), float(beside[1]), square_heading)
    step(planner, world, Mode.PP_MODE_FOLLOW)
    return planner, world, beside, square_heading


def test_near_the_cabinet_the_last_pose_faces_the_front_from_where_the_robot_is():
    """An arrival anywhere within the drive's tolerance of the visit pose must be a visit the
    judge counts (the heading within 0.35 rad of the way to the front's midpoint). 9 cm beside
    the visit pose the square's own heading is 0.3 rad off that way, so, there, the planner
    asks for the heading that faces the midpoint from where the robot stands."""
    from emc.geometry import wrap_angle
    _, world, beside, square_heading = arrived_beside_cabinet_3(0.09)
    mid = world.global_map.cabinet_front(3).mean(axis=0)
    facing = math.atan2(mid[1] - beside[1], mid[0] - beside[0])
    assert abs(float(wrap_angle(square_heading - facing))) > 0.3       # the case this is about
    assert abs(float(wrap_angle(world.destination.a - facing))) < 1e-9


def test_arrived_square_in_front_of_the_cabinet_the_robot_keeps_the_square_heading():
    """The turn to the midpoint is for an arrival far to one side only: 3 cm beside the visit
    pose the square's heading faces the front well within the judge's rule, and stays asked."""
    _, world, _, square_heading = arrived_beside_cabinet_3(0.03)
    assert world.destination.a == pytest.approx(square_heading)


def test_a_new_plan_to_the_cabinet_asks_for_the_square_heading_again():
    """The turn to the midpoint holds until the next plan only: planned again (a replan, or the
    same cabinet later in the order), the robot arriving beside the pose is asked for the
    square's heading until it has arrived there again."""
    planner, world, beside, square_heading = arrived_beside_cabinet_3(0.09)
    world.pose = world.map_pose = Pose(float(beside[0]), float(beside[1]), square_heading + 0.2)
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE
    assert world.destination.a == pytest.approx(square_heading)
