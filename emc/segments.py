"""Vectorised distances between points and straight segments (walls, doorways, links).

One home for them: the planner's roadmap, the perceptor and the simulator's bounds all
ask the same questions of the same kind of geometry."""
from __future__ import annotations

import numpy as np


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the 2D cross product, over the last axis."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p to segments ab; all (..., 2), broadcast together."""
    ab = b - a
    # the ufuncs themselves: np.clip's and np.linalg.norm's Python wrappers cost more than the
    # work on the few segments of a tick (np.maximum differs from np.clip only in the sign of
    # a zero t, which leaves a + t * ab as it is; norm is the root of the summed squares)
    t = np.minimum(np.maximum(np.add.reduce((p - a) * ab, axis=-1)
                              / np.maximum(np.add.reduce(ab * ab, axis=-1), 1e-300), 0.0), 1.0)
    d = p - (a + t[..., None] * ab)
    return np.sqrt(np.add.reduce(d * d, axis=-1))


def segment_distance(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance between segments p1p2 and q1q2 (all (..., 2), broadcast).

    Two segments that cross are 0 apart; otherwise the closest pair of points always
    involves an endpoint of one of them, so the minimum of four point-to-segment
    distances is exact (touching, collinear and degenerate cases included)."""
    d = np.minimum(np.minimum(point_segment_distance(p1, q1, q2), point_segment_distance(p2, q1, q2)),
                   np.minimum(point_segment_distance(q1, p1, p2), point_segment_distance(q2, p1, p2)))
    r, s = p2 - p1, q2 - q1
    crossing = (cross(s, p1 - q1) * cross(s, p2 - q1) < 0) & (cross(r, q1 - p1) * cross(r, q2 - p1) < 0)
    return np.where(crossing, 0.0, d)


def min_point_distance(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(N,): distance from each point (N, 2) to the nearest of `segments` (K, 2, 2); +inf
    when there are none."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(segments) == 0:
        return np.full(len(points), np.inf)
    return point_segment_distance(points[:, None, :], segments[None, :, 0], segments[None, :, 1]).min(axis=1)


def face_bounds(segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) lower and (K, 2) upper corners of each segment's (K, 2, 2) bounding box: for
    `faces_near` over segments that do not change (a map's faces), made once."""
    return segments.min(axis=1), segments.max(axis=1)


def faces_near(segments: np.ndarray, centre: np.ndarray, radius: float,
               bounds: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The segments (K, 2, 2) whose bounding box comes within `radius` of centre (per axis):
    every segment within `radius` of it, and a few more, in their order. A prefilter that
    keeps a big map's questions about the robot's surroundings to the faces there. `bounds`:
    `face_bounds(segments)`, if the caller keeps them."""
    lo, hi = face_bounds(segments) if bounds is None else bounds
    x, y = float(centre[0]), float(centre[1])
    keep = (lo[:, 0] <= x + radius) & (lo[:, 1] <= y + radius) & (hi[:, 0] >= x - radius) & (hi[:, 1] >= y - radius)
    return segments[keep]
