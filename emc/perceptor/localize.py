"""Localisation on the global map: where the robot is (fit), and where it stays (align).

The 2019 perceptor fitted the global map by pairing wall lines of the local map with wall
lines of the map, and aligned it every tick by averaging the offsets of lines "on top of"
each other. Both needed walls extracted first: the first fit failed until the robot had
turned far enough to see enough walls, and the alignment only held while the robot drove
slowly. Here both work on the raw laser points against a distance field of the map:

- `build_distance_field`: the distance from every grid node to the nearest wall or cabinet
  edge (rasterised, `cv2.distanceTransform`, exact within a band around the walls).
- `global_fit`: an exhaustive search over position and heading (every 5 cm and 2 degrees of
  the area where the robot may be) scoring the mean *truncated* distance of ~120 points, so
  boxes and people cost a constant instead of dragging the answer; the best local minima
  are refined and compared, a point the map says cannot be seen from a pose (its beam
  crosses a wall first) counting against that pose. The answer is `unique` only if no
  clearly different pose scores nearly as well: a symmetric room is reported as
  ambiguous, never guessed.
- `refine`: robust Gauss-Newton (Levenberg-Marquardt damped) on the distance field; points
  far from the map at the estimate (clutter, people, shut doors) get no weight, Huber
  weights the rest, and a point on the far face of a thick wall (which its beam could not
  reach) is matched to the near face.
- `align`: per tick, `refine` from the odometry prediction with a few iterations; a large
  correction is checked by searching every plausible one, and a result with too few
  inliers, an implausible correction or an ambiguous search keeps the prediction.

Everything is a pure function of numpy arrays and `Pose`; the perceptor owns the state.
The field caches, per DistanceField object, which of its nodes are wall material and
which are inside the map (`_regions`).
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np
from scipy import ndimage

from emc.config import LocalizeConfig
from emc.geometry import Pose, wrap_angle
from emc.segments import point_segment_distance

OUTSIDE = 1.0e3  # m: what a lookup outside the grid reads ("far from any wall")


# ---------------------------------------------------------------------------------------------
# The distance field
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class DistanceField:
    """Distance (m) from every grid node to the nearest map wall or cabinet edge.

    Node (row i, column j) is the map point (origin[0] + j * resolution, origin[1] + i *
    resolution): rows run along y, columns along x. Lookups interpolate bilinearly between
    the four nodes around a point; outside the grid they read `OUTSIDE` (gradient zero).
    """
    origin: tuple[float, float]
    resolution: float
    distance: np.ndarray  # (H, W) float32
    segments: np.ndarray | None = None  # (S, 2, 2) the segments it was built from: global_fit
                                        # ray casts them to spot points seen through a wall

    def _sample(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bilinear distance (N,) and its gradient (N, 2) at map points (N, 2)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        h, w = self.distance.shape
        u = (pts[:, 0] - self.origin[0]) / self.resolution
        v = (pts[:, 1] - self.origin[1]) / self.resolution
        with np.errstate(invalid="ignore"):
            inside = (u >= 0.0) & (u < w - 1) & (v >= 0.0) & (v < h - 1)
        # non-finite points read OUTSIDE below; any cell will do for them meanwhile
        # (np.where is several times cheaper than np.nan_to_num on these small arrays)
        j0 = np.clip(np.where(np.isfinite(u), u, 0.0), 0, w - 2).astype(np.intp)
        i0 = np.clip(np.where(np.isfinite(v), v, 0.0), 0, h - 2).astype(np.intp)
        fu = u - j0
        fv = v - i0
        flat = self.distance.ravel()
        k = i0 * w + j0
        d00, d01, d10, d11 = flat[k], flat[k + 1], flat[k + w], flat[k + w + 1]
        top = d00 + fu * (d01 - d00)      # along x at row i0
        bottom = d10 + fu * (d11 - d10)   # along x at row i0 + 1
        grad = np.empty((len(pts), 2))
        grad[:, 0] = ((1.0 - fv) * (d01 - d00) + fv * (d11 - d10)) / self.resolution
        grad[:, 1] = (bottom - top) / self.resolution
        dist = top + fv * (bottom - top)
        if not inside.all():
            dist[~inside] = OUTSIDE
            grad[~inside] = 0.0
        return dist, grad

    def lookup(self, points: np.ndarray) -> np.ndarray:
        """(N,) distance at map points (N, 2), bilinear; outside the grid: `OUTSIDE`."""
        return self._sample(points)[0]

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) d distance / d (x, y) of the bilinear interpolant (zero outside the grid)."""
        return self._sample(points)[1]


