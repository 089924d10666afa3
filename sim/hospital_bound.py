"""The physical bound of a hospital run: how fast could any robot have visited the requested
cabinets of this world, in order?

`hospital_bound` finds the shortest route for the robot's centre from the true start
through the visit squares of the requested cabinets in order, keeping `clearance` from
every wall, cabinet, SHUT door (scenario.closed_doors; request doors count as open) and
scenario object (people are ignored: they move and they wait for the robot), and prices it
at PICO's top speed as the escape bound does (sim/bound.py): bound_s = path_length_m /
PICO_TOP_SPEED, 0.5 m/s on each axis = 0.7071 m/s on the diagonal. A holonomic base turns
while it drives, so the turns are not priced; `turn_rad` (what a robot facing its way of
travel and then each cabinet would turn) is returned as information only. The clearance
defaults to 0.1 m, half the smallest dimension of the PICO footprint.

A visit may be made from any point of the visit square that keeps `clearance`. The route is
found on a layered visibility graph (sim/visibility.py): nodes are the start, the ring
vertices round every convex corner and points sampled `sample_spacing` apart along the
boundary of each requested square's clear part; edges are the tangent segments that keep
the relaxed clearance. Layer k holds the route after k visits; reaching a sample of the k-th
requested square may step, at no cost, to the same point in layer k + 1. Dijkstra runs from
the start in layer 0 to any sample of the last square in the last layer.

How firm it is: the graph's bends are relaxed (sim/visibility.py) so that they never make
the route longer than the true shortest one (they make it a few millimetres shorter per
bend). The visit points are sampled `sample_spacing` apart: where the best visit point lies
on a straight side of a square's clear part, the route's length is stationary along that
side, so the nearest sample (half a spacing away at most) adds ~1e-4 m; the corners of the
clear part are samples. Only a best visit point on a curved piece of that boundary (a
clearance arc round a corner near the square) could cost up to about twice the spacing, once
per visit. Acceleration, which costs a run that starts at rest about 0.12 m of top-speed
driving, is not priced at all.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from emc.geometry import wrap_angle
from sim.world import World
from sim.bound import HOP, PICO_TOP_SPEED, graph_nodes, obstacle_segments
from sim.visibility import RING, points_clear, relaxed_clearance, visible_pairs

SAMPLE_SPACING = 0.02   # m between samples on the boundary of a visit square's clear part


def hospital_obstacles(world: World) -> np.ndarray:
    """(K, 2, 2): walls, shut doors, scenario objects (bound.obstacle_segments) and cabinet edges."""
    segs = [obstacle_segments(world)]
    segs += [world.map.points[c].reshape(-1, 2, 2).astype(float) for c in world.map.cabinets]
    return np.concatenate(segs).reshape(-1, 2, 2)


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
    clear = points_clear(pts.reshape(-1, 2), obstacles, clearance).reshape(n, m)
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


def hospital_bound(world: World, requested: list[int], clearance: float = 0.1, speed: float = PICO_TOP_SPEED,
                   ring: int = RING, sample_spacing: float = SAMPLE_SPACING) -> dict:
    """The fastest conceivable hospital run of `world` visiting `requested` in order.

    Returns {"path_length_m", "turn_rad", "bound_s", "legs", "path", "visits"}: the route's
    length; the turns of a robot facing its way and each cabinet (information, see the module
    doc); length/speed; the length of each leg (start to the first visit, visit to visit); the
    route as [x, y] points (start first, each visit point included once); and the visit
    points. When no route exists, length and time are inf and the path is empty."""
    requested = [int(c) for c in requested]
    for c in requested:
        if not 0 <= c < len(world.map.cabinets):
            raise ValueError(f"{world.path}: cabinet {c} does not exist ({len(world.map.cabinets)} cabinets)")
    start = np.array([world.scenario.start.x, world.scenario.start.y], dtype=float)
    if not requested:
        return {"path_length_m": 0.0, "turn_rad": 0.0, "bound_s": 0.0, "legs": [],
                "path": [[float(start[0]), float(start[1])]], "visits": []}
    unreachable = {"path_length_m": math.inf, "turn_rad": 0.0, "bound_s": math.inf,
                   "legs": [], "path": [], "visits": []}
    obstacles = hospital_obstacles(world)

    # The points: start, ring vertices, then one block of samples per distinct cabinet.
    cabinets = list(dict.fromkeys(requested))
    samples = [visit_samples(world, c, obstacles, clearance, sample_spacing) for c in cabinets]
    if any(len(s) == 0 for s in samples):
        return unreachable
    points, neighbours = graph_nodes(start, obstacles, clearance, ring, np.concatenate(samples))
    n = len(points)
    group = np.full(n, -1)
    blocks, offset = {}, n - sum(len(s) for s in samples)
    for g, (c, s) in enumerate(zip(cabinets, samples)):
        blocks[c] = offset + np.arange(len(s))
        group[blocks[c]] = g
        offset += len(s)

    # Visibility: every pair but two samples of the same square (never on a shortest route).
    i, j = visible_pairs(points, neighbours, obstacles, relaxed_clearance(clearance, ring), group)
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
    return {"path_length_m": total, "turn_rad": turn, "bound_s": total / speed, "legs": legs,
            "path": [[float(x), float(y)] for x, y in path_arr],
            "visits": [[float(path_arr[k][0]), float(path_arr[k][1])] for k in visit_at]}
