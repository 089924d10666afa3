"""The physical bound of an escape: how fast could any robot possibly have won this world?

`escape_bound` finds the shortest path for the robot's centre from the true start to the
finish, keeping `clearance` from every wall, and prices it at PICO's top speed:
bound_s = path_length_m / PICO_TOP_SPEED. PICO's base is capped at 0.5 m/s on each of its
axes, so no robot can move faster than 0.5 * sqrt(2) = 0.7071 m/s (driving diagonally), and
as a holonomic base turns while it drives, turning costs it no time: the turns are not
priced (`turn_rad`, the turn from the start heading onto the first leg, is returned as
information only). The clearance defaults to 0.1 m, half the smallest dimension of the PICO
footprint (x in [-0.1, 0.1]): the footprint holds the disc of that radius, so no robot of
that outline can come nearer a wall. Acceleration is not priced either. So bound_s is a
firm lower bound: no run can beat it.

The path comes from a visibility graph (sim/visibility.py): its nodes are the start, the
corners' ring vertices and points past the finish line, its edges the straight segments
that keep the graph's relaxed clearance. Its shortest path is never longer than the true
shortest one (a few millimetres shorter per bend; see sim/visibility.py), so it stays a
lower bound. Doors in `scenario.request_doors` count as open (a robot asks as it passes).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from emc.geometry import wrap_angle
from emc.segments import min_point_distance, segment_distance
from sim.world import World
from sim.visibility import RING, corner_rings, points_clear, relaxed_clearance, visible_pairs

PICO_AXIS_SPEED = 0.5                               # m/s: PICO's cap on each translational axis
PICO_TOP_SPEED = PICO_AXIS_SPEED * math.sqrt(2.0)   # m/s: both axes at their cap, on the diagonal
GOAL_SAMPLES = 21        # points across the corridor just past the finish line
TOL = 1e-9               # rounding slack on "keeps clearance"
HOP = 1e-12              # the cost of a zero-cost graph edge (a sparse zero would be no edge)
_CHUNK = 20000           # candidate edges tested at once (bounds the temporary arrays)

# ---------------------------------------------------------------------------------------------
# Vectorised distances
# ---------------------------------------------------------------------------------------------

# shared with the planner (emc/segments.py), under the names this module has always had
segment_segment_distance = segment_distance
min_distance_to_walls = min_point_distance


def segments_clear(a: np.ndarray, b: np.ndarray, walls: np.ndarray, clearance: float) -> np.ndarray:
    """(E,) bool: the segments a[k]-b[k] ((E, 2) each) keep at least `clearance` from every wall."""
    ok = np.ones(len(a), dtype=bool)
    if len(walls) == 0:
        return ok
    q1, q2 = walls[None, :, 0], walls[None, :, 1]
    for k in range(0, len(a), _CHUNK):
        sl = slice(k, k + _CHUNK)
        d = segment_segment_distance(a[sl, None, :], b[sl, None, :], q1, q2)
        ok[sl] = d.min(axis=1) >= clearance - TOL
    return ok


# ---------------------------------------------------------------------------------------------
# The bound
# ---------------------------------------------------------------------------------------------

def obstacle_segments(world: World) -> np.ndarray:
    """(W, 2, 2): every static face the robot must not touch: walls, closed doors, objects.
    Request doors are left open: they open when asked, and asking costs no time here."""
    segs = [world.map.wall_segments()]
    doors = world.map.door_segments()
    if len(world.scenario.closed_doors):
        segs.append(doors[list(world.scenario.closed_doors)])
    for poly in world.scenario.objects:
        segs.append(np.stack([poly, np.roll(poly, -1, axis=0)], axis=1))
    return np.concatenate(segs).reshape(-1, 2, 2).astype(float)


def graph_nodes(start: np.ndarray, faces: np.ndarray, clearance: float, ring: int,
                extra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The start, the corners' ring vertices (sim/visibility.corner_rings) and `extra` points
    (kept as given): (points (N, 2), ring neighbours (N, 2, 2), NaN for the start and extras)."""
    rings, neighbours = corner_rings(faces, clearance, ring) if len(faces) else (np.zeros((0, 2)), np.zeros((0, 2, 2)))
    points = np.concatenate([start[None, :], rings, extra])
    free = np.full((1 + len(extra), 2, 2), np.nan)
    return points, np.concatenate([free[:1], neighbours, free[1:]])


