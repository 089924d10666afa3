"""The physical bound of a hospital run: how fast could any robot have visited the requested
cabinets of this world, in order?

`hospital_bound` finds the shortest route for the robot's centre from the true start
through the visit squares of the requested cabinets in order, keeping `clearance` from
every wall, cabinet, SHUT door (scenario.closed_doors) and scenario object (people are
ignored: they move and they wait for the robot), and prices it at the robot's top speed
plus the turns. The clearance defaults to 0.1 m, half the smallest dimension of the PICO
footprint, as in sim/bound.py: a lower bound on the path for any robot of that outline.

A visit may be made from any point of the visit square that keeps `clearance` (from every
such point the cabinet's front midpoint can be faced; the turn to face it is priced). The
route is found on a layered visibility graph, built with sim/bound.py's helpers: nodes are
the start, rings around every obstacle endpoint (bound._endpoint_rings) and points sampled
`sample_spacing` apart along the boundary of each requested square's clear part; an edge
is any straight segment that keeps `clearance` (bound.segment_segment_distance, measured
against nearby obstacles only). Layer k holds the route after k visits; reaching a sample
of the k-th requested square may step, at no cost, to the same point in layer k + 1.
Dijkstra runs from the start in layer 0 to any sample of the last square in the last layer.
The optimum touches the clear part of each square on its boundary, so sampling that
boundary on a `sample_spacing` grid overestimates the length by at most about the spacing
per visit (2 cm; far less where the boundary is a straight grid line), and the ring
polygons add a little at each bend, as in the escape bound.

What the bound assumes about motion: the robot faces its direction of travel, turning on
the spot at `turn_rate` at every bend of the route; at a visit it turns to face the
cabinet's front midpoint and then onto the next leg. turn_rad sums those turns (the first
one from the start heading). bound_s = path_length/speed + turn_rad/turn_rate. As for the
escape bound, a holonomic base that turns while it drives (or drives diagonally with per-axis
caps) can beat the turn part, so `drive_s` (path only) is returned beside it.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from emc.geometry import wrap_angle
from emc.world_file import World
from sim.bound import (RING, TOL, _endpoint_rings, min_distance_to_walls, obstacle_segments,
                       segment_segment_distance)

SAMPLE_SPACING = 0.02   # m between samples on the boundary of a visit square's clear part
HOP = 1e-12             # the cost of stepping to the next layer (a sparse zero would be no edge)
_CHUNK = 20000          # candidate edges tested at once (bounds the temporary arrays)


def hospital_obstacles(world: World) -> np.ndarray:
    """(K, 2, 2): walls, shut doors, scenario objects (bound.obstacle_segments) and cabinet edges."""
    segs = [obstacle_segments(world)]
    segs += [world.map.points[c].reshape(-1, 2, 2).astype(float) for c in world.map.cabinets]
    return np.concatenate(segs).reshape(-1, 2, 2)


def segments_clear_near(a: np.ndarray, b: np.ndarray, obstacles: np.ndarray, clearance: float) -> np.ndarray:
    """(E,) bool, as bound.segments_clear, but each segment is measured (with bound's
    segment_segment_distance) only against the obstacles whose bounding box, grown by the
    clearance, overlaps its own: the same answer, several times faster on a whole map."""
    ok = np.ones(len(a), dtype=bool)
    if len(obstacles) == 0 or len(a) == 0:
        return ok
    olo = obstacles.min(axis=1) - clearance
    ohi = obstacles.max(axis=1) + clearance
    for k in range(0, len(a), _CHUNK):
        pa, pb = a[k:k + _CHUNK], b[k:k + _CHUNK]
        lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
        near = np.all((lo[:, None, :] <= ohi[None]) & (hi[:, None, :] >= olo[None]), axis=-1)
        e, o = np.nonzero(near)
        d = segment_segment_distance(pa[e], pb[e], obstacles[o, 0], obstacles[o, 1])
        bad = np.zeros(len(pa), dtype=bool)
        bad[e[d < clearance - TOL]] = True
        ok[k:k + _CHUNK] = ~bad
    return ok


def visit_samples(world: World, cabinet: int, obstacles: np.ndarray, clearance: float,
                  spacing: float = SAMPLE_SPACING) -> np.ndarray:
    """(S, 2): points of the cabinet's visit square that keep `clearance`, on the boundary of
    that clear part (a grid `spacing` apart over the square; a clear point with a neighbour that
    is not clear, or on the square's edge, is on the boundary)."""
    square = world.map.cabinet_visit_square(cabinet)
    p0, p1, _, p3 = square
    n = max(2, int(math.ceil(np.linalg.norm(p1 - p0) / spacing)) + 1)
    m = max(2, int(math.ceil(np.linalg.norm(p3 - p0) / spacing)) + 1)
    u, v = np.meshgrid(np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, m), indexing="ij")
    pts = p0 + u[..., None] * (p1 - p0) + v[..., None] * (p3 - p0)
    clear = (min_distance_to_walls(pts.reshape(-1, 2), obstacles) >= clearance - TOL).reshape(n, m)
    padded = np.pad(clear, 1, constant_values=False)
    interior = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
    return pts[clear & ~interior].reshape(-1, 2)


