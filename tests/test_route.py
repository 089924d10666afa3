"""What the path planner asks about the way ahead (emc/planner/route.py), alone: how far it can drive straight, a shut doorway in front, the heading of the last leg."""
from __future__ import annotations

import math

import numpy as np
import pytest

from emc.planner.free_roadmap import clearance_map
from emc.geometry import wrap_angle
from emc.planner.route import cruise_heading, door_in_front, points_along, straight_reach, way_crosses

# an L of 1.6 m corridors: along y = 0..1.6 from x = 0 to 6, then up x = 4.4..6 to y = 6
L_WALLS = np.array([[[0, 0], [6, 0]], [[6, 0], [6, 6]], [[6, 6], [4.4, 6]], [[4.4, 6], [4.4, 1.6]],
                    [[4.4, 1.6], [0, 1.6]], [[0, 1.6], [0, 0]]], dtype=float)


def _cmap():
    return clearance_map(L_WALLS, [np.array([[0.5, 0.5], [1.0, 0.5], [1.0, 1.0], [0.5, 1.0]])], 0.025, 0.22)


def test_straight_reach_stops_at_the_corner():
    cmap = _cmap()
    here = np.array([0.8, 0.8])
    ahead = np.array([[2.0, 0.8], [3.5, 0.8], [5.2, 0.8], [5.2, 3.0], [5.2, 5.0]])
    # along the bottom corridor all three are straight ahead; round the corner none is
    assert straight_reach(cmap, here, ahead, 0.35, np.zeros((0, 2, 2))) == 3
    # a node behind the inner corner stops the count there, even if a later one were visible
    assert straight_reach(cmap, here, ahead[[0, 3, 2]], 0.35, np.zeros((0, 2, 2))) == 1
    # too much clearance asked for a 1.6 m corridor (0.8 m to either wall): not even the first
    # node 2.7 m on (only within 0.85 m of either end does the ends' own clearance suffice)
    assert straight_reach(cmap, here, ahead[1:], 0.85, np.zeros((0, 2, 2))) == 0


def test_straight_reach_never_cuts_across_what_blocked_the_way():
    cmap = _cmap()
    blocked = np.array([[[2.8, 0.2], [2.8, 1.4]]])          # seen across the corridor
    ahead = np.array([[2.0, 0.8], [3.5, 0.8]])
    assert straight_reach(cmap, np.array([0.8, 0.8]), ahead, 0.35, blocked) == 1


def test_door_in_front_needs_the_route_across_it_and_the_robot_before_it():
    doors = np.array([[[2.0, 1.6], [3.0, 1.6]]])             # a 1 m doorway in the corridor's top wall
    beyond = np.array([[2.5, 2.5]])
    assert door_in_front(np.array([2.5, 1.0]), beyond, doors, [0], 0.8) == 0      # 0.6 m before it
    assert door_in_front(np.array([2.5, 0.7]), beyond, doors, [0], 0.8) is None   # 0.9 m: too far
    assert door_in_front(np.array([1.9, 1.2]), beyond, doors, [0], 0.8) is None   # beside, beyond its width
    assert door_in_front(np.array([2.5, 1.0]), np.array([[4.0, 1.0]]), doors, [0], 0.8) is None  # not through
    assert door_in_front(np.array([2.5, 1.0]), beyond, doors, [], 0.8) is None   # asked already


def test_door_in_front_keeps_a_margin_inside_the_doorway_s_width():
    doors = np.array([[[2.0, 1.6], [3.0, 1.6]]])
    beyond = np.array([[2.5, 2.5]])
    edge = np.array([2.96, 1.0])                             # 0.46 m along from the middle of a 1 m door
    assert door_in_front(edge, beyond, doors, [0], 0.8) == 0
    assert door_in_front(edge, beyond, doors, [0], 0.8, margin=0.1) is None
    assert door_in_front(np.array([2.85, 1.0]), beyond, doors, [0], 0.8, margin=0.1) == 0


def test_the_last_leg_is_driven_on_the_diagonal_nearest_the_cabinet_until_it_is_time_to_turn():
    speed, rate, slack, diagonal = 0.71, 1.2, 1.0, math.pi / 4
    facing_west = math.pi                       # the cabinet's heading at the end of the leg
    # 3 m due south to the visit pose: sideways (facing west) it would go at 0.5 m/s
    far = cruise_heading(np.array((0.0, 3.0)), np.array((0.0, 0.0)), facing_west, speed, rate, slack, diagonal)
    way = -math.pi / 2
    assert abs(abs(wrap_angle(far - way)) - diagonal) < 1e-9        # on a diagonal of the way ...
    assert abs(wrap_angle(facing_west - far)) == pytest.approx(diagonal)   # ... the one nearer the cabinet
    # close in there is no time left to turn the last 45 degrees: face the cabinet
    near = cruise_heading(np.array((0.0, 0.8)), np.array((0.0, 0.0)), facing_west, speed, rate, slack, diagonal)
    assert near == facing_west
    # the switch comes where the rest of the leg takes the turn's time plus the slack
    switch = speed * (diagonal / rate + slack)
    assert cruise_heading(np.array((0.0, switch + 0.01)), np.zeros(2), facing_west, speed, rate, slack,
                          diagonal) != facing_west
    assert cruise_heading(np.array((0.0, switch - 0.01)), np.zeros(2), facing_west, speed, rate, slack,
                          diagonal) == facing_west


def test_points_along_spreads_each_leg_and_ends_on_its_node():
    points, legs, is_end = points_along(np.array([0.0, 0.0]), np.array([[1.0, 0.0], [1.0, 0.25]]), 0.3)
    # leg 0 (1 m): 3 inner points at 0.25 m spacing, then its end; leg 1 (0.25 m): only its end
    np.testing.assert_allclose(points, [[0.25, 0], [0.5, 0], [0.75, 0], [1, 0], [1, 0.25]])
    assert legs.tolist() == [0, 0, 0, 0, 1] and is_end.tolist() == [False, False, False, True, True]
    empty, _, _ = points_along(np.zeros(2), np.zeros((0, 2)), 0.1)
    assert empty.shape == (0, 2)


def test_way_crosses_a_segment_only_when_a_leg_does():
    way = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    across_second_leg = np.array([[[1.5, 1.0], [2.5, 1.0]]])
    beside = np.array([[[0.5, 0.5], [1.5, 0.5]]])
    assert way_crosses(way, across_second_leg)
    assert not way_crosses(way, beside)
    assert not way_crosses(way[:1], across_second_leg)      # a single point is no way
