"""Robust Gauss-Newton of laser points on the distance field (emc/perceptor/localize.py):
`refine` moves a pose until the points lie on the map, with points far off it (clutter,
people, shut doors) unweighted and points on the far face of a thick wall matched to its
near face (`_residuals`)."""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from emc.config import LocalizeConfig
from emc.geometry import Pose, wrap_angle
from emc.perceptor.distance_field import OUTSIDE, DistanceField, _in_mask, _in_mask_grid, _regions


def _residuals(q: np.ndarray, dirs: np.ndarray, field: DistanceField, material: np.ndarray,
               config: LocalizeConfig) -> tuple[np.ndarray, np.ndarray]:
    """Residual (N,) and its gradient d r / d q (N, 2) of map points q seen along unit beam
    directions dirs.

    Mostly the distance to the nearest wall and its gradient. But a laser point lies on a
    face the beam reached through open space: a point inside a thick wall or a cabinet, or
    one whose beam ran through one just before it (`back_face` back along the beam), is
    matched to the face where its beam entered the material instead, with the signed
    distance to that face (negative: behind it). Without this, a scan shifted by a wall's
    thickness fits the far faces of the walls as well as the near ones."""
    if not material.any():
        return field._sample(q)
    # the points and the points back_face back along their beams on the grid at once: one
    # material lookup for both (the calls cost more than the points)
    n = len(q)
    uv = field._grid(np.concatenate((q, q - config.back_face * dirs)))
    d, g = field._sample_grid(uv[:n])
    in_material = _in_mask_grid(field, material, uv)
    inside, behind = in_material[:n], in_material[n:]
    # Inside the material with the nearest face behind (the beam's way back), that face is
    # the entry face and the distance to it is the residual as it is. Suspect: inside with
    # the nearest face ahead, or in the open with material just behind along the beam.
    ahead = inside & (np.einsum("ij,ij->i", dirs, g) < 0.0)
    back = ahead | (~inside & behind)
    if not back.any():
        return d, g
    idx = np.nonzero(back)[0]
    qb, db = q[idx], dirs[idx]
    # march back along each beam (all steps at once) to where it entered the material
    h = 2.0 * field.resolution
    steps = h * np.arange(int(math.ceil(config.reject_distance / h)) + 1)
    ts = np.where(inside[idx], 0.0, config.back_face)[:, None] + steps[None, :]     # (M, S)
    probe = qb[:, None, :] - ts[:, :, None] * db[:, None, :]
    within = _in_mask(field, material, probe.reshape(-1, 2)).reshape(ts.shape)
    active = within.all(axis=1)                    # still inside after the whole march
    t = ts[np.arange(len(idx)), np.argmax(~within, axis=1)] + field.resolution  # just out, in the open
    entry = qb - t[:, None] * db
    de, ge = field._sample(entry)
    norm = np.hypot(ge[:, 0], ge[:, 1])
    n = np.where(norm[:, None] > 0.5, ge / np.maximum(norm, 1e-9)[:, None], -db)
    r = de + t * np.einsum("ij,ij->i", db, n)       # signed distance of q from the entry face
    r = np.where(active, OUTSIDE, r)               # deeper than we look: not on the map
    d = d.copy()
    g = g.copy()
    d[idx], g[idx] = r, n
    return d, g


def refine(points: np.ndarray, field: DistanceField, initial: Pose, config: LocalizeConfig,
           iterations: int | None = None) -> tuple[Pose, float, float]:
    """Robust Gauss-Newton on the distance field from `initial`: minimise sum w_i r_i^2,
    r_i the distance of point i from the map (see `_residuals` for points behind a face).

    points: (N, 2) in the robot frame. A point farther than `reject_distance` from the map
    at the current estimate gets no weight (it is a box, a person or a shut door), a point
    farther than `huber` the Huber weight huber/|r|. The second half of the iterations (or
    all after the first rough convergence) reject beyond `reject_tight` instead. A little
    Levenberg-Marquardt damping keeps directions the points do not constrain (along a
    corridor seen as two parallel walls) where they are.
    Returns (pose, share of points within inlier_distance, rms distance of those).
    """
    return refine_many(points, field, [initial], config, iterations)[0]


