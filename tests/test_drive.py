"""The drive controller: potential field, speed guard, arrival and blocked detection."""
from __future__ import annotations

import math

import numpy as np
import pytest

from emc.config import load_config
from emc.drive import potential_field as pf
from emc.drive.drive_controller import DriveController
from emc.geometry import Pose
from emc.world_model import ZERO_TWIST, Mode, Status, WorldModel

CONFIG = load_config()


def test_free_distance_is_exact_for_a_point_ahead_and_beside():
    points = np.array([[0.5, 0.0]])
    assert pf.free_distance(points, np.array([1.0, 0.0]), 0.1, 0.2) == pytest.approx(0.4)
    # a point beside the path is never touched
    assert math.isinf(pf.free_distance(np.array([[0.5, 0.3]]), np.array([1.0, 0.0]), 0.1, 0.2))
    # moving sideways, the 0.2 half-width meets it
    assert pf.free_distance(np.array([[0.0, 0.5]]), np.array([0.0, 1.0]), 0.1, 0.2) == pytest.approx(0.3)
    # diagonal: the corner (0.1, 0.2) meets a point at (0.5, 0.6) after 0.4 * sqrt(2)
    d = np.array([1.0, 1.0]) / math.sqrt(2)
    assert pf.free_distance(np.array([[0.5, 0.6]]), d, 0.1, 0.2) == pytest.approx(0.4 * math.sqrt(2))


def test_a_point_inside_the_margin_blocks_only_towards_it():
    inside = np.array([[-0.12, 0.0]])
    assert pf.free_distance(inside, np.array([1.0, 0.0]), 0.15, 0.25) == math.inf
    assert pf.free_distance(inside, np.array([-1.0, 0.0]), 0.15, 0.25) == 0.0


def test_guard_lets_the_robot_stop_before_a_wall():
    wall = np.column_stack((np.full(50, 0.25), np.linspace(-1, 1, 50)))
    v = pf.guard_speed(np.array([0.5, 0.0]), wall, 0.1, 0.2, 0.03, 1.2, 0.1)
    room = 0.25 - 0.1 - 0.03
    assert v[0] < 0.5
    assert v[0] * 0.1 + v[0] ** 2 / (2 * 1.2) == pytest.approx(room)
    far = pf.guard_speed(np.array([0.5, 0.0]), wall + [5.0, 0.0], 0.1, 0.2, 0.03, 1.2, 0.1)
    assert far[0] == pytest.approx(0.5)


def test_clip_per_axis_keeps_direction_and_allows_the_diagonal():
    v = pf.clip_per_axis(np.array([1.0, 1.0]), 0.5, 0.5)
    assert v == pytest.approx([0.5, 0.5])
    assert np.hypot(*v) == pytest.approx(0.7071, abs=1e-4)
    v = pf.clip_per_axis(np.array([2.0, 0.5]), 0.5, 0.5)
    assert v == pytest.approx([0.5, 0.125])


def test_repulsion_pushes_away_from_a_near_wall_and_ignores_far_ones():
    wall = np.column_stack((np.linspace(-1, 1, 100), np.full(100, 0.3)))  # 0.1 from the left side
    push = pf.repulsion(wall, 0.1, 0.2, 0.25, 0.015)
    assert push[1] < 0 and abs(push[0]) < 1e-9
    assert np.all(pf.repulsion(wall + [0, 1.0], 0.1, 0.2, 0.25, 0.015) == 0)


def world_at(target: Pose, pose: Pose = Pose(), points=np.empty((0, 2))) -> WorldModel:
    w = WorldModel(drive_mode=Mode.MODE_EXECUTE, next_node=target, destination=target, pose=pose)
    w.proximity = points
    return w


def test_drives_towards_the_target_at_full_speed_and_arrives():
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    w = world_at(Pose(3.0, 0.0, 0.0))
    drive.step(w)
    assert w.drive_status == Status.STATE_BUSY
    assert w.command.vx == pytest.approx(0.5) and abs(w.command.vy) < 1e-9
    w = world_at(Pose(0.05, 0.03, 0.05))
    drive.step(w)
    assert w.drive_status == Status.STATE_DONE and w.command.vx == 0.0


def test_turns_towards_the_target_heading_within_the_cap():
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    w = world_at(Pose(0.0, 0.0, 2.0))
    drive.step(w)
    assert w.command.va == pytest.approx(1.2)


def test_no_progress_for_the_blocked_time_is_an_error():
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    wall = np.column_stack((np.full(40, 0.12), np.linspace(-0.5, 0.5, 40)))  # within the guard margin
    status = None
    for tick in range(int((CONFIG.drive.blocked_time + 0.5) * 20)):
        w = world_at(Pose(2.0, 0.0, 0.0), points=wall)
        w.time = tick / 20
        drive.step(w)
        status = w.drive_status
        assert w.command.vx <= 1e-9  # the guard never drives into it
    assert status == Status.STATE_ERROR


def test_a_destination_inside_an_obstacle_is_an_error_at_once():
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    box = np.array([[0.5, 0.0], [0.52, 0.05], [0.48, -0.05]])
    w = world_at(Pose(0.5, 0.0, 0.0), points=box)
    drive.step(w)
    assert w.drive_status == Status.STATE_ERROR and w.command.vx == 0.0


