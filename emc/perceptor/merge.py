"""Merge: fuse the walls of each scan into the local map that persists over time.

The local map lives in the zero frame (odometry at start-up); `fit_walls` gives the walls
of one scan in the robot frame. Each call

1. moves the scan walls into the zero frame with the robot's pose;
2. matches each scan wall to the map wall it lies on: roughly parallel (``max_angle``, or
   ``atan(end_noise / L)`` when the shorter is L long: a short wall's angle is noisy),
   close (the ends of the shorter within ``max_offset`` of the longer's line) and
   overlapping or at most ``max_gap`` apart along that line — or with both ends within
   ``corner_radius`` of the other's ends, whatever the angle. It is merged into the
   best match: the new line is the points-weighted total-least-squares fit of both
   segments (each taken as its points spread evenly along it), the map wall weighing at
   most ``max_weight`` points so that it follows slow odometry drift but a wall seen many
   times moves little per scan; the extent is the union of both along the new line;
3. adds the unmatched scan walls (``seen`` = 1);
4. joins map walls that have become collinear and overlapping or adjacent (a wall once
   split by an occluder and now seen whole);
5. prunes walls seen in fewer than ``confirm_scans`` scans and not seen for
   ``prune_after`` seconds (spurious fragments, people); confirmed walls stay;
6. snaps wall ends of different walls within ``corner_radius`` of each other into one
   corner: the intersection of their lines (least squares for three or more), or their
   midpoint when the lines are parallel. When confirmed walls meet there only their lines
   place the corner, so a fresh fragment never drags a corner around.

Snapped ends are identical points, so `connections` (and the identify step) finds corners
by shared endpoints.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from emc.config import MergeConfig, load_config
from emc.geometry import Pose
from emc.perceptor.types import LocalMap, Wall


@lru_cache(maxsize=1)
def _default_config() -> MergeConfig:
    return load_config().merge


def is_confirmed(wall: Wall, config: MergeConfig | None = None) -> bool:
    cfg = _default_config() if config is None else config
    return wall.seen >= cfg.confirm_scans


def confirmed_indices(local: LocalMap, config: MergeConfig | None = None) -> list[int]:
    """Indices of the walls of `local` seen in at least ``confirm_scans`` scans."""
    cfg = _default_config() if config is None else config
    return [i for i, w in enumerate(local.walls) if w.seen >= cfg.confirm_scans]


def connections(local: LocalMap, radius: float) -> list[tuple[int, int, int, int]]:
    """(wall_i, end_i, wall_j, end_j) for every two ends of different walls within
    `radius` of each other (end 0: start, 1: end), i < j."""
    m = len(local.walls)
    if m < 2:
        return []
    pts = np.array([w.start for w in local.walls] + [w.end for w in local.walls], dtype=float)
    owner = np.tile(np.arange(m), 2)
    dx = pts[:, None, 0] - pts[None, :, 0]
    dy = pts[:, None, 1] - pts[None, :, 1]
    close = (dx * dx + dy * dy <= radius * radius) & (owner[:, None] < owner[None, :])
    a, b = np.nonzero(close)
    out = [(int(owner[p]), int(p >= m), int(owner[q]), int(q >= m)) for p, q in zip(a, b)]
    out.sort()
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _compatible(s1: np.ndarray, e1: np.ndarray, s2: np.ndarray, e2: np.ndarray,
                cfg: MergeConfig) -> tuple[np.ndarray, np.ndarray]:
    """For every wall of set 1 against every wall of set 2: whether they are one wall
    (parallel, close, overlapping or near), and a cost to rank candidates (smaller: better)."""
    d1, d2 = e1 - s1, e2 - s2
    l1 = np.maximum(np.hypot(d1[:, 0], d1[:, 1]), 1e-12)
    l2 = np.maximum(np.hypot(d2[:, 0], d2[:, 1]), 1e-12)
    u1, u2 = d1 / l1[:, None], d2 / l2[:, None]
    # a short wall's angle is noisy: allow what moving its ends by end_noise does
    short = np.minimum(l1[:, None], l2[None, :])
    tol = np.maximum(math.sin(cfg.max_angle), cfg.end_noise / np.hypot(cfg.end_noise, short))
    parallel = np.abs(_cross(u1[:, None, :], u2[None, :, :])) <= tol

    def onto(sa, ua, la, sb, eb):
        # the ends of b against the lines of a: (A, B) max perpendicular offset and gap
        rs = sb[None, :, :] - sa[:, None, :]
        re = eb[None, :, :] - sa[:, None, :]
        ux, uy = ua[:, None, 0], ua[:, None, 1]
        off = np.maximum(np.abs(ux * rs[..., 1] - uy * rs[..., 0]), np.abs(ux * re[..., 1] - uy * re[..., 0]))
        ts = ux * rs[..., 0] + uy * rs[..., 1]
        te = ux * re[..., 0] + uy * re[..., 1]
        lo, hi = np.minimum(ts, te), np.maximum(ts, te)
        gap = np.maximum(np.maximum(lo - la[:, None], -hi), 0.0)
        return off, gap

    off21, gap21 = onto(s1, u1, l1, s2, e2)
    off12, gap12 = onto(s2, u2, l2, s1, e1)
    longer1 = l1[:, None] >= l2[None, :]
    off = np.where(longer1, off21, off12.T)
    gap = np.where(longer1, gap21, gap12.T)
    ok = parallel & (off <= cfg.max_offset) & (gap <= cfg.max_gap)
    # both ends close to the other's ends (either way round): the same wall, whatever its angle
    r2 = cfg.corner_radius ** 2

    def near(p, q):
        dp = p[:, None, :] - q[None, :, :]
        return dp[..., 0] ** 2 + dp[..., 1] ** 2 <= r2

    same = (near(s1, s2) & near(e1, e2)) | (near(s1, e2) & near(e1, s2))
    return ok | same, off + gap


def _combine(parts: list[tuple[float, float, float, float, float]]) -> tuple[float, float, float, float]:
    """Total-least-squares line of segments (ax, ay, bx, by, weight), each its weight in
    points spread evenly along it, running the way the first one does; the extent is the
    union of the segments' projections onto it. Returns the new (ax, ay, bx, by)."""
    wsum = sum(p[4] for p in parts)
    mx = sum(p[4] * (p[0] + p[2]) for p in parts) / (2.0 * wsum)
    my = sum(p[4] * (p[1] + p[3]) for p in parts) / (2.0 * wsum)
    cxx = cxy = cyy = 0.0
    for ax, ay, bx, by, w in parts:
        dx, dy = bx - ax, by - ay
        cx, cy = 0.5 * (ax + bx) - mx, 0.5 * (ay + by) - my
        cxx += w * (dx * dx / 12.0 + cx * cx)
        cxy += w * (dx * dy / 12.0 + cx * cy)
        cyy += w * (dy * dy / 12.0 + cy * cy)
    theta = 0.5 * math.atan2(2.0 * cxy, cxx - cyy)
    ux, uy = math.cos(theta), math.sin(theta)
    ax, ay, bx, by, _ = parts[0]
    if ux * (bx - ax) + uy * (by - ay) < 0.0:
        ux, uy = -ux, -uy
    ts = [(x - mx) * ux + (y - my) * uy for p in parts for x, y in ((p[0], p[1]), (p[2], p[3]))]
    t0, t1 = min(ts), max(ts)
    return mx + t0 * ux, my + t0 * uy, mx + t1 * ux, my + t1 * uy