def refine_many(points: np.ndarray, field: DistanceField, initials: Sequence[Pose], config: LocalizeConfig,
                iterations: int | None = None) -> list[tuple[Pose, float, float]]:
    """`refine` from each of several initial poses, all stepped together: one residual
    lookup a step for every pose still moving (the lookups cost more in calls than in
    points), each pose's own arithmetic as `refine` alone would do it."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    rng = np.hypot(pts[:, 0], pts[:, 1])
    pts, rng = pts[rng > 1e-6], rng[rng > 1e-6]
    if len(pts) == 0:
        return [(initial, 0.0, math.inf) for initial in initials]
    beams = np.concatenate((pts, pts / rng[:, None]), axis=1)    # x, y and the unit beam direction
    material = _regions(field, config.open_clearance)[0]
    n_iter = config.refine_iterations if iterations is None else int(iterations)
    k = config.huber
    n = len(pts)
    x = [p.x for p in initials]
    y = [p.y for p in initials]
    a = [p.a for p in initials]
    # two stages: points up to reject_distance pull the estimate in (odometry jumps, coarse
    # candidates), then only those within reject_tight finish it, so points near but not on
    # the map (a shut door between its jambs, a box by a wall) do not bias the answer
    reject = [config.reject_distance] * len(initials)
    tight_from = [n_iter // 2] * len(initials)
    moving = list(range(len(initials)))
    for it in range(n_iter):
        if not moving:
            break
        for j in moving:
            if it >= tight_from[j]:
                reject[j] = config.reject_tight
        xs, ys = np.array([x[j] for j in moving]), np.array([y[j] for j in moving])
        q, dirs = _placed(beams, xs, ys, [a[j] for j in moving])
        r, g = _residuals(q.reshape(-1, 2), dirs.reshape(-1, 2), field, material, config)
        r, g = r.reshape(len(moving), n), g.reshape(len(moving), n, 2)
        size = np.abs(r)
        w = np.where(size < np.array([reject[j] for j in moving])[:, None], k / np.maximum(size, k), 0.0)
        total = w.sum(axis=1)
        jac = np.empty((len(moving), n, 3))
        jac[:, :, :2] = g
        jac[:, :, 2] = g[:, :, 1] * (q[:, :, 0] - xs[:, None]) - g[:, :, 0] * (q[:, :, 1] - ys[:, None])
        jw = jac * w[:, :, None]
        hess = np.matmul(jw.transpose(0, 2, 1), jac)
        grad = np.matmul(jw.transpose(0, 2, 1), r[:, :, None])[:, :, 0]
        diagonal = hess.reshape(len(moving), 9)[:, ::4]     # a view: no fancy indexing to read and write it
        diagonal += 1e-3 * diagonal + 1e-4 * total[:, None]
        still = []
        for row, j in enumerate(moving):
            if total[row] < 3.0:
                continue
            try:
                step = -np.linalg.solve(hess[row], grad[row])
            except np.linalg.LinAlgError:
                continue
            dxy = math.hypot(step[0], step[1])
            if dxy > 0.1:              # never trust a linearisation more than 10 cm or ~6 deg out
                step[:2] *= 0.1 / dxy
            step[2] = max(-0.1, min(0.1, step[2]))
            x[j], y[j], a[j] = x[j] + step[0], y[j] + step[1], a[j] + step[2]
            dxy, da = math.hypot(step[0], step[1]), abs(step[2])
            if reject[j] == config.reject_tight:
                if dxy < 1e-5 and da < 1e-5:
                    continue
            elif dxy < 1e-3 and da < 1e-3:
                tight_from[j] = it + 1    # roughly there: finish with the tight threshold
            still.append(j)
        moving = still
    q, dirs = _placed(beams, np.array(x), np.array(y), a)
    sizes = np.abs(_residuals(q.reshape(-1, 2), dirs.reshape(-1, 2), field, material, config)[0]).reshape(len(x), n)
    out = []
    for j, size in enumerate(sizes):
        inlier = size < config.inlier_distance
        # the means as np.mean takes them (its sum over the count), without its Python wrapper
        kept = size[inlier]
        share = float(np.count_nonzero(inlier) / len(size))
        rms = math.sqrt(float(np.add.reduce(kept ** 2) / len(kept))) if len(kept) else math.inf
        out.append((Pose(float(x[j]), float(y[j]), float(wrap_angle(a[j]))), share, rms))
    return out


def _placed(beams: np.ndarray, x: np.ndarray, y: np.ndarray, a: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """The robot-frame points and their unit beam directions, beams (N, 4) of x, y, ux, uy,
    at each of K poses (x, y (K,) and the headings a): (K, N, 2) map points and (K, N, 2) map
    directions (each pose's cosine and sine taken once, as math does them; every product
    of the four columns with each in one operation)."""
    c = np.array([math.cos(v) for v in a])[:, None, None]
    s = np.array([math.sin(v) for v in a])[:, None, None]
    cb, sb = c * beams, s * beams                                  # (K, N, 4)
    q = np.empty((len(a), len(beams), 2))
    q[:, :, 0] = x[:, None] + cb[:, :, 0] - sb[:, :, 1]
    q[:, :, 1] = y[:, None] + sb[:, :, 0] + cb[:, :, 1]
    dirs = np.empty((len(a), len(beams), 2))
    dirs[:, :, 0] = cb[:, :, 2] - sb[:, :, 3]
    dirs[:, :, 1] = sb[:, :, 2] + cb[:, :, 3]
    return q, dirs