def _waypoint_world(points: np.ndarray, time: float) -> WorldModel:
    """The target a waypoint on the way (the destination 2 m further on)."""
    w = world_at(Pose(0.5, 0.0, 0.0), points=points)
    w.destination = Pose(2.5, 0.0, 0.0)
    w.time = time
    return w


def test_a_waypoint_inside_an_obstacle_for_the_occupied_time_is_an_error():
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    box = np.array([[0.5, 0.0], [0.52, 0.05], [0.48, -0.05]])
    statuses = []
    for tick in range(int(CONFIG.drive.occupied_time * 20) + 1):
        w = _waypoint_world(box, tick / 20)
        drive.step(w)
        statuses.append(w.drive_status)
    # a person walking on ahead clears the spot within a moment: not an error at once
    assert Status.STATE_ERROR not in statuses[:-1]
    assert statuses[-1] == Status.STATE_ERROR and w.command.vx == 0.0


def test_a_waypoint_cleared_before_the_occupied_time_is_no_error():
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    box = np.array([[0.5, 0.0], [0.52, 0.05], [0.48, -0.05]])
    n = int(CONFIG.drive.occupied_time * 20)
    pose = Pose()
    for tick in range(2 * n):
        points = box if tick < n - 2 else box + np.array([1.5, 0.3])     # walked on, out of the way
        w = _waypoint_world(points - np.array([pose.x, pose.y]), tick / 20)
        w.pose = pose
        w.next_node = Pose(0.5, 0.0, 0.0)
        drive.step(w)
        assert w.drive_status != Status.STATE_ERROR
        c = w.command                                   # the robot does as it is told
        pose = Pose(pose.x + c.vx / 20, pose.y + c.vy / 20, pose.a + c.va / 20)


def test_standing_on_the_way_for_the_stuck_time_is_an_error():
    # boxed in (a person waiting for the robot): held still by the guard, long before blocked_time
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    wall = np.column_stack((np.full(40, 0.12), np.linspace(-0.5, 0.5, 40)))  # within the guard margin
    statuses = []
    for tick in range(int(CONFIG.drive.stuck_time * 20) + 1):
        w = world_at(Pose(2.0, 0.0, 0.0), points=wall)
        w.time = tick / 20
        drive.step(w)
        statuses.append(w.drive_status)
    assert CONFIG.drive.stuck_time < CONFIG.drive.blocked_time
    assert Status.STATE_ERROR not in statuses[:-1] and statuses[-1] == Status.STATE_ERROR


def test_idle_stops():
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    w = world_at(Pose(3.0, 0.0, 0.0))
    w.drive_mode = Mode.MODE_IDLE
    drive.step(w)
    assert (w.command.vx, w.command.vy, w.command.va) == (0.0, 0.0, 0.0)


def test_a_target_on_the_other_diagonal_is_the_same_target_for_the_blocked_check():
    from emc.drive.drive_controller import _same_target
    here = Pose(1.0, 2.0, 0.3)
    assert _same_target(here, Pose(1.1, 2.0, 0.3 + math.pi / 2))       # the other diagonal
    assert _same_target(here, Pose(1.0, 2.0, 0.3 - math.pi / 2 + 0.1))
    assert not _same_target(here, Pose(1.0, 2.0, 0.3 + 0.7))            # turned on: scanning on the spot
    assert not _same_target(here, Pose(1.6, 2.0, 0.3))                  # moved on


def test_stale_scans_stop_the_drive_and_do_not_count_as_no_progress():
    config = load_config()
    drive = DriveController(config.drive, config.robot)
    target = Pose(2.0, 0.0, 0.0)
    w = WorldModel(drive_mode=Mode.MODE_EXECUTE, next_node=target, destination=target, pose=Pose())
    w.proximity = np.empty((0, 2))
    w.scan_stale = True
    for k in range(int(config.drive.blocked_time / 0.05) + 20):   # standing longer than blocked_time
        w.time = k * 0.05
        drive.step(w)
        assert w.command == ZERO_TWIST and w.drive_status == Status.STATE_BUSY
    w.scan_stale = False
    drive.step(w)
    assert w.drive_status == Status.STATE_BUSY and w.command.vx > 0.0


def test_arrival_speed_brakes_late_at_the_deceleration_and_settles_linearly():
    decel, gain = CONFIG.drive.arrive_deceleration, CONFIG.drive.arrive_gain
    assert pf.arrival_speed(2.0, 0.9, decel, gain) == 0.9                     # far out: full speed
    assert pf.arrival_speed(0.2, 0.9, decel, gain) == pytest.approx(math.sqrt(2 * decel * 0.2))
    assert pf.arrival_speed(0.02, 0.9, decel, gain) == pytest.approx(gain * 0.02)   # the last centimetres
    assert pf.arrival_speed(0.0, 0.9, decel, gain) == 0.0


def test_the_approach_to_a_destination_keeps_top_speed_until_braking_is_due():
    # 0.3 m before the destination the diagonal's 0.71 m/s still stops there at 1 m/s^2
    # (0.77 m/s would); the linear slow-down from 0.5 m out asked for 0.54 m/s there
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    w = world_at(Pose(0.3 / math.sqrt(2), 0.3 / math.sqrt(2), 0.0))
    drive.step(w)
    assert math.hypot(w.command.vx, w.command.vy) == pytest.approx(math.hypot(0.5, 0.5), abs=1e-6)
    w = world_at(Pose(0.12, 0.0, 0.0))     # near the stop: slower than top speed, still moving on
    drive.step(w)
    assert 0.3 < w.command.vx < 0.5
