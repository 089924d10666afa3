"""The perceptor's hospital work on the global map: fit (find the robot on it), align
(keep it there against odometry drift) and spotting doorways of the map that are shut.

Pure functions over the `localize` primitives; the perceptor block calls them."""
from __future__ import annotations

import numpy as np

from emc.geometry import Pose
from emc.segments import min_point_distance


def shut_doorways(points_map: np.ndarray, doors: np.ndarray, tolerance: float, min_share: float,
                  spacing: float) -> set[int]:
    """Doorways (segments (D, 2, 2), map frame) across which the laser sees a surface: laser
    points within `tolerance` of the doorway's line cover at least `min_share` of its inner
    part (the jambs excluded). A person in a doorway counts too, for as long as they stand there."""
    shut: set[int] = set()
    if len(points_map) == 0 or len(doors) == 0:
        return shut
    a, e = doors[:, 0], doors[:, 1] - doors[:, 0]                     # (D, 2)
    length = np.hypot(e[:, 0], e[:, 1])
    u = e / np.maximum(length, 1e-12)[:, None]
    rel = points_map[None, :, :] - a[:, None, :]                       # (D, N, 2)
    along = rel[..., 0] * u[:, None, 0] + rel[..., 1] * u[:, None, 1]
    across = np.abs(rel[..., 0] * u[:, None, 1] - rel[..., 1] * u[:, None, 0])
    inner = (along > 0.15 * length[:, None]) & (along < 0.85 * length[:, None]) & (across < tolerance)
    for d in np.flatnonzero(inner.any(axis=1)):
        # covered share: how many `spacing`-wide bins of the inner part hold a point
        bins = np.unique(np.floor(along[d, inner[d]] / spacing).astype(int))
        if len(bins) * spacing >= min_share * 0.7 * length[d]:
            shut.add(int(d))
    return shut


def seen_open(robot: Pose, doors: np.ndarray, scan_angles: np.ndarray, scan_ranges: np.ndarray,
              depth: float) -> set[int]:
    """Doorways whose middle the laser looks through: the beam aimed at the doorway's
    midpoint goes on at least `depth` past it."""
    if (len(doors) == 0 or len(scan_angles) < 2 or not np.isfinite(scan_angles[1] - scan_angles[0])
            or scan_angles[1] == scan_angles[0]):
        return set()    # no doorways; or a scan of fewer than two beams, or a broken header, tells nothing
    mid = robot.inverse().transform_points((doors[:, 0] + doors[:, 1]) / 2.0)   # (D, 2) robot frame
    distance = np.hypot(mid[:, 0], mid[:, 1])
    beam = np.rint((np.arctan2(mid[:, 1], mid[:, 0]) - scan_angles[0]) / (scan_angles[1] - scan_angles[0]))
    on_scan = (beam >= 0) & (beam < len(scan_ranges))
    r = np.asarray(scan_ranges)[np.where(on_scan, beam, 0).astype(np.intp)]
    with np.errstate(invalid="ignore"):
        through = np.isposinf(r) | (np.isfinite(r) & (r > distance + depth))
    return {int(d) for d in np.flatnonzero(on_scan & through)}


def off_doorways(points_map: np.ndarray, doors: np.ndarray, tolerance: float) -> np.ndarray:
    """A mask of the points farther than `tolerance` from every doorway line: a shut door
    often continues a wall exactly, and its points would slide the estimate along that
    wall. Whatever stands in a doorway does not belong to the map."""
    return min_point_distance(points_map, doors) >= tolerance
