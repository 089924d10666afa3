"""The perceptor's hospital work on the global map: fit (find the robot on it), align
(keep it there against odometry drift) and spotting doorways of the map that are shut.

Pure functions over the `localize` primitives; the perceptor block calls them."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from emc.geometry import Pose
from emc.segments import min_point_distance, point_segment_distance


@dataclass(frozen=True)
class DoorBand:
    """The nodes of a grid that lie near a map's doorways: a laser point is near a doorway
    only if its nearest node is marked. A scan has a thousand points and a few of them
    near a doorway; the doorway tests then look at those few (`near_doorways`)."""
    origin: np.ndarray   # (2,) map point of node (0, 0); node (i, j) is origin + (j, i) * cell
    cell: float
    near: np.ndarray     # (H, W) bool: rows along y


def door_band(doors: np.ndarray, tolerance: float, cell: float) -> DoorBand:
    """The band of the doorways (segments (D, 2, 2), map frame) for points within
    `tolerance` of one: a point that close has its nearest node within tolerance +
    cell * sqrt(2) / 2, so the nodes within tolerance + cell are marked (the rest is slack
    for rounding); the grid reaches past every doorway by more than that."""
    reach = tolerance + cell
    ends = np.asarray(doors, dtype=float).reshape(-1, 2)
    if len(ends) == 0:
        return DoorBand(np.zeros(2), cell, np.zeros((1, 1), dtype=bool))
    origin = ends.min(axis=0) - reach - cell
    w, h = (np.ceil((ends.max(axis=0) + reach + cell - origin) / cell).astype(int) + 1)
    near = np.zeros((h, w), dtype=bool)
    span = int(math.ceil(reach / cell)) + 1
    for a, b in np.asarray(doors, dtype=float).reshape(-1, 2, 2):   # each doorway over its own box
        j0, i0 = np.maximum(np.floor((np.minimum(a, b) - origin) / cell).astype(int) - span, 0)
        j1, i1 = np.minimum(np.ceil((np.maximum(a, b) - origin) / cell).astype(int) + span + 1, (w, h))
        jj, ii = np.meshgrid(np.arange(j0, j1), np.arange(i0, i1))
        nodes = origin + np.stack((jj, ii), axis=-1) * cell
        near[i0:i1, j0:j1] |= point_segment_distance(nodes, a, b) < reach
    return DoorBand(origin, cell, near)


def near_doorways(band: DoorBand, points_map: np.ndarray) -> np.ndarray:
    """(N,) bool: the points (map frame) whose nearest node of the band is marked; every
    point within the band's tolerance of a doorway is among them."""
    h, w = band.near.shape
    node = np.rint((points_map - band.origin) / band.cell)
    on_grid = (node >= 0) & (node < (w, h))
    ok = on_grid[:, 0] & on_grid[:, 1]
    return ok & band.near.ravel()[np.where(ok, node[:, 1] * w + node[:, 0], 0).astype(np.intp)]


def shut_doorways(points_map: np.ndarray, doors: np.ndarray, tolerance: float, min_share: float,
                  spacing: float, band: DoorBand | None = None) -> set[int]:
    """Doorways (segments (D, 2, 2), map frame) across which the laser sees a surface: laser
    points within `tolerance` of the doorway's line cover at least `min_share` of its inner
    part (the jambs excluded). A person in a doorway counts too, for as long as they stand there.
    `band`: `door_band(doors, tolerance, ...)`, to look only at the points near a doorway."""
    shut: set[int] = set()
    if band is not None and len(points_map):
        points_map = points_map[near_doorways(band, points_map)]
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


def off_doorways(points_map: np.ndarray, doors: np.ndarray, tolerance: float,
                 band: DoorBand | None = None) -> np.ndarray:
    """A mask of the points farther than `tolerance` from every doorway line: a shut door
    often continues a wall exactly, and its points would slide the estimate along that
    wall. Whatever stands in a doorway does not belong to the map. `band`: `door_band(doors,
    tolerance, ...)`, to measure only the points near a doorway (the others are off them)."""
    if band is None:
        return min_point_distance(points_map, doors) >= tolerance
    off = ~near_doorways(band, points_map)
    near = np.flatnonzero(~off)
    off[near] = min_point_distance(points_map[near], doors) >= tolerance
    return off
