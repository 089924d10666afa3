"""The guard's way out for a robot already squeezed (a point within guard_margin): it may move
as long as no point comes closer than the closest is now. Only what squeezes it may come that
close: sliding along the wall it touches stays allowed, but backing into a person right behind
it while a box presses at its side is not (the faults campaign's one collision, h2019-00059 at
a310d5e: the robot backed, blind, and turned into the waiting person)."""
from __future__ import annotations

import numpy as np

from emc.config import load_config
from emc.drive.potential_field import sweep_is_clear
from emc.geometry import FOOTPRINT_HALF_X as HX, FOOTPRINT_HALF_Y as HY

MARGIN = load_config().drive.guard_margin
HORIZON = 0.5


def _box_at_the_right_side() -> np.ndarray:
    """A box face 5 mm beside the footprint's right side, along its length."""
    return np.column_stack((np.linspace(-0.3, 0.3, 61), np.full(61, -HY - 0.005)))


def _person_behind(gap: float) -> np.ndarray:
    """The near half of a 0.2 m radius person, `gap` behind the footprint's back (x = -HX)."""
    centre = np.array([-HX - gap - 0.2, 0.0])
    angles = np.linspace(-np.pi / 2, np.pi / 2, 31)
    return centre + 0.2 * np.column_stack((np.cos(angles), np.sin(angles)))


def test_squeezed_by_a_box_the_robot_may_not_back_into_a_person_behind():
    points = np.vstack([_box_at_the_right_side(), _person_behind(0.08)])
    # 5.5 cm back in the horizon: the person 2.5 cm behind, within the margin, yet no closer
    # than the box is now; alone, the person may be backed up to only as far as the margin
    backing = np.array([-0.11, 0.0])
    assert not sweep_is_clear(points, backing, 0.0, HORIZON, HX, HY, MARGIN)
    assert sweep_is_clear(_person_behind(0.08), backing * 0.4, 0.0, HORIZON, HX, HY, MARGIN)


def test_squeezed_by_a_wall_the_robot_may_slide_along_it():
    wall = np.column_stack((np.linspace(-1.0, 1.0, 201), np.full(201, -HY - 0.02)))   # 2 cm beside it
    assert sweep_is_clear(wall, np.array([0.3, 0.0]), 0.0, HORIZON, HX, HY, MARGIN)
    assert sweep_is_clear(wall, np.array([0.3, 0.05]), 0.0, HORIZON, HX, HY, MARGIN)   # and away from it


def test_squeezed_it_may_still_move_away_from_both():
    points = np.vstack([_box_at_the_right_side(), _person_behind(0.08)])
    assert sweep_is_clear(points, np.array([0.15, 0.1]), 0.0, HORIZON, HX, HY, MARGIN)