def _intersection(lines: list[tuple[float, float, float, float, float]], cfg: MergeConfig) -> tuple[float, float] | None:
    """The point nearest (weighted least squares) to the lines (px, py, ux, uy, weight) with
    unit directions u; None when they are (nearly) parallel."""
    a11 = a12 = a22 = b1 = b2 = 0.0
    for px, py, ux, uy, w in lines:
        nx, ny = -uy, ux
        c = nx * px + ny * py
        a11 += w * nx * nx
        a12 += w * nx * ny
        a22 += w * ny * ny
        b1 += w * nx * c
        b2 += w * ny * c
    det = a11 * a22 - a12 * a12
    # eigenvalues of [[a11, a12], [a12, a22]]; two equal lines at angle φ: ratio tan²(φ/2)
    half, mean = 0.5 * (a11 - a22), 0.5 * (a11 + a22)
    root = math.sqrt(half * half + a12 * a12)
    if mean - root <= math.tan(0.5 * cfg.max_angle) ** 2 * (mean + root) or det <= 0.0:
        return None
    return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det


def _snap(s: np.ndarray, e: np.ndarray, weight: np.ndarray, confirmed: np.ndarray, cfg: MergeConfig) -> None:
    """Move ends of different walls within corner_radius of each other onto one point (in place)."""
    m = len(s)
    if m < 2:
        return
    pts = np.concatenate((s, e))
    owner = np.tile(np.arange(m), 2)
    dx = pts[:, None, 0] - pts[None, :, 0]
    dy = pts[:, None, 1] - pts[None, :, 1]
    close = (dx * dx + dy * dy <= cfg.corner_radius ** 2) & (owner[:, None] < owner[None, :])
    pa, pb = np.nonzero(close)
    if not len(pa):
        return
    parent = list(range(2 * m))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for p, q in zip(pa.tolist(), pb.tolist()):
        rp, rq = root(p), root(q)
        if rp != rq:
            parent[rq] = rp
    clusters: dict[int, list[int]] = {}
    for k in set(pa.tolist()) | set(pb.tolist()):
        clusters.setdefault(root(k), []).append(k)
    d = e - s
    length = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)
    u = (d / length[:, None]).tolist()
    pl = pts.tolist()
    for members in clusters.values():
        walls = [k % m for k in members]
        if len(set(walls)) != len(walls):
            continue  # both ends of one wall: a stub, leave it alone
        x0, y0 = pl[members[0]]
        if all(pl[k][0] == x0 and pl[k][1] == y0 for k in members):
            continue  # snapped before and untouched since
        lead = [k for k in members if confirmed[k % m]] or members
        cx = sum(pl[k][0] for k in lead) / len(lead)
        cy = sum(pl[k][1] for k in lead) / len(lead)
        point = (cx, cy)
        if len(lead) > 1:
            p = _intersection([(pl[k][0], pl[k][1], u[k % m][0], u[k % m][1], float(weight[k % m]))
                               for k in lead], cfg)
            if p is not None and math.hypot(p[0] - cx, p[1] - cy) <= 2.0 * cfg.corner_radius:
                point = p
        for k in members:
            (s if k < m else e)[k % m] = point


