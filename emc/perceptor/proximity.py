"""Close proximity: the laser points within a radius of the robot, for the drive controller.

Dynamic obstacles never make it into the local map, so the drive controller steers by
these raw points. Invalid beams (NaN, ±inf, below range_min) are dropped.
"""
from __future__ import annotations

import numpy as np

from emc.io import LaserData
from emc.segments import point_segment_distance


# (angle_min, angle_increment, beams) -> cosine and sine of the beams' angles (`beam_trig`)
_BEAM_TRIG: dict[tuple[float, float, int], tuple[np.ndarray, np.ndarray]] = {}
_BEAM_TRIG_KEPT = 8   # laser geometries remembered (one laser has one; a broken header makes more)


def beam_trig(scan: LaserData) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine of every beam's angle (`scan.angles()`, read-only), computed once per
    laser geometry: every scan of a laser has the same beams, and np.cos and np.sin give an
    element the same bits whichever others are in the array with it."""
    key = (scan.angle_min, scan.angle_increment, len(scan.ranges))
    trig = _BEAM_TRIG.get(key)
    if trig is None:
        angles = scan.angles()
        trig = (np.cos(angles), np.sin(angles))
        for values in trig:
            values.setflags(write=False)
        if len(_BEAM_TRIG) >= _BEAM_TRIG_KEPT:
            _BEAM_TRIG.clear()
        _BEAM_TRIG[key] = trig
    return trig


def scan_points(scan: LaserData) -> np.ndarray:
    """Valid beams as (N, 2) points in the robot frame."""
    ranges = np.asarray(scan.ranges, dtype=float)
    cos, sin = beam_trig(scan)
    valid = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
    r = ranges[valid]
    points = np.empty((len(r), 2))   # filled by column: np.column_stack costs more than the arithmetic
    points[:, 0] = r * cos[valid]
    points[:, 1] = r * sin[valid]
    return points


def close_proximity(points: np.ndarray, radius: float) -> np.ndarray:
    """The scan points (robot frame, from `scan_points`) within `radius` of the robot."""
    return points[np.hypot(points[:, 0], points[:, 1]) <= radius]


def in_blind_sector(points: np.ndarray, scan: LaserData) -> np.ndarray:
    """Mask of the points (robot frame) at bearings the scan's beams do not cover."""
    first, last = scan.field_of_view()
    bearing = np.arctan2(points[:, 1], points[:, 0])
    return (bearing < first) | (bearing > last)


def remembered_walls(walls_robot: np.ndarray, scan: LaserData, radius: float, spacing: float) -> np.ndarray:
    """Points along known walls (segments (K, 2, 2) in the robot frame) that lie within
    `radius` and outside the laser's field of view: PICO cannot see behind itself, and
    turning on the spot next to a wall must not swing its corners into it."""
    if len(walls_robot) == 0:
        return np.empty((0, 2))
    # only walls that come within the radius of the robot (the origin) matter
    close = walls_robot[point_segment_distance(_ORIGIN, walls_robot[:, 0], walls_robot[:, 1]) <= radius]
    if len(close) == 0:
        return np.empty((0, 2))
    a = close[:, 0]
    ab = close[:, 1] - a
    lengths = np.hypot(ab[:, 0], ab[:, 1])
    counts = np.maximum(2, np.ceil(lengths / spacing).astype(int) + 1)
    # each wall's samples at k / (count - 1), k = 0 .. count - 1: its fractions from the cache,
    # its start and vector repeated for them (fewer calls than indexing every sample's wall)
    t = np.concatenate([_fractions(count) for count in counts.tolist()])
    points = np.repeat(a, counts, axis=0) + t[:, None] * np.repeat(ab, counts, axis=0)
    near = np.hypot(points[:, 0], points[:, 1]) <= radius
    return points[near & in_blind_sector(points, scan)]


_ORIGIN = np.zeros(2)       # the robot, in its own frame
_FRACTIONS: dict[int, np.ndarray] = {}   # count -> np.arange(count) / (count - 1), read-only


def _fractions(count: int) -> np.ndarray:
    """np.arange(count) / (count - 1): the places of a wall's count samples along it (count >= 2;
    bounded by the longest wall within reach)."""
    steps = _FRACTIONS.get(count)
    if steps is None:
        steps = np.arange(count) / (count - 1)
        steps.setflags(write=False)
        _FRACTIONS[count] = steps
    return steps
