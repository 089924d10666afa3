"""Scan: one laser scan -> the walls it shows, in the robot frame.

Group 2's scan function grew a wall point by point until the fit error passed a
threshold. This is the same idea done as split-and-merge, which finds the same corners
without depending on where it starts:

1. polar -> Cartesian with the beam geometry of *this* scan (the simulator and PICO
   differ); invalid beams (NaN, ±inf, 0, outside [range_min, range_max]) are dropped;
2. the points are cut into runs at range gaps: two consecutive points farther apart than
   ``gap_distance + gap_ratio * range * angle_increment`` (the spacing a wall at a steep
   incidence would give) are not on one wall — a door or an occlusion lies between them;
3. each run is split recursively at the point farthest from the chord between its first
   and last point while that distance exceeds ``max_error``, or while the RMS distance
   to the segment's total-least-squares line exceeds ``mean_error`` (a curve);
4. adjacent segments of one run are merged again when a line through both still meets
   both bounds (splitting at the farthest point over-splits a little);
5. segments with fewer than ``min_points`` points are dropped; the rest are refit by total
   least squares and end at the projections of their first and last point onto that line;
   walls shorter than ``min_length`` are dropped.

Every segment's fit comes from running sums of x, y, x², xy, y² (O(1) per segment); only
the chord distances of a segment's points are computed per point, in numpy.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from emc.config import ScanConfig, load_config
from emc.io import LaserData
from emc.perceptor.types import Wall


@lru_cache(maxsize=1)
def _default_config() -> ScanConfig:
    return load_config().scan


def _valid(scan: LaserData) -> tuple[np.ndarray, np.ndarray]:
    """Indices and ranges (float64) of the usable beams."""
    ranges = np.asarray(scan.ranges, dtype=float)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(ranges) & (ranges > 0.0) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
    idx = np.flatnonzero(ok)
    return idx, ranges[idx]


def scan_to_points(scan: LaserData) -> np.ndarray:
    """The usable beams of `scan` as (N, 2) points in the robot frame, in beam order."""
    idx, r = _valid(scan)
    a = scan.angle_min + scan.angle_increment * idx
    return np.column_stack((r * np.cos(a), r * np.sin(a)))


class _Moments:
    """Running sums over the points so that any index range [i, j] fits a line in O(1)."""

    def __init__(self, x: np.ndarray, y: np.ndarray):
        zero = np.zeros(1)
        self.sx = np.concatenate((zero, np.cumsum(x))).tolist()
        self.sy = np.concatenate((zero, np.cumsum(y))).tolist()
        self.sxx = np.concatenate((zero, np.cumsum(x * x))).tolist()
        self.sxy = np.concatenate((zero, np.cumsum(x * y))).tolist()
        self.syy = np.concatenate((zero, np.cumsum(y * y))).tolist()

    def fit(self, i: int, j: int) -> tuple[float, float, float, float, float]:
        """Total-least-squares line of points i..j: centroid (mx, my), unit direction
        (dx, dy), and the mean squared distance of the points to it."""
        n = j - i + 1
        mx = (self.sx[j + 1] - self.sx[i]) / n
        my = (self.sy[j + 1] - self.sy[i]) / n
        cxx = (self.sxx[j + 1] - self.sxx[i]) / n - mx * mx
        cxy = (self.sxy[j + 1] - self.sxy[i]) / n - mx * my
        cyy = (self.syy[j + 1] - self.syy[i]) / n - my * my
        theta = 0.5 * math.atan2(2.0 * cxy, cxx - cyy)
        half = 0.5 * (cxx - cyy)
        msq = max(0.5 * (cxx + cyy) - math.sqrt(half * half + cxy * cxy), 0.0)
        return mx, my, math.cos(theta), math.sin(theta), msq


def _split(x: np.ndarray, y: np.ndarray, mom: _Moments, i0: int, i1: int, max_error: float,
           mean_sq: float) -> list[list[int]]:
    """Recursive split of points i0..i1 (inclusive) into segments [i, j]; neighbours share
    the point they were split at."""
    out: list[list[int]] = []
    stack = [(i0, i1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            out.append([i, j])
            continue
        x0, y0 = x[i], y[i]
        ex, ey = x[j] - x0, y[j] - y0
        norm = math.hypot(ex, ey)
        inner_x, inner_y = x[i + 1:j], y[i + 1:j]
        if norm > 1e-9:
            dist = np.abs((inner_x - x0) * ey - (inner_y - y0) * ex)
            k = int(dist.argmax())
            dmax = float(dist[k]) / norm
        else:  # the chord has no direction: split at the point farthest from its ends
            dist = np.hypot(inner_x - x0, inner_y - y0)
            k = int(dist.argmax())
            dmax = float(dist[k])
        if dmax > max_error or mom.fit(i, j)[4] > mean_sq:
            k += i + 1
            stack.append((k, j))
            stack.append((i, k))
        else:
            out.append([i, j])
    return out


def _fits(x: np.ndarray, y: np.ndarray, mom: _Moments, i: int, j: int, max_error: float,
          mean_sq: float) -> bool:
    """Whether one line through points i..j meets both error bounds."""
    mx, my, dx, dy, msq = mom.fit(i, j)
    if msq > mean_sq:
        return False
    dist = np.abs((x[i:j + 1] - mx) * dy - (y[i:j + 1] - my) * dx)
    return float(dist.max()) <= max_error


def _merge(x: np.ndarray, y: np.ndarray, mom: _Moments, segs: list[list[int]], max_error: float,
           mean_sq: float) -> list[list[int]]:
    """Merge adjacent segments of one run while a single line still fits them."""
    changed = True
    while changed and len(segs) > 1:
        changed = False
        merged = [segs[0]]
        for seg in segs[1:]:
            last = merged[-1]
            if _fits(x, y, mom, last[0], seg[1], max_error, mean_sq):
                last[1] = seg[1]
                changed = True
            else:
                merged.append(seg)
        segs = merged
    return segs


def fit_walls(scan: LaserData, config: ScanConfig | None = None) -> list[Wall]:
    """The walls of one scan in the robot frame, in beam order (right to left).

    Each wall starts at its first point in beam order; `n_points` is the number of laser
    points fitted (a point where two walls meet counts for both).
    """
    cfg = _default_config() if config is None else config
    idx, r = _valid(scan)
    min_points = max(int(cfg.min_points), 2)
    if len(idx) < min_points:
        return []
    a = scan.angle_min + scan.angle_increment * idx
    x, y = r * np.cos(a), r * np.sin(a)

    # runs: cut where consecutive points are farther apart than a wall would put them.
    # Broken beams (NaN, -inf, 0) between two points widen the allowance by as many beam
    # steps; a few beams with no return (+inf, beyond range_max) between them are free
    # space seen through a gap: a cut (one or two may be broken beams reading +inf)
    step2 = np.diff(x) ** 2 + np.diff(y) ** 2
    beams_apart = np.diff(idx)
    limit = cfg.gap_distance + cfg.gap_ratio * abs(scan.angle_increment) * np.maximum(r[:-1], r[1:]) * beams_apart
    raw = np.asarray(scan.ranges, dtype=float)
    no_return = np.cumsum((raw == np.inf) | (raw > scan.range_max))
    open_between = (no_return[idx[1:]] - no_return[idx[:-1]]) >= cfg.free_beams
    cuts = np.flatnonzero((step2 > limit * limit) | open_between) + 1
    starts = np.concatenate(([0], cuts)).tolist()
    stops = np.concatenate((cuts, [len(x)])).tolist()

    mom = _Moments(x, y)
    mean_sq = cfg.mean_error ** 2
    segments: list[list[int]] = []
    for s0, s1 in zip(starts, stops):
        if s1 - s0 < min_points:
            continue
        segs = _split(x, y, mom, s0, s1 - 1, cfg.max_error, mean_sq)
        segments.extend(_merge(x, y, mom, segs, cfg.max_error, mean_sq))

    walls: list[Wall] = []
    min_len = cfg.min_length
    for i, j in segments:
        n = j - i + 1
        if n < min_points:
            continue
        mx, my, dx, dy, _ = mom.fit(i, j)
        t0 = (x[i] - mx) * dx + (y[i] - my) * dy
        t1 = (x[j] - mx) * dx + (y[j] - my) * dy
        if abs(t1 - t0) < min_len:
            continue
        walls.append(Wall(start=np.array((mx + t0 * dx, my + t0 * dy)),
                          end=np.array((mx + t1 * dx, my + t1 * dy)), n_points=n))
    return walls
