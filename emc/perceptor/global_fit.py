"""Where on the map the robot is, heading unknown (emc/perceptor/localize.py): an exhaustive
search over positions and headings scored on the distance field, its best local minima
refined and compared, and the answer unique only when no clearly different pose scores
nearly as well."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from emc.config import LocalizeConfig
from emc.geometry import Pose, wrap_angle
from emc.perceptor.distance_field import DistanceField, _in_mask, _regions, _segment_distance
from emc.perceptor.refine import refine, refine_many
from emc.segments import faces_near, point_segment_distance


@dataclass(frozen=True)
class FitResult:
    """What `global_fit` found. Scores and inliers are over `score_points` of the points;
    a point the map says cannot be seen from the pose (see `see_through`) costs the full
    `truncate` and is no inlier."""
    pose: Pose                 # the best robot pose on the map
    score: float               # mean truncated distance of the points (m; lower is better)
    inliers: float             # share of points within inlier_distance of the map
    unique: bool               # no other clearly different pose scores nearly as well
    runner_up: Pose | None     # the best clearly different pose, if any
    runner_up_score: float     # its score (inf: none)


def _spread(points: np.ndarray, n: int) -> np.ndarray:
    """At most n of the points, evenly spread over their bearings from the robot."""
    if len(points) <= n:
        return points
    order = np.argsort(np.arctan2(points[:, 1], points[:, 0]), kind="stable")
    pick = np.round(np.linspace(0, len(points) - 1, n)).astype(int)
    return points[order[pick]]


def _in_polygon(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule for points (arrays of one shape) in a polygon (k, 2)."""
    inside = np.zeros(np.shape(px), dtype=bool)
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0)):
        straddles = (y1 > py) != (y2 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_hit = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
        inside ^= straddles & (px < x_hit)
    return inside


def _near_polygon(px: np.ndarray, py: np.ndarray, poly: np.ndarray, tolerance: float) -> np.ndarray:
    """Inside the polygon or within `tolerance` of its outline."""
    near = _in_polygon(px, py, poly)
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        near |= _segment_distance(px, py, a, b) <= tolerance
    return near


def _allowed(xy: np.ndarray, field: DistanceField, area: np.ndarray | None, config: LocalizeConfig) -> np.ndarray:
    """Which positions (N, 2) the robot may be at: within two coarse cells of the area, or
    (no area) inside the map."""
    if area is not None:
        poly = np.asarray(area, dtype=float).reshape(-1, 2)
        return _near_polygon(xy[:, 0], xy[:, 1], poly, 2.0 * config.coarse_resolution)
    return _in_mask(field, _regions(field, config.open_clearance)[1], xy)


def _different(pose: np.ndarray, others: np.ndarray, distance: float, angle: float) -> np.ndarray:
    """Which of others (K, 3) are clearly different from pose (3,): farther apart than
    `distance` or turned apart by more than `angle`."""
    if len(others) == 0:
        return np.zeros(0, dtype=bool)
    far = np.hypot(others[:, 0] - pose[0], others[:, 1] - pose[1]) > distance
    turned = np.abs(wrap_angle(others[:, 2] - pose[2])) > angle
    return far | turned


def _coarse_candidates(points: np.ndarray, field: DistanceField, area: np.ndarray | None,
                       config: LocalizeConfig, headings: tuple[float, float] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The exhaustive search: poses (K, 3) that are local minima of the mean truncated
    distance over a grid of positions and headings, well separated, best first; and their
    scores (K,). headings: (centre, half width) to search only those, else all round."""
    res = field.resolution
    step = max(1, int(round(config.coarse_resolution / res)))
    cell = step * res
    trunc = config.truncate
    coarse = np.minimum(field.distance[::step, ::step].astype(np.float32), np.float32(trunc))
    hc, wc = coarse.shape
    rows, cols = np.arange(hc), np.arange(wc)
    xs = field.origin[0] + cols * cell
    ys = field.origin[1] + rows * cell

    # where the robot may be: in the area (or inside the map), clear of the walls
    if area is not None:
        poly = np.asarray(area, dtype=float).reshape(-1, 2)
        lo, hi = poly.min(axis=0) - cell, poly.max(axis=0) + cell
    else:
        inside = _regions(field, config.open_clearance)[1]
        if not inside.any():
            return np.zeros((0, 3)), np.zeros(0)
        ir, ic = np.nonzero(inside)
        lo = np.array([field.origin[0] + ic.min() * res, field.origin[1] + ir.min() * res])
        hi = np.array([field.origin[0] + ic.max() * res, field.origin[1] + ir.max() * res])
    c0, c1 = np.searchsorted(xs, lo[0]), np.searchsorted(xs, hi[0], side="right")
    r0, r1 = np.searchsorted(ys, lo[1]), np.searchsorted(ys, hi[1], side="right")
    if c0 >= c1 or r0 >= r1:
        return np.zeros((0, 3)), np.zeros(0)
    mask = coarse[r0:r1, c0:c1] >= config.min_clearance
    if area is not None:
        gx, gy = np.meshgrid(xs[c0:c1], ys[r0:r1])
        mask &= _near_polygon(gx, gy, poly, 0.75 * cell)
    else:
        mask &= inside[::step, ::step][r0:r1, c0:c1]
    if not mask.any():
        return np.zeros((0, 3)), np.zeros(0)
    hr, wr_ = r1 - r0, c1 - c0

    # pad the coarse field with `trunc` so every shifted window stays inside it
    reach = float(np.max(np.hypot(points[:, 0], points[:, 1]))) if len(points) else 0.0
    pad = int(math.ceil(reach / cell)) + 2
    padded = np.full((hc + 2 * pad, wc + 2 * pad), np.float32(trunc), dtype=np.float32)
    padded[pad:pad + hc, pad:pad + wc] = coarse

    if headings is None:
        n_theta = max(1, int(round(2 * math.pi / config.coarse_angle_step)))
        thetas = -math.pi + 2 * math.pi * np.arange(n_theta) / n_theta
    else:
        half = int(math.ceil(headings[1] / config.coarse_angle_step))
        thetas = headings[0] + config.coarse_angle_step * np.arange(-half, half + 1)
        n_theta = len(thetas)
    scores = np.empty((n_theta, hr, wr_), dtype=np.float32)
    cos_t, sin_t = np.cos(thetas), np.sin(thetas)
    offx = np.rint((cos_t[:, None] * points[:, 0] - sin_t[:, None] * points[:, 1]) / cell).astype(np.intp)
    offy = np.rint((sin_t[:, None] * points[:, 0] + cos_t[:, None] * points[:, 1]) / cell).astype(np.intp)
    base_r, base_c = pad + r0, pad + c0
    small = hr * wr_ <= 2048
    if small:  # few positions: one gather over all headings and points
        flat = padded.ravel()
        stride = padded.shape[1]
        win = (base_r + np.arange(hr))[:, None] * stride + (base_c + np.arange(wr_))[None, :]
        for t in range(n_theta):
            idx = (offy[t] * stride + offx[t])[:, None] + win.ravel()[None, :]
            scores[t] = flat[idx].sum(axis=0).reshape(hr, wr_)
    else:      # many positions: add one shifted window of the field per point (streams memory)
        acc = np.empty((hr, wr_), dtype=np.float32)
        for t in range(n_theta):
            acc.fill(0.0)
            for dy, dx in zip(offy[t], offx[t]):
                acc += padded[base_r + dy:base_r + dy + hr, base_c + dx:base_c + dx + wr_]
            scores[t] = acc
    scores /= np.float32(len(points))
    scores[:, ~mask] = np.inf

    # local minima over (heading, y, x), heading wrapping round
    low = ndimage.minimum_filter(scores, size=3, mode=("wrap" if headings is None else "nearest", "nearest",
                                                       "nearest"))
    ti, ri, ci = np.nonzero((scores <= low) & np.isfinite(scores))
    values = scores[ti, ri, ci]
    order = np.argsort(values, kind="stable")
    poses = np.column_stack((xs[c0 + ci], ys[r0 + ri], thetas[ti]))[order]
    values = values[order]
    kept: list[int] = []
    for k in range(len(poses)):
        if np.all(_different(poses[k], poses[kept], config.coarse_separation_distance,
                             config.coarse_separation_angle)):
            kept.append(k)
            if len(kept) >= config.candidates:
                break
    return poses[kept], values[kept].astype(float)


def _first_hits(origin: np.ndarray, directions: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Range (N,) along unit directions (N, 2) from origin to the first segment (inf: none)."""
    a = segments[:, 0] - origin                     # (S, 2)
    e = segments[:, 1] - segments[:, 0]
    dx, dy = directions[:, 0:1], directions[:, 1:2]  # (N, 1)
    denom = dx * e[:, 1] - dy * e[:, 0]              # (N, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[:, 0] * e[:, 1] - a[:, 1] * e[:, 0]) / denom
        u = (a[:, 0] * dy - a[:, 1] * dx) / denom
    hit = (t > 0.0) & (u >= 0.0) & (u <= 1.0)
    return np.where(hit, t, np.inf).min(axis=1)


def _candidate_score(points: np.ndarray, field: DistanceField, pose: Pose,
                     config: LocalizeConfig, doors: np.ndarray | None = None) -> tuple[float, float]:
    """Mean truncated distance and inlier share of robot-frame points at a pose. A point
    the map says cannot be seen from there (its beam crosses a wall more than
    `see_through` before reaching it) costs the full `truncate` and is no inlier: without
    this, an L of two walls seen in a corner fits every corner of a room alike. A point on
    one of the map's doorways (`doors`, (D, 2, 2)) is explained too: any doorway may be shut,
    and a hallway lined with shut doors would otherwise leave so much unexplained at the true
    pose that its mirror image scores as well."""
    q = pose.transform_points(points)
    d = field.lookup(q)
    if doors is not None and len(doors):
        d = np.minimum(d, point_segment_distance(q[:, None, :], doors[None, :, 0], doors[None, :, 1]).min(axis=1))
    cost = np.minimum(d, config.truncate)
    inlier = d < config.inlier_distance
    if field.segments is not None and len(field.segments):
        r = np.hypot(points[:, 0], points[:, 1])
        ok = r > 1e-6
        dirs = (q[ok] - (pose.x, pose.y)) / r[ok, None]
        through = np.zeros(len(points), dtype=bool)
        # only a segment nearer than the farthest point can stop a beam short of its point
        # (the first hit of a farther one is farther than any point): on a big map, a few
        # of its faces
        segments = faces_near(field.segments, (pose.x, pose.y), float(r[ok].max())) if ok.any() else field.segments[:0]
        if len(segments):
            through[ok] = r[ok] > _first_hits(np.array((pose.x, pose.y)), dirs, segments) + config.see_through
        cost[through] = config.truncate
        inlier &= ~through
    return float(cost.mean()), float(inlier.mean())


def pose_score(points: np.ndarray, field: DistanceField, pose: Pose, config: LocalizeConfig) -> float:
    """The mean truncated distance of `score_points` of the (finite) points at a pose, as `_fit`
    scores its answer (no doorways): lower is better."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:
        return math.inf
    return _candidate_score(_spread(pts, config.score_points), field, pose, config)[0]


def _fit(points: np.ndarray, field: DistanceField, area: np.ndarray | None, config: LocalizeConfig,
         headings: tuple[float, float] | None = None, doors: np.ndarray | None = None) -> FitResult:
    """global_fit, optionally over a window of headings only (see `_coarse_candidates`)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    none = FitResult(Pose(), math.inf, 0.0, False, None, math.inf)
    if len(pts) < 3:
        return none
    coarse_pts = _spread(pts, config.fit_points)
    score_pts = _spread(pts, config.score_points)
    poses, _ = _coarse_candidates(coarse_pts, field, area, config, headings)
    if len(poses) == 0:
        return none

    refined = []
    for pose, _, _ in refine_many(score_pts, field, [Pose(float(x), float(y), float(a)) for x, y, a in poses], config):
        if not _allowed(np.array([[pose.x, pose.y]]), field, area, config)[0]:
            continue  # refined out of the area (or out of the map): not an answer
        score, inl = _candidate_score(score_pts, field, pose, config, doors)
        refined.append((score, -inl, pose))
    if not refined:
        return none
    refined.sort(key=lambda r: (r[0], r[1]))

    # the best, and the best of those that converged somewhere clearly different
    best_score, best_neg_inl, best = refined[0]
    best_vec = np.array(best.as_tuple())
    runner = None
    for score, neg_inl, pose in refined[1:]:
        if _different(best_vec, np.array([pose.as_tuple()]), config.separation_distance,
                      config.separation_angle)[0]:
            runner = (score, -neg_inl, pose)
            break

    final, _, _ = refine(pts if len(pts) <= 20 * config.score_points else _spread(pts, 20 * config.score_points),
                         field, best, config)
    score, inl = _candidate_score(score_pts, field, final, config, doors)
    if score > best_score:  # polishing with every point never makes the answer worse
        final, score, inl = best, best_score, -best_neg_inl
    # what the best leaves unexplained (clutter, people, shut doors) may hide the evidence
    # against another pose: the margins grow with it
    unique = inl >= config.min_inliers and (
        runner is None
        or runner[0] - score > config.unique_margin + config.unique_ratio * score
        or inl - runner[1] > config.unique_inlier_margin + config.unique_ratio * (1.0 - inl))
    return FitResult(pose=final, score=score, inliers=inl, unique=bool(unique),
                     runner_up=None if runner is None else runner[2],
                     runner_up_score=math.inf if runner is None else runner[0])


def global_fit(points: np.ndarray, field: DistanceField, area: np.ndarray | None,
               config: LocalizeConfig, doors: np.ndarray | None = None) -> FitResult:
    """Where on the map the robot is, from laser points alone (heading unknown).

    points: (N, 2) in the current robot frame (one scan, or several accumulated while
    turning: those carry the odometry's drift, so polish the answer with `refine` on the
    latest scan); area: polygon (k, 2) the robot is known to be in (the start area), or
    None for anywhere inside the map (the open space its walls enclose); doors: (D, 2, 2) the
    map's doorways, whose points count as explained when the candidates are compared (a door
    may be shut), or None.

    Coarse to fine: `fit_points` points spread over the bearings are scored at every
    position `coarse_resolution` apart (clear of the walls by `min_clearance`) and every
    heading `coarse_angle_step` apart; the best `candidates` local minima (at least
    `coarse_separation_*` apart) are refined with `score_points` points and compared by
    their mean truncated distance, a point seen through a wall costing the full
    `truncate`; the best is polished with all the points.

    `unique` is True when the best has at least `min_inliers` inliers and the best clearly
    different candidate (> separation_distance or > separation_angle away) scores worse by
    more than unique_margin + unique_ratio * score, or has fewer inliers by more than
    unique_inlier_margin + unique_ratio * (1 - inliers): what the best leaves unexplained
    (boxes, people, shut doors) may hide the evidence against another pose. A symmetric
    room, or a corridor seen only as two parallel walls, is reported as not unique rather
    than guessed.
    """
    return _fit(points, field, area, config, doors=None if doors is None else np.asarray(doors, float).reshape(-1, 2, 2))
