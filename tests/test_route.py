"""The path planner's two questions about the way ahead (emc/planner/route.py), alone."""
from __future__ import annotations

import numpy as np

from emc.planner.free_roadmap import clearance_map
from emc.planner.route import door_in_front, straight_reach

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