def merge(local: LocalMap, scan_walls: list[Wall], pose: Pose, time: float,
          config: MergeConfig | None = None) -> LocalMap:
    """The local map after fusing in one scan's walls (robot frame; `pose`: the robot in the
    zero frame, at `time`). Returns a new LocalMap; the inputs are not changed. Corners are
    left empty (wall indices change here; the identify step fills them), doors and the
    exit are carried over untouched."""
    cfg = _default_config() if config is None else config
    m = len(local.walls)
    if m:
        s = np.array([w.start for w in local.walls], dtype=float)
        e = np.array([w.end for w in local.walls], dtype=float)
    else:
        s = e = np.zeros((0, 2))
    n = [w.n_points for w in local.walls]
    seen = [w.seen for w in local.walls]
    last = [w.last_seen for w in local.walls]

    k = len(scan_walls)
    if k:
        ends = pose.transform_points(np.array([w.start for w in scan_walls] + [w.end for w in scan_walls], dtype=float))
        ss, se = ends[:k], ends[k:]
    else:
        ss = se = np.zeros((0, 2))

    s_rows = s.tolist()
    e_rows = e.tolist()
    touched = [False] * m
    if m and k:
        ok, cost = _compatible(s, e, ss, se, cfg)
        cost = np.where(ok, cost, np.inf)
        best = cost.argmin(axis=0).tolist()
        matched = ok.any(axis=0).tolist()
    else:
        best, matched = [0] * k, [False] * k
    for j in range(k):
        nj = scan_walls[j].n_points
        if matched[j]:
            i = best[j]
            wi = min(float(n[i]), cfg.max_weight)
            ax, ay, bx, by = _combine([(*s_rows[i], *e_rows[i], wi), (*ss[j].tolist(), *se[j].tolist(), float(nj))])
            s_rows[i], e_rows[i] = [ax, ay], [bx, by]
            n[i] += nj
            touched[i] = True
        else:
            s_rows.append(ss[j].tolist())
            e_rows.append(se[j].tolist())
            n.append(nj)
            seen.append(0)
            last.append(time)
            touched.append(True)
    for i, t in enumerate(touched):
        if t:
            seen[i] += 1
            last[i] = time

    s = np.array(s_rows, dtype=float).reshape(-1, 2)
    e = np.array(e_rows, dtype=float).reshape(-1, 2)
    n_arr = np.array(n, dtype=np.int64)
    seen_arr = np.array(seen, dtype=np.int64)
    last_arr = np.array(last, dtype=float)

    # join map walls that have become one wall
    while len(s) > 1:
        ok, cost = _compatible(s, e, s, e, cfg)
        ok = np.triu(ok, 1)
        if not ok.any():
            break
        cost = np.where(ok, cost, np.inf)
        i, j = np.unravel_index(int(cost.argmin()), cost.shape)
        if n_arr[j] > n_arr[i]:
            i, j = j, i  # the wall with more evidence keeps its direction
        wi, wj = min(float(n_arr[i]), cfg.max_weight), min(float(n_arr[j]), cfg.max_weight)
        s[i, 0], s[i, 1], e[i, 0], e[i, 1] = _combine([(*s[i], *e[i], wi), (*s[j], *e[j], wj)])
        n_arr[i] += n_arr[j]
        seen_arr[i] = max(seen_arr[i], seen_arr[j])
        last_arr[i] = max(last_arr[i], last_arr[j])
        keep = np.arange(len(s)) != j
        s, e, n_arr, seen_arr, last_arr = s[keep], e[keep], n_arr[keep], seen_arr[keep], last_arr[keep]

    # prune unconfirmed walls not seen for a while
    confirmed = seen_arr >= cfg.confirm_scans
    keep = confirmed | (time - last_arr <= cfg.prune_after)
    if not keep.all():
        s, e, n_arr, seen_arr, last_arr, confirmed = (s[keep], e[keep], n_arr[keep], seen_arr[keep],
                                                      last_arr[keep], confirmed[keep])

    _snap(s, e, np.minimum(n_arr, cfg.max_weight).astype(float), confirmed, cfg)

    walls = [Wall(start=s[i].copy(), end=e[i].copy(), n_points=int(n_arr[i]), seen=int(seen_arr[i]),
                  last_seen=float(last_arr[i])) for i in range(len(s))]
    return LocalMap(walls=walls, corners=[], doors=list(local.doors), exit=local.exit)
