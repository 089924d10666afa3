"""The robot's side of door requests, block by block on the 2019 map: a shut doorway of the
map on the route is not planned around before it has been asked; in front of it the planner
says so, the task manager stops, asks once, waits, and goes on through it or round it."""
from __future__ import annotations

import math

import numpy as np

from emc.config import load_config
from emc.geometry import Pose
from emc.planner.door_toll import door_toll
from emc.planner.path_planner import PathPlanner
from emc.tasks.hospital import HospitalTaskManager
from emc.world_model import Mode, Status
from test_planner_hospital_modes import DOOR4, step, world_at

CONFIG = load_config()


def _in_follow(pose: Pose):
    """The start room (door 4, its only way out, seen shut), cabinet 0 outside it."""
    planner, world = PathPlanner(CONFIG), world_at(pose, cabinet=0)
    world.shut_doors = {DOOR4}
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE    # not broken before asking
    step(planner, world, Mode.PP_MODE_FOLLOW)
    return planner, world


def test_in_front_of_a_shut_doorway_not_asked_yet_the_planner_says_so():
    _, world = _in_follow(Pose(5.5, 3.8, math.pi / 2))      # 0.6 m before door 4's line, on its axis
    assert world.door_ahead == DOOR4


def test_far_from_the_doorway_it_drives_on():
    _, world = _in_follow(Pose(5.0, 2.5, math.pi / 2))      # 1.9 m from the line
    assert world.door_ahead is None and world.planner_status != Status.STATE_ERROR


def test_asked_and_refused_the_doorway_is_a_shut_door():
    planner, world = _in_follow(Pose(5.5, 3.8, math.pi / 2))
    world.doors_requested[DOOR4] = 0.0
    world.doors_refused.add(DOOR4)
    world.door_ahead = None                                     # as the task manager leaves it
    # no way out of the start room: planning now fails, as for any shut door
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_ERROR


def _task_in_follow(world) -> HospitalTaskManager:
    task = HospitalTaskManager(CONFIG.hospital)
    task.enter(world, "FOLLOW", "test")
    world.planner_status = world.drive_status = Status.STATE_BUSY
    return task


def test_the_task_manager_asks_once_and_goes_on_when_the_door_opens():
    _, world = _in_follow(Pose(5.5, 3.8, math.pi / 2))
    task = _task_in_follow(world)
    world.time = 10.0
    task.step(world)
    assert world.phase == "REQUEST_DOOR" and world.door_request
    assert world.doors_requested == {DOOR4: 10.0}
    assert world.planner_mode == Mode.MODE_IDLE and world.drive_mode == Mode.MODE_IDLE   # it stands still
    world.door_request = False                                  # the loop sent it
    world.time = 11.0
    task.step(world)
    assert world.phase == "REQUEST_DOOR" and not world.door_request   # asked once only
    world.shut_doors = set()                                    # the laser sees it open
    task.step(world)
    assert world.phase == "PLAN" and world.door_ahead is None and DOOR4 not in world.doors_refused


def test_a_doorway_seen_open_again_is_open_again():
    planner, world = _in_follow(Pose(5.5, 3.8, math.pi / 2))
    world.doors_requested[DOOR4] = 0.0
    world.doors_refused.add(DOOR4)
    world.door_ahead = None
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_ERROR
    world.shut_doors = set()                                    # someone opened it after all
    assert step(planner, world, Mode.PP_MODE_PLAN) == Status.STATE_DONE


def test_the_task_manager_goes_round_a_door_that_stays_shut():
    _, world = _in_follow(Pose(5.5, 3.8, math.pi / 2))
    task = _task_in_follow(world)
    world.time = 10.0
    task.step(world)
    world.time = 10.0 + CONFIG.hospital.door_wait - 0.05
    task.step(world)
    assert world.phase == "REQUEST_DOOR"
    world.time = 10.0 + CONFIG.hospital.door_wait
    task.step(world)
    assert world.phase == "PLAN" and world.doors_refused == {DOOR4} and world.door_ahead is None


def test_a_doorway_still_to_be_asked_costs_a_toll_and_loses_it_once_asked():
    planner, world = PathPlanner(CONFIG), world_at(Pose(3.3, 3.0, math.pi / 2), cabinet=2)
    world.shut_doors = {3}
    step(planner, world, Mode.PP_MODE_PLAN)
    goal = planner.graph.roadmap.cabinet_nodes[2]
    h = CONFIG.hospital
    toll = door_toll(planner.graph, 3, goal, h.door_open_chance, h.door_request_cost)
    assert planner.graph.toll == {3: toll}
    assert toll > h.door_request_cost                                # there is a way round: the bet costs more
    assert not planner.graph.broken                                  # not broken: it may open
    world.doors_requested[3] = 0.0
    world.doors_refused.add(3)
    step(planner, world, Mode.PP_MODE_PLAN)
    assert planner.graph.toll == {} and planner.graph.broken         # asked and refused: shut


def test_a_toll_large_enough_sends_the_plan_round_the_doorway():
    planner, world = PathPlanner(CONFIG), world_at(Pose(3.3, 3.0, math.pi / 2), cabinet=2)
    step(planner, world, Mode.PP_MODE_PLAN)
    graph, goal = planner.graph, planner.graph.roadmap.cabinet_nodes[2]
    here = np.array((3.3, 3.0))

    def through_door_3(path):
        links = {tuple(sorted(map(int, graph.roadmap.links[k]))) for k in graph.roadmap.door_links[3]}
        return any(tuple(sorted((a, b))) in links for a, b in zip(path, path[1:]))

    assert through_door_3(graph.plan(here, goal))                    # the short way is through door 3
    graph.set_toll(3, 100.0)
    assert not through_door_3(graph.plan(here, goal))                # round by door 1 instead
    graph.set_toll(3, None)
    assert through_door_3(graph.plan(here, goal))