def escape_bound(world: World, clearance: float = 0.1, speed: float = PICO_TOP_SPEED,
                 ring: int = RING, goal_samples: int = GOAL_SAMPLES) -> dict:
    """The fastest conceivable escape of `world`.

    Returns {"path_length_m", "turn_rad", "bound_s", "path"}: the length of the shortest path
    for the robot's centre from scenario.start to a point `clearance` past the finish line
    (away from the start), clear of every wall (a lower bound on the true one, see the module
    doc); the turn from the start heading onto its first leg, in [0, pi] (information: it costs
    a holonomic base no time); path_length / speed; and the path itself as a list of [x, y]
    (start first). When no path exists, length and time are inf and the path is empty.
    """
    if world.scenario.finish_line is None:
        raise ValueError(f"{world.path}: no finish line, so no escape bound")
    walls = obstacle_segments(world)
    relaxed = relaxed_clearance(clearance, ring)
    start = np.array([world.scenario.start.x, world.scenario.start.y])
    f1, f2 = (np.asarray(p, dtype=float) for p in world.scenario.finish_line)

    # The goal: the finish line moved `clearance` further, away from the start. A centre on it
    # has at least the footprint's half-depth past the line, the least any robot needs.
    along = (f2 - f1) / np.linalg.norm(f2 - f1)
    normal = np.array([-along[1], along[0]])
    if np.dot(start - f1, normal) > 0:
        normal = -normal
    g1, g2 = f1 + clearance * normal, f2 + clearance * normal

    # Nodes: the start (kept even if it is itself too close to a wall, so that the answer is
    # still defined), the ring vertices and the goal samples that keep the relaxed clearance.
    samples = g1 + np.linspace(0.0, 1.0, goal_samples)[:, None] * (g2 - g1)
    samples = samples[points_clear(samples, walls, relaxed)]
    nodes, neighbours = graph_nodes(start, walls, clearance, ring, samples)
    n = len(nodes)
    is_goal = np.zeros(n, dtype=bool)
    is_goal[n - len(samples):] = True
    i, j = visible_pairs(nodes, neighbours, walls, relaxed)

    # Also finish straight at the nearest point of the goal line from every node: a sampled
    # goal point is only near the optimum, the foot of the perpendicular is the optimum when
    # it can be reached (it makes a straight shot exact).
    t = np.clip(((nodes - g1) @ (g2 - g1)) / np.dot(g2 - g1, g2 - g1), 0.0, 1.0)
    feet = g1 + t[:, None] * (g2 - g1)
    foot_ok = points_clear(feet, walls, relaxed) & (np.linalg.norm(feet - nodes, axis=1) > 0)
    foot_ok &= segments_clear(nodes, feet, walls, relaxed)
    owners = np.flatnonzero(foot_ok)
    feet = feet[owners]
    positions = np.concatenate([nodes, feet])
    foot_index = n + np.arange(len(owners))
    sink = len(positions)

    # The graph: node-node edges (undirected), node->foot edges, and zero-cost hops from every
    # goal point into one sink.
    length = np.linalg.norm(positions[i] - positions[j], axis=1)
    rows = [i, j, owners, foot_index, np.flatnonzero(is_goal), foot_index]
    cols = [j, i, foot_index, owners, np.full(int(is_goal.sum()), sink), np.full(len(owners), sink)]
    foot_len = np.linalg.norm(feet - nodes[owners], axis=1)
    weights = [length, length, foot_len, foot_len, np.full(int(is_goal.sum()), HOP), np.full(len(owners), HOP)]
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(sink + 1, sink + 1)).tocsr()
    dist, pred = dijkstra(graph, directed=True, indices=0, return_predecessors=True)

    if not np.isfinite(dist[sink]):
        return {"path_length_m": math.inf, "turn_rad": 0.0, "bound_s": math.inf, "path": []}
    chain = []
    k = pred[sink]
    while k >= 0:
        chain.append(int(k))
        k = pred[k]
    path = positions[chain[::-1]]
    # The length is measured on the path itself, not taken from Dijkstra's sum (no sink weights).
    path_length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    first = path[1] - path[0] if len(path) > 1 else np.zeros(2)
    turn = abs(float(wrap_angle(math.atan2(first[1], first[0]) - world.scenario.start.a))) if len(path) > 1 else 0.0
    return {"path_length_m": path_length, "turn_rad": turn, "bound_s": path_length / speed,
            "path": [[float(x), float(y)] for x, y in path]}
