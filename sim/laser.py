"""Vectorised 2D ray casting: all beams of one scan against segments and circles.

Every beam starts at the same origin, so a segment is hit exactly by the beams whose
angles lie inside the arc it subtends. Only those (beam, segment) pairs are evaluated:
about ten per beam in a hospital instead of every segment for every beam.
"""
from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi
# an arc as it is and a full turn either way, as a column to broadcast over the arcs
# (adding -2π is exactly subtracting 2π)
ARC_SHIFTS = np.array([[0.0], [-TWO_PI], [TWO_PI]])


def _beam_spans(lo: np.ndarray, width: np.ndarray, angle_min: float, increment: float,
                beams: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First beam index and beam count of the arcs [lo, lo + width] (and the same arcs
    shifted by ±2π, for arcs that cross ±π and beams beyond ±π), with the index of the arc
    each came from."""
    lo_shifted = lo + ARC_SHIFTS                                     # (3, n): one row per shift
    first = np.ceil((lo_shifted - angle_min) / increment)
    last = np.floor((lo_shifted + width - angle_min) / increment)
    np.maximum(first, 0.0, out=first)
    np.minimum(last, float(beams - 1), out=last)
    first = first.astype(np.int64).ravel()
    count = last.astype(np.int64).ravel() - first + 1
    keep = (count > 0).nonzero()[0]
    return first[keep], count[keep], keep % len(lo)


def _pairs(first: np.ndarray, count: np.ndarray, source: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Expand spans into (beam index, source index) pairs."""
    ends = count.cumsum()
    beam = np.arange(int(ends[-1])) + (first - (ends - count)).repeat(count)
    return beam, source.repeat(count)


def beam_directions(heading: float | np.ndarray, angle_min: float, increment: float,
                    beams: int) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine of each beam's world angle heading + angle_min + k * increment (heading
    one angle, or one per beam)."""
    theta = heading + angle_min + increment * np.arange(beams)
    return np.cos(theta), np.sin(theta)


def cast(origin: tuple[float, float], heading: float, angle_min: float, increment: float,
         beams: int, segments: np.ndarray, circles: np.ndarray | None = None,
         directions: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Distance along each beam to the first segment or circle it hits (+inf: none).

    segments: (S, 2, 2) world coordinates; circles: (C, 3) rows of x, y, radius.
    Beam k points at heading + angle_min + k * increment; `directions`, when given, are
    `beam_directions` of those (a caller that needs them too computes them once).
    """
    ranges = np.full(beams, np.inf)
    ox, oy = origin
    # each beam's direction once: a beam meets about ten segments in a hospital
    if directions is None:
        directions = beam_directions(heading, angle_min, increment, beams)
    cos_beam, sin_beam = directions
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
            wx, wy = rel[:, 0, 0], rel[:, 0, 1]
            ex, ey = rel[:, 1, 0] - wx, rel[:, 1, 1] - wy
            w_cross_e = wx * ey - wy * ex
            denom = cos_beam.take(beam) * ey.take(seg) - sin_beam.take(beam) * ex.take(seg)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = w_cross_e.take(seg) / denom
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
                along = cos_beam.take(beam) * rel[:, 0].take(idx) + sin_beam.take(beam) * rel[:, 1].take(idx)
                perp2 = dist.take(idx) ** 2 - along ** 2
                t = along - np.sqrt(np.maximum(radius.take(idx) ** 2 - perp2, 0.0))
                np.minimum.at(ranges, beam, t)
    return ranges


