"""Yielding to someone walking this way (planner/oncoming.py, planner/yield_mode.py): where a
person will stop for the robot, whether there is a lane beside them there, and, in the 2019
hallway with a box beside the person's line, the robot waits where there is room instead of
meeting them at the box."""
from __future__ import annotations

import collections

import numpy as np
import pytest

from emc.app import run_trial
from emc.config import load_config
from emc.perceptor.people import Track
from emc.planner.oncoming import Room, passing_lane, pauses_at, side_spot, walking_towards, way_points
from sim.variants import hospital_2019_variants
from sim.world import parse_world

CONFIG = load_config()
H = CONFIG.hospital
ROOM = Room(0.274, (0.0, 0.1, 0.2))


def hallway(x: np.ndarray) -> np.ndarray:
    """Clearance in a north-south hallway between walls at x = 0 and x = 1.6."""
    return np.minimum(x[:, 0], 1.6 - x[:, 0])


def walker(x: float, y: float, vx: float, vy: float, ident: int = 0) -> Track:
    return Track(ident, x, y, vx, vy, 0.2, 10.0, True, 9.0)


def box(x: float, y: float, ident: int = 9) -> Track:
    return Track(ident, x, y, 0.0, 0.0, 0.2, 10.0, False, None)


def test_a_person_stops_for_the_robot_where_the_two_come_pause_reach_apart():
    person = walker(0.6, 0.0, 0.0, 0.4)
    here = np.array((0.6, 3.0))
    # the robot driving on at 0.6: they close at 1.0 m/s and stop 0.9 apart, 2.1 s on
    assert pauses_at(person, 10.0, here, 0.6, 0.9) == pytest.approx(0.4 * 2.1)
    # the robot waiting: they walk up to 0.9 before it
    assert pauses_at(person, 10.0, here, 0.0, 0.9) == pytest.approx(2.1)
    assert pauses_at(person, 10.0, np.array((0.6, 0.5)), 0.6, 0.9) == 0.0     # closer than that already


def test_a_lane_beside_the_person_is_needed_and_a_box_beside_their_line_takes_it():
    person = walker(0.6, 0.0, 0.0, 0.4)
    # 1.6 m hallway, the person 0.6 m from the west wall: the east side has 0.8 m, the diagonal fits
    assert passing_lane(person, 10.0, 1.0, lambda p: hallway(p), [], ROOM, 0.1, 0.1) is not None
    # a box against the east wall where they stand: 0.4 m west, 0.25 m east, neither fits
    assert passing_lane(person, 10.0, 1.0, lambda p: hallway(p), [box(1.35, 1.0)], ROOM, 0.1, 0.1) is None
    # standing 1 m before the box, they leave the east lane free
    assert passing_lane(person, 10.0, 0.0, lambda p: hallway(p), [box(1.35, 1.0)], ROOM, 0.1, 0.1) is not None


def test_the_lane_past_a_person_runs_on_the_side_with_room_from_beside_them_to_past_them():
    person = walker(0.6, 0.0, 0.0, 0.4)                # walking north, the robot comes from the north
    beside, past = passing_lane(person, 10.0, 1.0, lambda p: hallway(p), [], ROOM, 0.1, 0.1)
    # the east side (their right), as far out as it is clear: 0.2 + 0.274 + 0.2 from their line
    # (the wall 0.326 away), beside them and 0.3 m behind them
    assert beside == pytest.approx((1.274, 1.0)) and past == pytest.approx((1.274, 0.7))
    assert passing_lane(person, 10.0, 1.0, lambda p: hallway(p), [box(1.35, 1.0)], ROOM, 0.1, 0.1) is None


def test_a_spot_aside_is_far_enough_off_their_line_for_them_to_walk_past_and_clear():
    person = walker(0.6, 0.0, 0.0, 0.4)
    wide = lambda p: np.minimum(p[:, 0] + 2.0, 1.6 - p[:, 0])       # a room: the west wall at x = -2
    spot = side_spot(person, 10.0, np.array((0.6, 3.0)), wide, [], 0.274, 0.95, 1.2, 0.1)
    assert spot == pytest.approx((-0.35, 3.0))                         # west, 0.95 off their line
    # in the 1.6 m hallway no spot is 0.95 off their line with 0.274 clear
    assert side_spot(person, 10.0, np.array((0.6, 3.0)), lambda p: hallway(p), [], 0.274, 0.95, 1.2, 0.1) is None


def test_only_someone_walking_towards_the_robot_across_its_way_is_oncoming():
    here = np.array((0.8, 3.0))
    way = way_points(here, np.array([[0.8, 0.0]]), 0.1, 4.0)
    coming = walker(0.6, 0.5, 0.0, 0.4)
    assert walking_towards([coming], here, way, 10.0, 0.6, 0.2, 0.6) is coming
    going = walker(0.6, 0.5, 0.0, -0.4)
    assert walking_towards([going], here, way, 10.0, 0.6, 0.2, 0.6) is None
    standing = Track(0, 0.6, 0.5, 0.0, 0.0, 0.2, 10.0, True, None)
    assert walking_towards([standing], here, way, 10.0, 0.6, 0.2, 0.6) is None
    elsewhere = walker(5.0, 0.5, 0.0, 0.4)                       # a parallel hallway 4 m off the way
    assert walking_towards([elsewhere], here, way, 10.0, 0.6, 0.2, 0.6) is None
    behind = walker(0.8, 3.5, 0.0, -0.4)        # coming after the robot as it drives away south
    assert walking_towards([behind], here, way, 10.0, 0.6, 0.2, 0.6) is None


def test_way_points_are_evenly_spaced_along_the_route_and_stop_at_its_length():
    way = way_points(np.zeros(2), np.array([[1.0, 0.0], [1.0, 1.0]]), 0.25, 1.5)
    assert len(way) == 7
    assert np.allclose(way[4], (1.0, 0.0)) and np.allclose(way[-1], (1.0, 0.5))


class Phases:
    caps = (0, 0, 0)

    def __init__(self):
        self.time = collections.Counter()
        self.entered = collections.Counter()
        self.last = None

    def observe(self, world, truth, twist, error):
        self.time[world.phase] += 0.05
        if world.phase != self.last:
            self.entered[world.phase] += 1
            self.last = world.phase

    def end(self, *args):
        pass


def test_in_the_2019_hallway_the_robot_waits_for_the_person_to_pass_the_box():
    # without the map's nodes the route runs down the hallway as the person walks up it, past
    # a box against the east wall. Met at the box, the two could neither pass nor turn (the
    # robot broke links, gave way along its trail and went round by a shut door: 60 s)
    world = parse_world(hospital_2019_variants()["2019-no-nodes"], "2019-no-nodes", "hospital")
    phases = Phases()
    report = run_trial("hospital", world, 0, CONFIG, [0, 1, 3], log=phases).report
    assert report["success"] and report["collisions"] == 0
    assert phases.entered["YIELD"] == 1 and 0.5 < phases.time["YIELD"] < H.yield_max_wait
    assert phases.entered["BREAK"] == 0 and phases.entered["GIVE_WAY"] == 0
    assert report["sim_time_s"] < 45.0
