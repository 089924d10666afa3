"""Narrow corridors (0.5-0.6 m; PICO is 0.4 m wide across its long side): the room generator's
corridor_width option, whole simulated escapes through 0.50 m and 0.55 m corridors with both
lasers, and the pieces that make them quick and safe — the drive's weighting of remembered
walls, its holding a heading that sees the way, the task's checks before driving in and its
second try after being held up in the mouth, and the exit's geometry kept steady.

Measured (benchmarks/escape.py --corridor 0.5,0.6, 100 rooms per laser): every room won, no
collision, median time / bound 1.48 (default laser) and 1.44 (PICO's). The runs here are
rooms whose time / bound is 1.40-1.50 at both widths and with both lasers; 1.6 leaves room.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from emc.app import run_trial
from emc.config import load_config
from emc.drive import potential_field as pf
from emc.drive.drive_controller import DriveController
from emc.geometry import FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y, Pose
from emc.perceptor.features import find_exit, track_doors
from emc.perceptor.types import Door, Exit, LocalMap, Wall
from emc.tasks.escape import EscapeTaskManager
from emc.world_model import Mode, Status, WorldModel
from sim.bound import escape_bound
from sim.rooms import CORRIDOR_WIDTH_RANGE, generate_room
from sim.world import parse_world

CONFIG = load_config()
PICO_LASER = {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}
WITHIN = 1.6          # time / bound every run here must keep (measured 1.40-1.50)


def corridor_width(data: dict) -> float:
    """The distance between the two corridor walls (the generator writes them last) at their start."""
    pts = np.array([[p["x"], p["y"]] for p in data["points"]])
    (a0, a1), (b0, _) = data["walls"][-2], data["walls"][-1]
    axis = (pts[a1] - pts[a0]) / np.linalg.norm(pts[a1] - pts[a0])
    gap = pts[b0] - pts[a0]
    return float(abs(gap[0] * axis[1] - gap[1] * axis[0]))


# ------------------------------------------------------------------------- the generator

def test_corridor_width_option_leaves_the_default_rooms_as_they_were():
    for seed in range(5):
        assert generate_room(seed) == generate_room(seed, corridor_width=None)
        assert generate_room(seed) == generate_room(seed, corridor_width=CORRIDOR_WIDTH_RANGE)


def test_corridor_width_option_sets_the_width_and_keeps_the_rest_of_the_draw():
    for seed in range(10):
        plain = generate_room(seed)
        narrow = generate_room(seed, corridor_width=(0.5, 0.6))
        fixed = generate_room(seed, corridor_width=0.55)
        assert 0.5 - 1e-6 <= corridor_width(narrow) <= 0.6 + 1e-6
        assert corridor_width(fixed) == pytest.approx(0.55, abs=1e-5)
        # the room's size and turn were drawn before the corridor: the same room, another corridor
        assert plain["_comment"].split(" in the room frame")[0] == narrow["_comment"].split(" in the room frame")[0]
        parse_world(copy.deepcopy(narrow), f"narrow room {seed}", "escape")   # a valid world
    with pytest.raises(ValueError):
        generate_room(0, corridor_width=(0.6, 0.5))


# ------------------------------------------------------------------------- whole runs

def run(data: dict, seed: int, profile: str | None = None):
    world = parse_world(copy.deepcopy(data), "<narrow>", "escape", profile=profile)
    return world, run_trial("escape", world, seed, CONFIG)


def assert_won_quickly(world, result, within: float = WITHIN) -> None:
    report = result.report
    assert result.error is None, result.error
    assert report["success"] is True and report["reason"] == "finished", report
    assert report["collisions"] == 0, report
    bound = escape_bound(world)["bound_s"]
    assert report["sim_time_s"] <= within * bound, (report["sim_time_s"], bound, report["sim_time_s"] / bound)


@pytest.mark.parametrize("laser", [None, PICO_LASER], ids=["sim-laser", "pico-laser"])
@pytest.mark.parametrize("width", [0.50, 0.55])
@pytest.mark.parametrize("room", [3, 5, 7, 8])
def test_a_narrow_corridor_is_left_quickly_without_a_collision(room, width, laser):
    data = generate_room(room, laser=laser, corridor_width=width)
    assert corridor_width(data) == pytest.approx(width, abs=1e-5)
    world, result = run(data, room)
    assert_won_quickly(world, result)


@pytest.mark.parametrize("room", [3, 5])
def test_a_half_metre_corridor_is_left_with_the_real_pico_realism(room):
    # laser timing, sweep, Gaussian noise and mixed pixels at the jambs, odometry noise
    world, result = run(generate_room(room, corridor_width=0.5), room, profile="pico")
    assert_won_quickly(world, result)


# ------------------------------------------------------------------------- the drive

def wall_points(y: float, spacing: float, x0: float = -0.6, x1: float = 0.6) -> np.ndarray:
    xs = np.arange(x0, x1 + 1e-9, spacing)
    return np.column_stack((xs, np.full(len(xs), y)))


def test_a_remembered_wall_behind_pushes_as_hard_as_a_seen_one():
    # driving sideways (along y) in a 0.5 m corridor the walls are in front of (x > 0) and behind
    # the robot (x < 0): the one in front is seen beam by beam, a few mm apart; the one behind
    # is in the blind sector, remembered every 3 cm
    fov, increment = (-2.0, 2.0), 4.0 / 999
    seen = np.array([(r * math.cos(a), r * math.sin(a)) for a in np.arange(-1.5, 1.5, increment)
                     for r in [0.25 / math.cos(a)]])
    seen = seen[np.abs(seen[:, 1]) < 0.6]
    behind = np.column_stack((np.full(41, -0.25), np.linspace(-0.6, 0.6, 41)))
    behind = behind[np.abs(np.arctan2(behind[:, 1], behind[:, 0])) > fov[1]]
    points = np.concatenate((seen, behind))
    c = CONFIG.drive
    plain = pf.repulsion(points, FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y, c.repulsion_influence, c.repulsion_gain)
    weighted = pf.repulsion(points, FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y, c.repulsion_influence, c.repulsion_gain,
                            (fov[0], fov[1], increment), 0.15)
    # unweighted, the crowd of beams pushes the centred robot hard onto the remembered wall
    assert plain[0] < -0.1
    # weighted by the beams each remembered point stands for, the two walls nearly cancel
    assert abs(weighted[0]) < 0.25 * abs(plain[0])
    # inside the field of view nothing changes: a seen point stands for one beam
    w = pf.beam_weights(seen, (fov[0], fov[1], increment), 0.15)
    assert np.all(w == 1.0)


def test_seeing_turn_is_none_when_the_heading_asked_for_sees_the_way():
    assert pf.seeing_turn(0.5, 0.3, -1.6, 1.6) is None
    # the way straight behind, the heading asked for unchanged: turn until it is at the nearer edge
    turn = pf.seeing_turn(math.pi - 0.1, 0.0, -1.6, 1.6)
    assert turn == pytest.approx(math.pi - 0.1 - 1.6)
    # asked to turn further the wrong way: the nearest heading that sees the way
    turn = pf.seeing_turn(2.5, -0.5, -1.6, 1.6)
    assert turn == pytest.approx(2.5 - 1.6)


def test_far_from_a_target_behind_the_robot_keeps_a_heading_that_sees_the_way():
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    # the target 3 m behind, its heading the robot's own: the laser (+-2 rad) cannot see the way
    w = WorldModel(drive_mode=Mode.MODE_EXECUTE, next_node=Pose(-3.0, 0.0, 0.0),
                   destination=Pose(-6.0, 0.0, 0.0), pose=Pose())
    w.proximity = np.empty((0, 2))
    c = CONFIG.drive
    cmd = drive.command(np.array((-3.0, 0.0)), 0.0, w.proximity, False, (-2.0, 2.0), 0.004)
    # it turns at full rate towards a heading that sees the way (and will turn back later) ...
    assert abs(cmd.va) == pytest.approx(CONFIG.robot.max_va)
    # ... but close to the target, where there is no time for that, it stays within
    # blind_heading_error of the heading asked for (committed to it: blind, slowly)
    drive = DriveController(CONFIG.drive, CONFIG.robot)
    drive._target_now = Pose(-0.2, 0.0, 0.0)
    cmd = drive.command(np.array((-0.2, 0.0)), 0.0, w.proximity, False, (-2.0, 2.0), 0.004)
    assert abs(cmd.va) <= c.heading_gain * c.blind_heading_error + 1e-9 < CONFIG.robot.max_va
    assert math.hypot(cmd.vx, cmd.vy) <= c.blind_speed + 1e-9


# ------------------------------------------------------------------------- the task

def corridor_exit(width: float = 0.5) -> Exit:
    return Exit(np.array((0.0, 0.0)), np.array((0.0, 1.0)), width, 3.0, True)


def task_world(pose: Pose, exit_: Exit) -> WorldModel:
    w = WorldModel(pose=pose)
    w.local_map = LocalMap(exit=exit_)
    return w


def test_the_robot_drives_in_only_on_the_axis_at_a_heading_the_footprint_fits_at():
    task = EscapeTaskManager(CONFIG.escape)
    exit_ = corridor_exit(0.5)
    sideways = 0.0    # the axis is +y: heading 0 travels along the robot's y axis (0.2 m across)
    assert task.on_the_axis(task_world(Pose(0.0, -0.4, sideways), exit_))
    assert not task.on_the_axis(task_world(Pose(0.06, -0.4, sideways), exit_))      # 6 cm off the line
    assert task.on_the_axis(task_world(Pose(0.0, -0.4, sideways + 0.6), exit_))      # slanted: 0.39 m across
    assert not task.on_the_axis(task_world(Pose(0.0, -0.4, sideways + 0.9), exit_))  # 0.44 m across
    assert task.on_the_axis(task_world(Pose(0.0, -0.4, math.pi / 2), exit_))         # facing in: 0.4 m across,
    assert not task.on_the_axis(task_world(Pose(0.02, -0.4, math.pi / 2), exit_))    # 5 cm each side, not 3
    # a wide corridor asks what the planner asks (10 cm)
    assert task.on_the_axis(task_world(Pose(0.09, -0.4, 1.0), corridor_exit(1.2)))


def test_held_up_in_the_mouth_the_robot_backs_out_and_tries_again_before_giving_the_door_up():
    from emc.tasks.escape import DOOR_TRIES
    task = EscapeTaskManager(CONFIG.escape)
    w = task_world(Pose(0.0, 0.1, 0.0), corridor_exit(0.5))
    w.phase = "DRIVE_TO_EXIT"
    for attempt in range(1, DOOR_TRIES + 1):
        w.pose = Pose(0.0, 0.1, 0.0)          # stuck in the mouth
        w.drive_status, w.planner_status = Status.STATE_ERROR, Status.STATE_BUSY
        task.step(w)
        if attempt == DOOR_TRIES:
            break
        assert w.phase == "DRIVE_TO_DOOR" and not w.rejected_doors
        # lined up for the planner where it got stuck: not yet, it backs out to the approach spot first
        w.drive_status, w.planner_status = Status.STATE_BUSY, Status.STATE_DONE
        task.step(w)
        assert w.phase == "DRIVE_TO_DOOR"
        w.pose = Pose(0.0, -CONFIG.escape.approach_distance, 0.0)
        w.time += 0.05
        task.step(w)
        assert w.phase == "DRIVE_TO_EXIT"
    # held up DOOR_TRIES times: the door is given up
    assert w.phase == "SCAN" and len(w.rejected_doors) == 1


# ------------------------------------------------------------------------- the exit's geometry

def door(a, b, open_votes=0) -> Door:
    d = Door(np.array(a, float), np.array(b, float), False, "loose+wall", open_votes=open_votes)
    d.axis = np.array((0.0, 1.0))
    return d


def test_a_door_keeps_its_narrow_pairing_against_a_wider_slanted_one():
    cfg = CONFIG.features
    tracked = track_doors([], [door((-0.25, 0.0), (0.25, 0.0))], {0: True}, 0.0, cfg)
    # the same jamb paired with a point further along: wider and slanted
    slanted = door((-0.25, 0.0), (0.30, 0.25))
    tracked = track_doors(tracked, [slanted], {0: True}, 0.5, cfg)
    assert len(tracked) == 1
    assert tracked[0].width == pytest.approx(0.5) and tracked[0].open_votes == 2
    # not seen again for long, the door takes what pairs now
    tracked = track_doors(tracked, [slanted], {0: True}, 5.0, cfg)
    assert tracked[0].width == pytest.approx(slanted.width)


def test_a_slanted_door_keeps_the_corridor_found_from_its_walls():
    cfg = CONFIG.features
    walls = [Wall(np.array((-0.25, 0.0)), np.array((-0.25, 3.0)), 300), Wall(np.array((0.25, 0.0)), np.array((0.25, 3.0)), 300)]
    good = find_exit(door((-0.25, 0.0), (0.25, 0.0)), walls, cfg)
    assert good.open_end and good.width == pytest.approx(0.5) and good.axis == pytest.approx([0.0, 1.0])
    slanted = door((-0.25, 0.0), (0.33, 0.3))
    slanted.axis = np.array((-0.46, 0.89))
    alone = find_exit(slanted, walls, cfg)
    assert not alone.open_end                 # its own axis misses the corridor's walls
    kept = find_exit(slanted, walls, cfg, good)
    assert kept.open_end and kept.axis == pytest.approx([0.0, 1.0]) and kept.width == pytest.approx(0.5)


def test_only_the_squeeze_mode_turns_the_footprint_between_two_jambs_within_the_margin():
    # jambs 2 cm off each long side, at opposite corners: a mouth met at a slant. Both are
    # within the guard margin already, so a plain drive holds any turn back; squeezing, the
    # turn that does not bring the footprint closer to them stays allowed
    pts = np.array(((FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y + 0.02), (-FOOTPRINT_HALF_X, -FOOTPRINT_HALF_Y - 0.02)))
    turns = {}
    for squeeze in (False, True):
        drive = DriveController(CONFIG.drive, CONFIG.robot)
        cmd = drive.command(np.array((0.0, 1e-4)), 0.5, pts, False, (-2.0, 2.0), 0.004, squeeze=squeeze)
        turns[squeeze] = cmd.va
    assert turns[False] == 0.0
    assert turns[True] > 0.0