def _turns(path: np.ndarray, visit_at: list[int], start_heading: float, faces: list[np.ndarray]) -> float:
    """Sum of |heading changes|: onto each leg at each vertex, and to face each cabinet's front
    midpoint at its visit vertex (and from there onto the next leg)."""
    heading = start_heading
    total = 0.0
    visits = dict(zip(visit_at, faces))
    for k in range(len(path)):
        if k in visits:
            mid = visits[k]
            face = math.atan2(mid[1] - path[k][1], mid[0] - path[k][0])
            total += abs(float(wrap_angle(face - heading)))
            heading = face
        if k + 1 < len(path):
            d = path[k + 1] - path[k]
            out = math.atan2(d[1], d[0])
            total += abs(float(wrap_angle(out - heading)))
            heading = out
    return total


def hospital_bound(world: World, requested: list[int], clearance: float = 0.1, speed: float = 0.5,
                   turn_rate: float = 1.2, ring: int = RING, sample_spacing: float = SAMPLE_SPACING) -> dict:
    """The fastest conceivable hospital run of `world` visiting `requested` in order.

    Returns {"path_length_m", "turn_rad", "drive_s", "bound_s", "legs", "path", "visits"}: the
    route's length; its turns (see the module doc); length/speed; that plus turn/turn_rate; the
    length of each leg (start to the first visit, visit to visit); the route as [x, y] points
    (start first, each visit point included once); and the visit points. When no route
    exists, length and times are inf and the path is empty."""
    requested = [int(c) for c in requested]
    for c in requested:
        if not 0 <= c < len(world.map.cabinets):
            raise ValueError(f"{world.path}: cabinet {c} does not exist ({len(world.map.cabinets)} cabinets)")
    start = np.array([world.scenario.start.x, world.scenario.start.y], dtype=float)
    if not requested:
        return {"path_length_m": 0.0, "turn_rad": 0.0, "drive_s": 0.0, "bound_s": 0.0, "legs": [],
                "path": [[float(start[0]), float(start[1])]], "visits": []}
    unreachable = {"path_length_m": math.inf, "turn_rad": 0.0, "drive_s": math.inf, "bound_s": math.inf,
                   "legs": [], "path": [], "visits": []}
    obstacles = hospital_obstacles(world)

    # The points: start, clear ring points, then one block of samples per distinct cabinet.
    rings = _endpoint_rings(obstacles, clearance, ring)
    rings = rings[min_distance_to_walls(rings, obstacles) >= clearance - TOL]
    cabinets = list(dict.fromkeys(requested))
    blocks, pieces, offset = {}, [start[None], rings], 1 + len(rings)
    for c in cabinets:
        s = visit_samples(world, c, obstacles, clearance, sample_spacing)
        if len(s) == 0:
            return unreachable
        blocks[c] = offset + np.arange(len(s))
        pieces.append(s)
        offset += len(s)
    points = np.concatenate(pieces)
    n = len(points)
    group = np.full(n, -1)
    for g, c in enumerate(cabinets):
        group[blocks[c]] = g

    # Visibility: every pair but two samples of the same square (never on a shortest route).
    i, j = np.triu_indices(n, k=1)
    pair = (group[i] < 0) | (group[i] != group[j])
    i, j = i[pair], j[pair]
    ok = segments_clear_near(points[i], points[j], obstacles, clearance)
    i, j = i[ok], j[ok]
    length = np.linalg.norm(points[j] - points[i], axis=1)

    # Layers 0..m: the same visibility edges in each (both ways), hops from layer k to k+1 at
    # the samples of requested[k], and a sink after the last square in the last layer.
    m = len(requested)
    rows, cols, weights = [], [], []
    for layer in range(m + 1):
        base = layer * n
        rows += [base + i, base + j]
        cols += [base + j, base + i]
        weights += [length, length]
    for layer, c in enumerate(requested):
        idx = blocks[c]
        rows.append(layer * n + idx)
        cols.append((layer + 1) * n + idx)
        weights.append(np.full(len(idx), HOP))
    sink = (m + 1) * n
    last = blocks[requested[-1]]
    rows.append(m * n + last)
    cols.append(np.full(len(last), sink))
    weights.append(np.full(len(last), HOP))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(sink + 1, sink + 1)).tocsr()
    dist, pred = dijkstra(graph, directed=True, indices=0, return_predecessors=True)
    if not np.isfinite(dist[sink]):
        return unreachable

    chain = []
    k = int(pred[sink])
    while k >= 0:
        chain.append(k)
        k = int(pred[k])
    chain = chain[::-1]
    # Walk the chain: a hop between layers at the same point is a visit.
    path: list[np.ndarray] = []
    visit_at: list[int] = []
    for a, b in zip(chain, chain[1:] + [None]):
        p = points[a % n]
        if not path or np.any(path[-1] != p):
            path.append(p)
        if b is not None and b // n == a // n + 1 and b % n == a % n:
            visit_at.append(len(path) - 1)
    path_arr = np.array(path)
    seg = np.linalg.norm(np.diff(path_arr, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    legs = [float(cum[visit_at[0]])] + [float(cum[b] - cum[a]) for a, b in zip(visit_at, visit_at[1:])]
    faces = [world.map.cabinet_front(c).astype(float).mean(axis=0) for c in requested]
    turn = _turns(path_arr, visit_at, world.scenario.start.a, faces)
    total = float(cum[-1])
    return {"path_length_m": total, "turn_rad": turn, "drive_s": total / speed,
            "bound_s": total / speed + turn / turn_rate, "legs": legs,
            "path": [[float(x), float(y)] for x, y in path_arr],
            "visits": [[float(path_arr[k][0]), float(path_arr[k][1])] for k in visit_at]}
