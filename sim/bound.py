"""The physical bound of an escape: how fast could any robot possibly have won this world?

`escape_bound` finds the shortest path for the robot's centre from the true start to the
finish, keeping `clearance` from every wall, and prices it at the robot's top speed plus
one turn onto the first leg. The clearance defaults to 0.1 m, half the smallest
dimension of the PICO footprint (x in [-0.1, 0.1]), so no robot of that outline can do
better: it is a lower bound, which is what a benchmark wants to divide by.

What the bound assumes about motion: the robot first turns to face its first leg (at
`turn_rate`), then drives the path at no more than `speed`. The path part is firm for any
robot held to `speed`; the turn part is not: a holonomic base that turns while it drives
saves up to turn/turn_rate, and one capped per axis (like PICO: 0.5 m/s in x and in y)
can even reach speed * sqrt(2) diagonally. So a ratio time/bound a little under 1 is
possible, and `drive_s` (path only) is returned beside `bound_s`.

The path comes from a visibility graph. A disc of radius `clearance` swept along the path
must miss every wall, i.e. the path must stay outside every wall's "stadium" (the segment
grown by `clearance`). The shortest such path is straight lines bent only around wall
endpoints, so the graph's nodes are the start, a small polygon of points around every wall
endpoint, and points past the finish line; an edge is any straight segment that keeps
`clearance` from all walls. Dijkstra does the rest.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from emc.geometry import wrap_angle
from emc.segments import min_point_distance, point_segment_distance, segment_distance
from emc.world_file import World

GOAL_SAMPLES = 21        # points across the corridor just past the finish line
RING = 8                 # points around each wall endpoint
EPS = 1e-3               # keep nodes this much beyond the clearance, so edges between them stay valid
TOL = 1e-9               # rounding slack on "keeps clearance"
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
    """(W, 2, 2): every static face the robot must not touch: walls, closed doors, objects."""
    segs = [world.map.wall_segments()]
    doors = world.map.door_segments()
    if len(world.scenario.closed_doors):
        segs.append(doors[list(world.scenario.closed_doors)])
    for poly in world.scenario.objects:
        segs.append(np.stack([poly, np.roll(poly, -1, axis=0)], axis=1))
    return np.concatenate(segs).reshape(-1, 2, 2).astype(float)


def _endpoint_rings(walls: np.ndarray, clearance: float, ring: int) -> np.ndarray:
    """Points around every wall endpoint, on a regular `ring`-gon circumscribing the circle of
    radius clearance + EPS: each side of the polygon is tangent to that circle, so a path
    stepping from one ring point to the next never comes closer than `clearance` to the
    endpoint (points ON the circle would cut its chords inside). The polygon is turned with
    the wall so that the result does not depend on how the world is oriented."""
    radius = (clearance + EPS) / math.cos(math.pi / ring)
    d = walls[:, 1] - walls[:, 0]
    heading = np.arctan2(d[:, 1], d[:, 0])
    offsets = (np.arange(ring) + 0.5) * (2 * math.pi / ring)           # one side faces along the wall
    ang = np.concatenate([heading, heading + math.pi])[:, None] + offsets[None, :]
    centres = np.concatenate([walls[:, 0], walls[:, 1]])
    pts = centres[:, None, :] + radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    return pts.reshape(-1, 2)


def escape_bound(world: World, clearance: float = 0.1, speed: float = 0.5, turn_rate: float = 1.2,
                 ring: int = RING, goal_samples: int = GOAL_SAMPLES) -> dict:
    """The fastest conceivable escape of `world`.

    Returns {"path_length_m", "turn_rad", "drive_s", "bound_s", "path"}: the length of the
    shortest path for the robot's centre from scenario.start to a point `clearance` past the
    finish line (away from the start), keeping `clearance` from every wall; the turn from the
    start heading onto its first leg, in [0, pi]; path_length/speed; that plus
    turn/turn_rate; and the path itself as a list of [x, y] (start first). When no path
    exists, length and times are inf and the path is empty.
    """
    if world.scenario.finish_line is None:
        raise ValueError(f"{world.path}: no finish line, so no escape bound")
    walls = obstacle_segments(world)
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
    # still defined), ring points and goal samples that are clear of every wall.
    rings = _endpoint_rings(walls, clearance, ring) if len(walls) else np.zeros((0, 2))
    samples = g1 + np.linspace(0.0, 1.0, goal_samples)[:, None] * (g2 - g1)
    rings = rings[min_distance_to_walls(rings, walls) >= clearance - TOL]
    sample_ok = min_distance_to_walls(samples, walls) >= clearance - TOL
    nodes = np.concatenate([start[None, :], rings, samples[sample_ok]])
    n = len(nodes)
    is_goal = np.zeros(n, dtype=bool)
    is_goal[n - int(sample_ok.sum()):] = True

    # Every pair of nodes whose straight segment stays clear is an edge.
    i, j = np.triu_indices(n, k=1)
    ok = segments_clear(nodes[i], nodes[j], walls, clearance)
    i, j = i[ok], j[ok]

    # Also finish straight at the nearest point of the goal line from every node: a sampled
    # goal point is only near the optimum, the foot of the perpendicular is the optimum when
    # it can be reached (it makes a straight shot exact).
    t = np.clip(((nodes - g1) @ (g2 - g1)) / np.dot(g2 - g1, g2 - g1), 0.0, 1.0)
    feet = g1 + t[:, None] * (g2 - g1)
    foot_ok = (min_distance_to_walls(feet, walls) >= clearance - TOL) & (np.linalg.norm(feet - nodes, axis=1) > 0)
    foot_ok &= segments_clear(nodes, feet, walls, clearance)
    owners = np.flatnonzero(foot_ok)
    feet = feet[owners]
    positions = np.concatenate([nodes, feet])
    foot_index = n + np.arange(len(owners))
    sink = len(positions)

    # The graph: node-node edges (undirected), node->foot edges, and zero-cost hops from every
    # goal point into one sink (stored with a tiny weight: a sparse zero would be no edge).
    length = np.linalg.norm(positions[i] - positions[j], axis=1)
    rows = [i, j, owners, foot_index, np.flatnonzero(is_goal), foot_index]
    cols = [j, i, foot_index, owners, np.full(int(is_goal.sum()), sink), np.full(len(owners), sink)]
    foot_len = np.linalg.norm(feet - nodes[owners], axis=1)
    weights = [length, length, foot_len, foot_len, np.full(int(is_goal.sum()), 1e-12),
               np.full(len(owners), 1e-12)]
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(sink + 1, sink + 1)).tocsr()
    dist, pred = dijkstra(graph, directed=True, indices=0, return_predecessors=True)

    if not np.isfinite(dist[sink]):
        return {"path_length_m": math.inf, "turn_rad": 0.0, "drive_s": math.inf, "bound_s": math.inf,
                "path": []}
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
    return {"path_length_m": path_length, "turn_rad": turn, "drive_s": path_length / speed,
            "bound_s": path_length / speed + turn / turn_rate,
            "path": [[float(x), float(y)] for x, y in path]}
