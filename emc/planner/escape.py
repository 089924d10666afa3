"""The path planner's escape-room geometry: where to line up before a door, how to head
through a corridor, where to explore when no door is in sight. Pure functions."""
from __future__ import annotations

import math

import numpy as np

from emc.geometry import FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y, Pose
from emc.perceptor.types import Exit, LocalMap

HALF_X, HALF_Y = FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y


def travel_angle(width: float, margin: float) -> float:
    """The angle between the robot's x axis and its direction of travel in a corridor of
    this width: as close to the diagonal (fastest with per-axis caps) as the footprint's
    width across the corridor allows, sideways (0.2 m across) when the corridor is narrow."""
    room = width - 2.0 * margin
    for phi in np.linspace(math.pi / 4, math.pi / 2, 46):
        if 2.0 * (HALF_X * math.sin(phi) + HALF_Y * math.cos(phi)) <= room:
            return float(phi)
    return math.pi / 2


def corridor_heading(exit_: Exit, margin: float) -> float:
    """The robot heading that travels along the corridor axis at `travel_angle`."""
    axis = math.atan2(exit_.axis[1], exit_.axis[0])
    return axis - travel_angle(exit_.width, margin)


def approach_point(exit_: Exit, distance: float, margin: float) -> Pose:
    """On the corridor axis, `distance` before its entrance, already heading through it."""
    p = exit_.entrance - exit_.axis * distance
    return Pose(float(p[0]), float(p[1]), corridor_heading(exit_, margin))


def along_axis(exit_: Exit, xy: np.ndarray) -> tuple[float, float]:
    """Position along the corridor axis (0 at the entrance, positive out of the room) and
    the signed lateral offset from it."""
    d = xy - exit_.entrance
    return float(np.dot(d, exit_.axis)), float(d[0] * -exit_.axis[1] + d[1] * exit_.axis[0])


def beside_nothing(exit_: Exit, points: np.ndarray, along: float, window: float) -> bool:
    """Out of the corridor: no laser point (zero frame) beside the robot within the
    corridor's width plus a margin, over `window` behind and ahead of it."""
    if len(points) == 0:
        return True
    d = points - exit_.entrance
    p_along = d @ exit_.axis
    p_lateral = d @ np.array((-exit_.axis[1], exit_.axis[0]))
    beside = (np.abs(p_along - along) < window) & (np.abs(p_lateral) < exit_.width / 2 + 0.3)
    return not np.any(beside)


def exit_target(exit_: Exit, past_end: float, margin: float) -> Pose:
    """Down the axis, past the end of the corridor's walls as far as they were seen."""
    reach = max(exit_.length_seen, 1.0) + past_end + 1.0
    p = exit_.entrance + exit_.axis * reach
    return Pose(float(p[0]), float(p[1]), corridor_heading(exit_, margin))


def explore_target(local: LocalMap | None, robot: Pose, step: float, scans_done: int) -> Pose:
    """Another spot to scan from: the middle of the walls seen so far when the robot is
    away from it (a door at a grazing angle shows from the middle), else `step` towards the
    longest stretch of the surroundings without a wall (the unexplored side)."""
    here = np.array((robot.x, robot.y))
    walls = local.walls if local is not None else []
    if walls:
        mids = np.array([(w.start + w.end) / 2 for w in walls])
        lengths = np.array([max(w.length, 1e-3) for w in walls])
        centre = (mids * lengths[:, None]).sum(axis=0) / lengths.sum()
        if np.hypot(*(centre - here)) > 0.5 and scans_done % 2 == 1:
            return Pose(float(centre[0]), float(centre[1]), math.nan)
        bearings = _wall_bearings(walls, here)
        direction = _largest_gap(bearings)
    else:
        direction = robot.a + math.pi * (scans_done % 2)
    p = here + step * np.array((math.cos(direction), math.sin(direction)))
    return Pose(float(p[0]), float(p[1]), math.nan)


def _wall_bearings(walls, here: np.ndarray) -> np.ndarray:
    samples = []
    for w in walls:
        for t in np.linspace(0.0, 1.0, max(2, int(w.length / 0.1))):
            p = w.start + t * (w.end - w.start)
            samples.append(math.atan2(p[1] - here[1], p[0] - here[0]))
    return np.sort(np.array(samples))


def _largest_gap(bearings: np.ndarray) -> float:
    """The middle of the widest angular gap between wall bearings."""
    if len(bearings) < 2:
        return 0.0
    gaps = np.diff(np.concatenate((bearings, [bearings[0] + 2 * math.pi])))
    k = int(np.argmax(gaps))
    return float(bearings[k] + gaps[k] / 2)