def cast_swept(origins: np.ndarray, headings: np.ndarray, angle_min: float, increment: float,
               segments: np.ndarray, circles: np.ndarray | None = None,
               directions: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """`cast` for a laser that moves during its sweep: beam k starts at origins[k] (B, 2) and
    points at headings[k] + angle_min + k * increment (headings unwrapped, B of them).

    The candidate (beam, segment) pairs come from the arcs the segments subtend seen from the
    beams' mean origin and heading, each widened by the most the sweep can shift it (the turn,
    plus asin(reach / distance) for the origin's move): a superset of the true hits. Each pair
    is then intersected exactly from its own beam's origin, so only the pairs stay vectorised.
    `directions`, when given, are `beam_directions(headings, ...)`, as in `cast`.
    """
    beams = len(headings)
    ranges = np.full(beams, np.inf)
    if directions is None:   # each beam's direction once
        directions = beam_directions(headings, angle_min, increment, beams)
    cos_beam, sin_beam = directions
    centre = origins.mean(axis=0)
    heading = float(headings.mean())
    reach = float(np.hypot(*(origins - centre).T).max())
    turn = float(np.abs(headings - heading).max())
    origin_x, origin_y = origins[:, 0].copy(), origins[:, 1].copy()   # contiguous, for the per-pair gathers
    if len(segments):
        rel = segments - centre
        ang = (np.arctan2(rel[:, :, 1], rel[:, :, 0]) - heading + math.pi) % TWO_PI - math.pi
        sweep = (ang[:, 1] - ang[:, 0] + math.pi) % TWO_PI - math.pi
        lo = np.where(sweep >= 0, ang[:, 0], ang[:, 1])
        near = _point_segment_distance(rel[:, 0], rel[:, 1])
        margin = turn + _shift(reach, near)
        first, count, source = _beam_spans(lo - margin, np.minimum(np.abs(sweep) + 2 * margin, TWO_PI),
                                           angle_min, increment, beams)
        if len(first):
            beam, seg = _pairs(first, count, source)
            dx, dy = cos_beam.take(beam), sin_beam.take(beam)
            # w from the beam's origin to the segment start, e along the segment (once a segment)
            wx, wy = segments[:, 0, 0].take(seg) - origin_x.take(beam), segments[:, 0, 1].take(seg) - origin_y.take(beam)
            ex, ey = (segments[:, 1, 0] - segments[:, 0, 0]).take(seg), (segments[:, 1, 1] - segments[:, 0, 1]).take(seg)
            with np.errstate(divide="ignore", invalid="ignore"):
                denom = dx * ey - dy * ex
                t = (wx * ey - wy * ex) / denom
                u = (wx * dy - wy * dx) / denom
            hit = (t > 0) & (u >= 0.0) & (u <= 1.0)
            np.minimum.at(ranges, beam[hit], t[hit])
    if circles is not None and len(circles):
        rel = circles[:, :2] - centre
        dist = np.hypot(rel[:, 0], rel[:, 1])
        radius = circles[:, 2]
        half = np.arcsin(np.minimum(radius / np.maximum(dist, 1e-12), 1.0))
        margin = turn + _shift(reach, dist - radius)
        centre_angle = (np.arctan2(rel[:, 1], rel[:, 0]) - heading + math.pi) % TWO_PI - math.pi
        first, count, source = _beam_spans(centre_angle - half - margin, np.minimum(2 * (half + margin), TWO_PI),
                                           angle_min, increment, beams)
        if len(first):
            beam, idx = _pairs(first, count, source)
            cx, cy = circles[:, 0].take(idx) - origin_x.take(beam), circles[:, 1].take(idx) - origin_y.take(beam)
            along = cos_beam.take(beam) * cx + sin_beam.take(beam) * cy
            d2 = cx * cx + cy * cy
            radius2 = radius.take(idx) ** 2
            gap = radius2 - (d2 - along ** 2)
            hit = (gap >= 0) & (along > 0) & (d2 > radius2)   # from outside, in front
            np.minimum.at(ranges, beam[hit], along[hit] - np.sqrt(gap[hit]))
    return ranges


def _shift(reach: float, distance: np.ndarray) -> np.ndarray:
    """The most a bearing to a point at least `distance` away can change when the origin
    moves by up to `reach`: asin(reach / distance), or a half turn when it may come that close."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(distance > reach, reach / np.maximum(distance, 1e-300), 1.0)
    return np.where(ratio < 1.0, np.arcsin(np.minimum(ratio, 1.0)) + 1e-9, math.pi)


def _point_segment_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from the origin to each segment a-b ((S, 2) each)."""
    ab = b - a
    t = np.clip(-(a * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-300), 0.0, 1.0)
    p = a + t[:, None] * ab
    return np.hypot(p[:, 0], p[:, 1])
