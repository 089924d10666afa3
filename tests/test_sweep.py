"""The drive's last guards (emc/drive/potential_field.py): `sweep_is_clear` plays a twist
forward and refuses one that brings the 0.2 x 0.4 m footprint within the margin of a laser
point (a corner swung by a turn included), and `slide` finds a heading a little to the side
when the straight one is held back by a point grazing a corner."""
from __future__ import annotations

import math

import numpy as np
import pytest

from emc.drive.potential_field import footprint_clearance, guard_speed, slide, sweep_is_clear
from emc.geometry import FOOTPRINT_HALF_X as HX, FOOTPRINT_HALF_Y as HY

MARGIN, HORIZON = 0.03, 0.3
DECEL, LATENCY = 1.2, 0.1            # emc/config.toml's guard
DIRECTIONS, MAX_ANGLE = 24, 1.2      # 15 degrees apart, up to 68.75 degrees aside


def _clear(points, velocity, turn=0.0) -> bool:
    return sweep_is_clear(np.array(points, dtype=float), np.array(velocity, dtype=float), turn,
                          HORIZON, HX, HY, MARGIN)


def test_footprint_is_the_2019_box():
    assert (HX, HY) == (0.1, 0.2)


def test_backing_into_a_point_behind_is_refused_driving_away_is_not():
    behind = [[-HX - 0.05, 0.0]]                        # 5 cm behind the back face
    assert not _clear(behind, [-0.15, 0.0])             # 4.5 cm closer: 5 mm left < margin
    assert _clear(behind, [0.15, 0.0])
    assert _clear(behind, [-0.05, 0.0])                 # 1.5 cm closer: 3.5 cm left >= margin


def test_a_turn_swinging_the_back_corner_into_a_point_is_refused():
    point = [[-HX - 0.04, HY - 0.03]]                   # 4 cm behind the back face, by the left corner
    assert footprint_clearance(np.array(point), HX, HY)[0][0] == pytest.approx(0.04)
    assert not _clear(point, [0.0, 0.0], 1.0)           # counter-clockwise: that corner goes back
    assert _clear(point, [0.0, 0.0], -1.0)              # clockwise: it comes forward


def test_along_a_wall_already_within_the_margin_sliding_is_allowed_approaching_is_not():
    ys = np.arange(-1.0, 1.0 + 1e-9, 0.02)
    wall = np.column_stack((np.full(len(ys), HX + 0.02), ys))   # 2 cm from the front face
    assert _clear(wall, [0.0, 0.15])                    # parallel: never closer than now
    assert _clear(wall, [0.0, -0.15])
    assert _clear(wall, [-0.1, 0.0])                    # away
    assert not _clear(wall, [0.05, 0.0])                # towards: 1.5 cm closer
    assert not _clear(wall, [0.05, 0.15])               # sliding while closing in


def test_nothing_near_or_no_motion_is_clear():
    assert _clear(np.empty((0, 2)), [0.5, 0.0])
    assert _clear([[-HX - 0.01, 0.0]], [0.0, 0.0])      # standing still
    assert _clear([[-3.0, 0.0]], [-0.15, 0.0])          # far beyond what the motion reaches


def test_slide_slips_past_a_point_grazing_the_front_left_corner():
    # 1 mm ahead of the front face grown by the margin, 0.5 mm inside its left side
    point = np.array([[HX + MARGIN + 0.001, HY + MARGIN - 0.0005]])
    velocity = np.array([0.3, 0.0])
    straight = guard_speed(velocity, point, HX, HY, MARGIN, DECEL, LATENCY)
    assert np.hypot(*straight) < 0.01                   # held back: 1 mm of room
    out = slide(velocity, point, HX, HY, MARGIN, DECEL, LATENCY, DIRECTIONS, MAX_ANGLE)
    assert float(out @ velocity) > 0.0                  # progress along the way asked for
    # the first heading that clears the corner: 30 degrees to the right, at full speed
    np.testing.assert_allclose(out, 0.3 * np.array([math.cos(-math.pi / 6), math.sin(-math.pi / 6)]),
                               atol=1e-9)
    np.testing.assert_allclose(guard_speed(out, point, HX, HY, MARGIN, DECEL, LATENCY), out, atol=1e-12)


def test_slide_without_points_returns_the_velocity_unchanged():
    velocity = np.array([0.2, -0.1])
    out = slide(velocity, np.empty((0, 2)), HX, HY, MARGIN, DECEL, LATENCY, DIRECTIONS, MAX_ANGLE)
    np.testing.assert_array_equal(out, velocity)
