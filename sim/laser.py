"""Vectorised 2D ray casting: all beams of one scan against segments and circles.

Every beam starts at the same origin, so a segment is hit exactly by the beams whose
angles lie inside the arc it subtends. Only those (beam, segment) pairs are evaluated:
about ten per beam in a hospital instead of every segment for every beam.
"""
from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def _beam_spans(lo: np.ndarray, width: np.ndarray, angle_min: float, increment: float,
                beams: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First beam index and beam count of the arcs [lo, lo + width] (and the same arcs
    shifted by ±2π, for arcs that cross ±π and beams beyond ±π), with the index of the arc
    each came from."""
    lo2 = np.concatenate((lo, lo - TWO_PI, lo + TWO_PI))
    hi2 = lo2 + np.concatenate((width, width, width))
    first = np.maximum(np.ceil((lo2 - angle_min) / increment), 0).astype(np.int64)
    last = np.minimum(np.floor((hi2 - angle_min) / increment), beams - 1).astype(np.int64)
    count = np.maximum(last - first + 1, 0)
    source = np.tile(np.arange(len(lo)), 3)
    keep = count > 0
    return first[keep], count[keep], source[keep]


def _pairs(first: np.ndarray, count: np.ndarray, source: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Expand spans into (beam index, source index) pairs."""
    total = int(count.sum())
    offsets = np.repeat(np.cumsum(count) - count, count)
    beam = np.repeat(first, count) + (np.arange(total) - offsets)
    return beam, np.repeat(source, count)


def cast(origin: tuple[float, float], heading: float, angle_min: float, increment: float,
         beams: int, segments: np.ndarray, circles: np.ndarray | None = None) -> np.ndarray:
    """Distance along each beam to the first segment or circle it hits (+inf: none).

    segments: (S, 2, 2) world coordinates; circles: (C, 3) rows of x, y, radius.
    Beam k points at heading + angle_min + k * increment.
    """
    ranges = np.full(beams, np.inf)
    ox, oy = origin
    if len(segments):
        rel = segments - np.array((ox, oy))                     # (S, 2, 2)
        ang = np.arctan2(rel[:, :, 1], rel[:, :, 0]) - heading  # endpoint bearings
        ang = (ang + math.pi) % TWO_PI - math.pi
        sweep = (ang[:, 1] - ang[:, 0] + math.pi) % TWO_PI - math.pi
        lo = np.where(sweep >= 0, ang[:, 0], ang[:, 1])
        first, count, source = _beam_spans(lo, np.abs(sweep), angle_min, increment, beams)
        if len(first):
            beam, seg = _pairs(first, count, source)
            # t = (w × e) / (d × e): w from origin to the segment start, e along the segment
            w = rel[:, 0, :]
            e = rel[:, 1, :] - rel[:, 0, :]
            w_cross_e = w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]
            theta = heading + angle_min + increment * beam
            denom = np.cos(theta) * e[seg, 1] - np.sin(theta) * e[seg, 0]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = w_cross_e[seg] / denom
            t = np.where(t > 0, t, np.inf)
            np.minimum.at(ranges, beam, t)
    if circles is not None and len(circles):
        rel = circles[:, :2] - np.array((ox, oy))
        dist = np.hypot(rel[:, 0], rel[:, 1])
        outside = dist > circles[:, 2]
        rel, dist, radius = rel[outside], dist[outside], circles[outside, 2]
        if len(dist):
            half = np.arcsin(radius / dist)
            centre = (np.arctan2(rel[:, 1], rel[:, 0]) - heading + math.pi) % TWO_PI - math.pi
            first, count, source = _beam_spans(centre - half, 2 * half, angle_min, increment, beams)
            if len(first):
                beam, idx = _pairs(first, count, source)
                theta = heading + angle_min + increment * beam
                along = np.cos(theta) * rel[idx, 0] + np.sin(theta) * rel[idx, 1]
                perp2 = dist[idx] ** 2 - along ** 2
                t = along - np.sqrt(np.maximum(radius[idx] ** 2 - perp2, 0.0))
                np.minimum.at(ranges, beam, t)
    return ranges
