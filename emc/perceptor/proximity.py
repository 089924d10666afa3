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
    close = point_segment_distance(np.zeros(2), walls_robot[:, 0], walls_robot[:, 1]) <= radius
    a, ab = walls_robot[close, 0], walls_robot[close, 1] - walls_robot[close, 0]
    if len(a) == 0:
        return np.empty((0, 2))
    lengths = np.hypot(ab[:, 0], ab[:, 1])
    counts = np.maximum(2, np.ceil(lengths / spacing).astype(int) + 1)
    owner = np.repeat(np.arange(len(a)), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    t = (np.arange(counts.sum()) - first) / (counts[owner] - 1)
    points = a[owner] + t[:, None] * ab[owner]
    near = np.hypot(points[:, 0], points[:, 1]) <= radius
    return points[near & in_blind_sector(points, scan)]
