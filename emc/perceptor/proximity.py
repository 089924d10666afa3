"""Close proximity: the laser points within a radius of the robot, for the drive controller.

Dynamic obstacles never make it into the local map, so the drive controller steers by
these raw points. Invalid beams (NaN, ±inf, below range_min) are dropped.
"""
from __future__ import annotations

import numpy as np

from emc.io import LaserData


def scan_points(scan: LaserData) -> np.ndarray:
    """Valid beams as (N, 2) points in the robot frame."""
    ranges = np.asarray(scan.ranges, dtype=float)
    angles = scan.angles()
    valid = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
    r, a = ranges[valid], angles[valid]
    return np.column_stack((r * np.cos(a), r * np.sin(a)))


def close_proximity(scan: LaserData, radius: float) -> np.ndarray:
    points = scan_points(scan)
    return points[np.hypot(points[:, 0], points[:, 1]) <= radius]