def _segment_distance(px: np.ndarray, py: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points (arrays of any shape) to the segment ab."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    length2 = ex * ex + ey * ey
    t = np.clip(((px - a[0]) * ex + (py - a[1]) * ey) / length2, 0.0, 1.0)
    return np.hypot(px - a[0] - t * ex, py - a[1] - t * ey)


def build_distance_field(segments: np.ndarray, resolution: float, margin: float) -> DistanceField:
    """The distance field of segments (S, 2, 2) over their bounds plus `margin`.

    The segments are rasterised (cv2.line with sub-pixel end points) onto a grid whose
    origin is a multiple of `resolution` (walls on round coordinates then fall on nodes),
    and `cv2.distanceTransform` (L2, precise) gives the distance to the nearest wall
    pixel. Rasterising rounds a wall to the nearest node, up to half a cell; within a band
    of a few cells around the walls, where the fit and the alignment read the field, the
    exact point-to-segment distance replaces it.
    """
    segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    if len(segs) == 0:
        raise ValueError("build_distance_field: no segments")
    if not resolution > 0:
        raise ValueError(f"build_distance_field: resolution must be positive, got {resolution}")
    flat = segs.reshape(-1, 2)
    origin = np.floor((flat.min(axis=0) - margin) / resolution) * resolution
    top = flat.max(axis=0) + margin
    w, h = (np.ceil((top - origin) / resolution).astype(int) + 1)
    grid = np.full((h, w), 255, dtype=np.uint8)
    shift = 8
    cells = np.round((segs - origin) / resolution * (1 << shift)).astype(np.int64)
    for (x1, y1), (x2, y2) in cells:
        cv2.line(grid, (int(x1), int(y1)), (int(x2), int(y2)), 0, thickness=1, lineType=cv2.LINE_8,
                 shift=shift)
    dist = cv2.distanceTransform(grid, cv2.DIST_L2, cv2.DIST_MASK_PRECISE).astype(np.float64) * resolution

    # exact near the walls: each segment against the nodes of its bounding box plus the band
    band = max(0.1, 4.0 * resolution)
    exact = np.full((h, w), np.inf)
    reach = int(math.ceil(band / resolution)) + 1
    for a, b in segs:
        lo = np.floor((np.minimum(a, b) - origin) / resolution).astype(int) - reach
        hi = np.ceil((np.maximum(a, b) - origin) / resolution).astype(int) + reach + 1
        j0, i0 = max(lo[0], 0), max(lo[1], 0)
        j1, i1 = min(hi[0], w), min(hi[1], h)
        if j0 >= j1 or i0 >= i1:
            continue
        xs = origin[0] + np.arange(j0, j1) * resolution
        ys = origin[1] + np.arange(i0, i1) * resolution
        d = _segment_distance(xs[None, :], ys[:, None], a, b)
        np.minimum(exact[i0:i1, j0:j1], d, out=exact[i0:i1, j0:j1])
    near = exact < band
    dist[near] = exact[near]
    return DistanceField((float(origin[0]), float(origin[1])), float(resolution), dist.astype(np.float32),
                         segs.copy())


def map_segments(gmap) -> np.ndarray:
    """(S, 2, 2): the map's wall faces and every cabinet's outline. Doorways are left open:
    a door may be shut, but points on it are then rejected as not on the map."""
    return gmap.solid_faces()


_REGIONS: "weakref.WeakKeyDictionary[DistanceField, tuple[float, np.ndarray, np.ndarray]]" = \
    weakref.WeakKeyDictionary()


def _regions(field: DistanceField, open_clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """(material, inside), (H, W) bool each, computed once per field.

    The nodes off the walls fall into 4-connected regions (rasterised walls are 8-connected
    lines, which 4-connected regions cannot cross). An enclosed region no point of which is
    `open_clearance` from its walls is material, the inside of a thick wall or a cabinet,
    where no beam can go. `inside`: the other enclosed regions, where the robot may be. If
    there are any, the walls form a closed outline and all outside it (connected to the
    grid's border) is material too; if not (an outline with a gap), the robot may be at any
    open node and only the enclosed thin regions are material."""
    cached = _REGIONS.get(field)
    if cached is not None and cached[0] == open_clearance:
        return cached[1], cached[2]
    off = field.distance > 0.6 * field.resolution
    labels, count = ndimage.label(off)
    border = np.unique(np.concatenate((labels[0], labels[-1], labels[:, 0], labels[:, -1])))
    widest = np.zeros(count + 1, dtype=np.float32)
    if count:   # per region its widest point (ufunc.at: many times faster than ndimage.maximum here)
        np.maximum.at(widest, labels.ravel(), field.distance.ravel())
    widest[0] = 0.0
    kind_material = widest < open_clearance
    kind_material[0] = False
    kind_material[border] = False
    kind_inside = ~kind_material
    kind_inside[0] = False
    kind_inside[border] = False
    if kind_inside.any():  # a closed outline: no beam from inside ever gets out
        kind_material[border] = True
        kind_material[0] = False
    material = kind_material[labels]
    inside = kind_inside[labels]
    if not inside.any():
        inside = off & ~material
    material.setflags(write=False)
    inside.setflags(write=False)
    _REGIONS[field] = (open_clearance, material, inside)
    return material, inside


def _cells(field: DistanceField, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat index of the nearest grid node of each point (N, 2), and whether it is on the grid."""
    h, w = field.distance.shape
    j = np.rint((points[:, 0] - field.origin[0]) / field.resolution)
    i = np.rint((points[:, 1] - field.origin[1]) / field.resolution)
    ok = (i >= 0) & (i < h) & (j >= 0) & (j < w)
    return np.where(ok, i * w + j, 0).astype(np.intp), ok


def _in_mask(field: DistanceField, mask: np.ndarray, points: np.ndarray) -> np.ndarray:
    flat, ok = _cells(field, points)
    return ok & mask.ravel()[flat]


# ---------------------------------------------------------------------------------------------
# Refine and align
# ---------------------------------------------------------------------------------------------

def _transform(points: np.ndarray, x: float, y: float, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.column_stack((x + c * points[:, 0] - s * points[:, 1], y + s * points[:, 0] + c * points[:, 1]))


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
    d, g = field._sample(q)
    if not material.any():
        return d, g
    # Inside the material with the nearest face behind (the beam's way back), that face is
    # the entry face and the distance to it is the residual as it is. Suspect: inside with
    # the nearest face ahead, or in the open with material just behind along the beam.
    inside = _in_mask(field, material, q)
    ahead = inside & (np.einsum("ij,ij->i", dirs, g) < 0.0)
    back = ahead | (~inside & _in_mask(field, material, q - config.back_face * dirs))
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
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    rng = np.hypot(pts[:, 0], pts[:, 1])
    pts, rng = pts[rng > 1e-6], rng[rng > 1e-6]
    x, y, a = initial.x, initial.y, initial.a
    if len(pts) == 0:
        return initial, 0.0, math.inf
    unit = pts / rng[:, None]
    material = _regions(field, config.open_clearance)[0]
    n_iter = config.refine_iterations if iterations is None else int(iterations)
    k = config.huber
    # two stages: points up to reject_distance pull the estimate in (odometry jumps, coarse
    # candidates), then only those within reject_tight finish it, so points near but not on
    # the map (a shut door between its jambs, a box by a wall) do not bias the answer
    reject, tight_from = config.reject_distance, n_iter // 2
    for it in range(n_iter):
        if it >= tight_from:
            reject = config.reject_tight
        c, s = math.cos(a), math.sin(a)
        q = _transform(pts, x, y, a)
        dirs = np.column_stack((c * unit[:, 0] - s * unit[:, 1], s * unit[:, 0] + c * unit[:, 1]))
        r, g = _residuals(q, dirs, field, material, config)
        size = np.abs(r)
        w = np.where(size < reject, k / np.maximum(size, k), 0.0)
        total = w.sum()
        if total < 3.0:
            break
        jac = np.column_stack((g[:, 0], g[:, 1], g[:, 1] * (q[:, 0] - x) - g[:, 0] * (q[:, 1] - y)))
        jw = jac * w[:, None]
        hess = jw.T @ jac
        grad = jw.T @ r
        hess += np.diag(1e-3 * np.diag(hess) + 1e-4 * total)
        try:
            step = -np.linalg.solve(hess, grad)
        except np.linalg.LinAlgError:
            break
        dxy = math.hypot(step[0], step[1])
        if dxy > 0.1:              # never trust a linearisation more than 10 cm or ~6 deg out
            step[:2] *= 0.1 / dxy
        step[2] = max(-0.1, min(0.1, step[2]))
        x, y, a = x + step[0], y + step[1], a + step[2]
        dxy, da = math.hypot(step[0], step[1]), abs(step[2])
        if reject == config.reject_tight:
            if dxy < 1e-5 and da < 1e-5:
                break
        elif dxy < 1e-3 and da < 1e-3:
            tight_from = it + 1    # roughly there: finish with the tight threshold
    c, s = math.cos(a), math.sin(a)
    q = _transform(pts, x, y, a)
    dirs = np.column_stack((c * unit[:, 0] - s * unit[:, 1], s * unit[:, 0] + c * unit[:, 1]))
    size = np.abs(_residuals(q, dirs, field, material, config)[0])
    inlier = size < config.inlier_distance
    share = float(inlier.mean())
    rms = float(np.sqrt(np.mean(size[inlier] ** 2))) if inlier.any() else math.inf
    return Pose(float(x), float(y), float(wrap_angle(a))), share, rms


def _plausible(pose: Pose, predicted: Pose, config: LocalizeConfig) -> bool:
    return (math.hypot(pose.x - predicted.x, pose.y - predicted.y) <= config.max_jump
            and abs(float(wrap_angle(pose.a - predicted.a))) <= config.max_jump_angle)


class Alignment(NamedTuple):
    pose: Pose
    inliers: float      # share of the points on the map
    accepted: bool      # the pose is a measured one (else it is the prediction)
    searched: bool      # the cheap refinement was not enough: the correction was searched for


def align(points: np.ndarray, field: DistanceField, predicted: Pose, config: LocalizeConfig,
          search_when_unclear: bool = True) -> Alignment:
    """One tick of tracking from the odometry-predicted pose.

    `refine` from the prediction with `align_iterations` steps; accepted when at least
    `min_inliers` of the points are on the map and the correction is small (within
    `verify_jump` and `verify_jump_angle`: a tick's odometry error at full speed is a few
    mm and below a degree). Otherwise (an odometry jump, a scan mostly of clutter) a larger
    correction may be a wrong local minimum, so every plausible correction is searched:
    the exhaustive search of `global_fit` over positions within `max_jump` and headings
    within `max_jump_angle` of the prediction, taken only if it is unique there. If it is
    not, the pose is the prediction: one bad scan never throws the estimate off. With
    `search_when_unclear` False (the odometry has hardly moved since the last good alignment),
    a scan with too few points on the map (a person filling the view) keeps the prediction
    without searching; a scan that fits well with a large correction is still searched."""
    pose, share, _ = refine(points, field, predicted, config, config.align_iterations)
    if (share >= config.min_inliers and math.hypot(pose.x - predicted.x, pose.y - predicted.y) <= config.verify_jump
            and abs(float(wrap_angle(pose.a - predicted.a))) <= config.verify_jump_angle):
        return Alignment(pose, share, True, False)
    if share < config.min_inliers and not search_when_unclear:
        return Alignment(predicted, share, False, False)
    r = config.max_jump
    window = np.array([[predicted.x - r, predicted.y - r], [predicted.x + r, predicted.y - r],
                       [predicted.x + r, predicted.y + r], [predicted.x - r, predicted.y + r]])
    fit = _fit(points, field, window, config, headings=(predicted.a, config.max_jump_angle))
    if fit.unique and _plausible(fit.pose, predicted, config):
        return Alignment(fit.pose, fit.inliers, True, True)
    return Alignment(predicted, share, False, True)


# ---------------------------------------------------------------------------------------------
# Global fit
# ---------------------------------------------------------------------------------------------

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
        through[ok] = r[ok] > _first_hits(np.array((pose.x, pose.y)), dirs, field.segments) + config.see_through
        cost[through] = config.truncate
        inlier &= ~through
    return float(cost.mean()), float(inlier.mean())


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
    for x, y, a in poses:
        pose, _, _ = refine(score_pts, field, Pose(float(x), float(y), float(a)), config)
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

