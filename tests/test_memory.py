"""The perceptor's memory of the blind sector (emc/perceptor/memory.py): `remember` keeps a
point while it is behind the robot, near and young enough, `recalled` gives it back in the
robot frame, and `with_hidden_side` adds the layers behind an object's seen face."""
from __future__ import annotations

import math

import numpy as np
import pytest

from emc.geometry import Pose
from emc.io import LaserData
from emc.perceptor.memory import Memory, recalled, remember, with_hidden_side

# the simulator's default laser: beams from -2 rad to +2 rad, a blind sector of ~2.28 rad behind
SCAN = LaserData(range_min=0.01, range_max=10.0, angle_min=-2.0, angle_max=2.0, angle_increment=0.01,
                 timestamp=0.0, ranges=np.ones(401, dtype=np.float32))
NONE = np.empty((0, 2))
REACH, MAX_AGE = 2.0, 5.0


def _in_frame(pose: Pose, world_xy: np.ndarray) -> np.ndarray:
    """world_xy seen from pose, by hand (not through Pose)."""
    dx, dy = world_xy[0] - pose.x, world_xy[1] - pose.y
    c, s = math.cos(pose.a), math.sin(pose.a)
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def test_scan_covers_plus_minus_two_radians():
    first, last = SCAN.field_of_view()
    assert first == -2.0 and last == pytest.approx(2.0, abs=1e-12)


def test_seen_points_are_stored_in_the_zero_frame_with_their_time():
    pose = Pose(1.0, 2.0, 0.3)
    mem = remember(Memory(), pose, SCAN, np.array([[0.8, 0.1]]), 4.0, REACH, MAX_AGE)
    c, s = math.cos(0.3), math.sin(0.3)
    np.testing.assert_allclose(mem.points, [[1.0 + 0.8 * c - 0.1 * s, 2.0 + 0.8 * s + 0.1 * c]], atol=1e-12)
    np.testing.assert_array_equal(mem.times, [4.0])


def test_point_behind_after_a_half_turn_is_recalled_then_dropped_when_seen_again():
    seen_at = Pose(1.0, 2.0, 0.3)
    mem = remember(Memory(), seen_at, SCAN, np.array([[0.8, 0.1]]), 0.0, REACH, MAX_AGE)
    world = mem.points[0].copy()
    assert len(recalled(mem, seen_at, SCAN, 1.5)) == 0          # in view: the scan shows it

    turned = Pose(1.1, 2.0, 0.3 + math.pi)                      # turned its back on it, moved 0.1 m
    mem = remember(mem, turned, SCAN, NONE, 1.0, REACH, MAX_AGE)
    assert len(mem.points) == 1 and mem.times[0] == 0.0         # kept, with its first time
    back = recalled(mem, turned, SCAN, 1.5)
    expected = _in_frame(turned, world)
    assert abs(math.atan2(expected[1], expected[0])) > 2.0       # really in the blind sector
    np.testing.assert_allclose(back, [expected], atol=1e-9)
    assert np.hypot(*back[0]) == pytest.approx(math.hypot(world[0] - 1.1, world[1] - 2.0), abs=1e-9)
    assert len(recalled(mem, turned, SCAN, 0.5)) == 0           # beyond the radius asked for

    facing = Pose(1.1, 2.0, 0.3)                                # turned back: the laser sees it again
    mem = remember(mem, facing, SCAN, NONE, 2.0, REACH, MAX_AGE)
    assert len(mem.points) == 0 and len(mem.times) == 0
    assert len(recalled(mem, facing, SCAN, 1.5)) == 0


def test_a_point_beyond_reach_is_dropped():
    pose = Pose(0.0, 0.0, 0.0)
    seen = np.array([[0.5, 0.0], [1.5, 0.0]])
    mem = remember(Memory(), pose, SCAN, seen, 0.0, REACH, MAX_AGE)
    behind = Pose(0.0, 0.0, math.pi)
    kept = remember(mem, behind, SCAN, NONE, 0.1, 1.0, MAX_AGE)  # reach 1.0: only the near one
    np.testing.assert_allclose(kept.points, [[0.5, 0.0]], atol=1e-12)
    assert len(remember(mem, behind, SCAN, NONE, 0.1, 2.0, MAX_AGE).points) == 2


def test_a_point_older_than_max_age_is_dropped():
    pose = Pose(0.0, 0.0, 0.0)
    mem = remember(Memory(), pose, SCAN, np.array([[0.5, 0.2]]), 10.0, REACH, 1.5)
    behind = Pose(0.0, 0.0, math.pi)
    assert len(remember(mem, behind, SCAN, NONE, 11.5, REACH, 1.5).points) == 1   # exactly max_age: kept
    assert len(remember(mem, behind, SCAN, NONE, 11.6, REACH, 1.5).points) == 0
    # a fresh point seen at the same call is added regardless
    mem = remember(mem, behind, SCAN, np.array([[0.3, 0.0]]), 12.0, REACH, 1.5)
    np.testing.assert_allclose(mem.points, [[-0.3, 0.0]], atol=1e-12)
    np.testing.assert_array_equal(mem.times, [12.0])


def test_with_hidden_side_adds_layers_along_each_beam():
    points = np.array([[1.0, 0.0], [0.0, -2.0], [3.0, 4.0]])
    out = with_hidden_side(points, 0.2, 0.1)
    np.testing.assert_allclose(out, [[1.0, 0.0], [0.0, -2.0], [3.0, 4.0],
                                     [1.1, 0.0], [0.0, -2.1], [3.06, 4.08],
                                     [1.2, 0.0], [0.0, -2.2], [3.12, 4.16]], atol=1e-12)


def test_with_hidden_side_without_depth_or_points_returns_the_input():
    points = np.array([[1.0, 0.0]])
    assert with_hidden_side(points, 0.0, 0.1) is points
    empty = np.empty((0, 2))
    assert with_hidden_side(empty, 0.2, 0.1) is empty
