"""People walk their path to its end and back at their speed, are seen by the laser where they
are, and wait while the robot stands close ahead of them."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import beam_nearest, drive, fresh_scan, make_sim, pose, square_room
from sim.people import Walker


def _person_xy(sim, i: int = 0) -> np.ndarray:
    return sim.truth().people[i, :2].copy()


def test_a_person_walks_the_path_back_and_forth_at_their_speed():
    person = {"path": [[1.0, 1.0], [3.0, 1.0]], "speed": 0.4, "radius": 0.2}
    sim = make_sim(square_room(4.0, start=pose(3.5, 3.5, 0.0), people=[person], time_limit=20.0))
    assert np.allclose(_person_xy(sim), (1.0, 1.0))
    # one way is 2 m = 5 s at 0.4 m/s; a round trip 10 s
    for t, x in [(1.25, 1.5), (2.5, 2.0), (5.0, 3.0), (6.25, 2.5), (7.5, 2.0), (10.0, 1.0), (11.25, 1.5)]:
        sim.run_until(t)
        assert _person_xy(sim) == pytest.approx((x, 1.0), abs=1e-6), t
    assert sim.collisions == 0 and not sim.ended


def test_walking_direction_turns_at_the_ends():
    person = {"path": [[1.0, 1.0], [3.0, 1.0]], "speed": 0.5}
    sim = make_sim(square_room(4.0, start=pose(3.5, 3.5, 0.0), people=[person]))
    sim.run_until(1.0)
    a = _person_xy(sim)
    sim.run_until(1.5)
    assert (_person_xy(sim) - a)[0] == pytest.approx(0.25, abs=1e-6)  # outward
    sim.run_until(5.0)
    a = _person_xy(sim)
    sim.run_until(5.5)
    assert (_person_xy(sim) - a)[0] == pytest.approx(-0.25, abs=1e-6)  # on the way back


def test_a_polyline_path_is_walked_leg_by_leg():
    person = {"path": [[1.0, 1.0], [3.0, 1.0], [3.0, 3.0]], "speed": 0.4}
    sim = make_sim(square_room(4.0, start=pose(1.0, 3.2, 0.0), people=[person], time_limit=20.0))
    sim.run_until(7.5)  # 3 m: past the corner by 1 m
    assert _person_xy(sim) == pytest.approx((3.0, 2.0), abs=1e-6)
    sim.run_until(10.0)  # 4 m: at the far end
    assert _person_xy(sim) == pytest.approx((3.0, 3.0), abs=1e-6)
    sim.run_until(15.0)  # back 2 m: at the corner
    assert _person_xy(sim) == pytest.approx((3.0, 1.0), abs=1e-6)


def test_the_laser_sees_a_walking_person_where_they_are():
    person = {"path": [[3.0, 0.5], [3.0, 3.5]], "speed": 0.4, "radius": 0.2}
    sim = make_sim(square_room(4.0, start=pose(1.0, 2.0, 0.0), people=[person], laser={"noise": 0.0}))
    # at t = 3.75 s the person is at (3.0, 2.0), right in front
    sim.run_until(3.7)
    scan = fresh_scan(sim)
    assert scan.timestamp == pytest.approx(3.75, abs=1e-9)
    assert _person_xy(sim) == pytest.approx((3.0, 2.0), abs=1e-6)
    k = beam_nearest(scan, 0.0)
    assert scan.ranges[k] == pytest.approx(1.8, abs=1e-4)
    # 2.5 s later they are 1 m to the left and the beam ahead reaches the wall
    sim.run_until(6.2)
    scan = fresh_scan(sim)
    assert scan.ranges[k] == pytest.approx(3.0 / math.cos(scan.angles()[k]), abs=1e-5)


def test_a_person_waits_while_the_robot_stands_close_ahead():
    # the person walks +x along y = 2 towards a robot standing across the path at x = 2.5
    # (footprint x 2.4..2.6): they stop with their edge 0.5 m from it, centre at x = 1.7
    person = {"path": [[1.0, 2.0], [3.5, 2.0]], "speed": 0.4, "radius": 0.2}
    sim = make_sim(square_room(4.0, start=pose(2.5, 2.0, 0.0), people=[person], time_limit=30.0))
    sim.run_until(1.0)
    assert _person_xy(sim)[0] == pytest.approx(1.4, abs=1e-6)  # walking until then
    sim.run_until(4.0)
    x_paused = _person_xy(sim)[0]
    assert 1.7 - 0.4 * 0.01 - 1e-9 <= x_paused <= 1.7 + 0.4 * 0.01 + 1e-9
    sim.run_until(6.0)
    assert _person_xy(sim)[0] == x_paused  # still waiting
    assert sim.collisions == 0
    # the robot steps aside (+y, 1 m): the person walks on
    drive(sim, 0.0, 0.5, 0.0, 2.0)
    drive(sim, 0.0, 0.0, 0.0, 1.0)
    assert sim.true_pose().y > 2.9
    x_after = _person_xy(sim)[0]
    assert x_after > x_paused + 0.5
    assert sim.collisions == 0 and not sim.ended


def test_a_person_does_not_wait_for_a_robot_behind_them():
    # robot just behind the person (footprint up to x 1.6, the person's edge 0.2 m away)
    person = {"path": [[2.0, 2.0], [3.5, 2.0]], "speed": 0.4, "radius": 0.2}
    sim = make_sim(square_room(4.0, start=pose(1.5, 2.0, 0.0), people=[person]))
    sim.run_until(2.0)
    assert _person_xy(sim) == pytest.approx((2.8, 2.0), abs=1e-6)


def test_a_person_does_not_wait_for_a_robot_far_ahead():
    person = {"path": [[0.5, 2.0], [1.5, 2.0]], "speed": 0.4, "radius": 0.2}
    sim = make_sim(square_room(4.0, start=pose(3.0, 2.0, 0.0), people=[person]))
    sim.run_until(2.0)  # gap from the end of the path (1.5) to the robot (2.9) is 1.2 m
    assert _person_xy(sim) == pytest.approx((1.3, 2.0), abs=1e-6)


def test_a_standing_person_never_moves():
    person = {"path": [[3.0, 3.0]]}
    sim = make_sim(square_room(4.0, start=pose(1.0, 1.0, 0.0), people=[person]))
    sim.run_until(3.0)
    assert np.array_equal(_person_xy(sim), (3.0, 3.0))
    assert sim.truth().people[0, 2] == 0.2  # default radius


def test_walker_skips_repeated_points_and_wraps_the_round_trip():
    w = Walker(np.array([[0.0, 0.0], [0.0, 0.0], [2.0, 0.0], [2.0, 0.0]]))
    assert w.total == 2.0
    w.advance(4.5)  # one full round trip and 0.5 m
    p, d = w.state()
    assert p == pytest.approx((0.5, 0.0)) and d == pytest.approx((1.0, 0.0))
    w.advance(2.0)  # 2.5 of 4: on the way back, 1.5 m from the start
    p, d = w.state()
    assert p == pytest.approx((1.5, 0.0)) and d == pytest.approx((-1.0, 0.0))
