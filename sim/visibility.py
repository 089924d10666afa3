"""Visibility graphs for the shortest path of a disc of radius `clearance` among straight faces:
the machinery of the physical bounds (sim/bound.py, sim/hospital_bound.py).

Why the graph gives a LOWER bound on the length. The disc's centre must stay `clearance`
from every face, i.e. outside every face's stadium (the face grown by `clearance`); the
shortest such path P* is straight lines bent round circles of radius `clearance` about face
endpoints. Put a regular `ring`-gon on each of those circles (its vertices ON the circle, so
the polygon lies inside it) and take as obstacles the convex hulls of the two polygons of
each face: each lies inside the face's stadium, and contains the stadium shrunk to
`relaxed_clearance` = clearance * cos(pi / ring) - EPS (the polygon's inradius, less EPS).
P* avoids those hulls, so the shortest path among the hulls is no longer than P*; it is
straight lines between hull vertices, i.e. ring vertices, that are tangent to the rings
where they bend (a line through a vertex that cuts into its polygon is never part of a
shortest path). Every piece of it keeps `relaxed_clearance` from every face. So the graph
whose nodes are the ring vertices that keep `relaxed_clearance`, and whose edges are the
tangent segments that keep it too, holds a path no longer than P*: its shortest path is a
firm lower bound (a few millimetres per bend below P*).

Only convex corners survive as nodes: round a concave corner (or a point where faces meet
in line) every ring vertex lies within `relaxed_clearance` of a face and is dropped.

The edge test is a ray cast per node (as the laser's, sim/laser.py): from node i, every
candidate target j is a ray, and each face's grown outline (two parallel segments and two
circles) is tested only against the rays inside the angle it subtends.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from emc.segments import cross, point_segment_distance

RING = 8                 # vertices of the polygon round every face endpoint
EPS = 1e-3               # m the edge test keeps below the rings' inradius, so ring sides pass it
CAST_TOL = 1e-6          # m: faces are grown by this much less than the clearance tested, so
                         # an edge exactly at the clearance (a ring side, a tangent) counts as clear
POINT_TOL = 1e-9         # m: rounding slack on "a point keeps the clearance"
TANGENT_TOL = 1e-9       # slack on "the ring lies on one side of the line"
SIDE_PROBE = 1e-6        # share of a face's length its side is probed off it (which side is inside)
PROBE_CHUNK = 512        # probes tested at once against a long loop (bounds the temporary arrays)
ORIGIN_BLOCK = 16        # origins cast together (bounds the temporary arrays)
SHELLS = (0.0, 1.0, 2.0, 4.0, 8.0, 16.0)  # m: outline pieces are cast nearest first, in shells
                         # from these distances on (most rays are blocked near their origin)
PSEUDO_HALF_TURN = 2.0   # a half turn in pseudo-angles (see pseudo_angle)
KEY_STRIDE = 8.0         # > a full turn: sorted by origin * KEY_STRIDE + pseudo-angle, each origin's
                         # rays stay apart
TWO_PI = 2.0 * math.pi


def relaxed_clearance(clearance: float, ring: int = RING) -> float:
    """The clearance the graph's nodes and edges keep: the inradius of the rings, less EPS."""
    return clearance * math.cos(math.pi / ring) - EPS


def points_clear(points: np.ndarray, faces: np.ndarray, clearance: float) -> np.ndarray:
    """(N,) bool: each point at least `clearance` (less POINT_TOL) from every face ((K, 2, 2)).
    Each face is measured only against the points within its half-length plus the clearance
    of its midpoint."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    ok = np.ones(len(points), dtype=bool)
    if len(points) == 0 or len(faces) == 0:
        return ok
    mids = faces.mean(axis=1)
    reach = 0.5 * np.linalg.norm(faces[:, 1] - faces[:, 0], axis=1) + clearance
    near = cKDTree(points).query_ball_point(mids, reach)
    counts = np.array([len(n) for n in near])
    if counts.sum() == 0:
        return ok
    face = np.repeat(np.arange(len(faces)), counts)
    point = np.concatenate([np.asarray(n, dtype=int) for n in near if n])
    d = point_segment_distance(points[point], faces[face, 0], faces[face, 1])
    ok[point[d < clearance - POINT_TOL]] = False
    return ok


def corner_rings(faces: np.ndarray, clearance: float, ring: int = RING) -> tuple[np.ndarray, np.ndarray]:
    """Ring vertices round every distinct face endpoint that keep `relaxed_clearance`:
    (points (R, 2), neighbours (R, 2, 2): the two adjacent vertices of each one's ring, for the
    tangent test). A ring is turned with the first face that ends at its point, so the graph
    does not depend on how the world is oriented."""
    ends = faces.reshape(-1, 2)
    heading = np.repeat(np.arctan2(*(faces[:, 1] - faces[:, 0]).T[::-1]), 2)
    heading[1::2] += math.pi  # a ring at the far end faces the other way along its face
    _, first = np.unique(ends, axis=0, return_index=True)
    first = np.sort(first)
    centres, heading = ends[first], heading[first]
    offsets = (np.arange(ring) + 0.5) * (TWO_PI / ring)  # one side of the ring faces along the face
    ang = heading[:, None] + offsets[None, :]
    vertices = centres[:, None, :] + clearance * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    neighbours = np.stack([np.roll(vertices, 1, axis=1), np.roll(vertices, -1, axis=1)], axis=2)
    vertices, neighbours = vertices.reshape(-1, 2), neighbours.reshape(-1, 2, 2)
    keep = points_clear(vertices, faces, relaxed_clearance(clearance, ring))
    return vertices[keep], neighbours[keep]


def _tangent(d: np.ndarray, d2: np.ndarray, unit_a: np.ndarray, unit_b: np.ndarray) -> np.ndarray:
    """bool, broadcast: the line along d (|d|^2 = d2) through a ring vertex leaves its ring on
    one side (it touches the ring, never cuts it); unit_a, unit_b point from the vertex to its
    two ring neighbours. A point without a ring (NaN) always passes."""
    side = cross(d, unit_a) * cross(d, unit_b)
    return ~(side < -TANGENT_TOL * d2)  # NaN (no ring) compares False


def pseudo_angle(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A cheap stand-in for atan2(y, x): in (-2, 2], increasing with the angle, a half turn
    adds or takes PSEUDO_HALF_TURN (the arcs below are compared, never measured)."""
    r = y / (np.abs(x) + np.abs(y))  # in [-1, 1] over the right half-plane
    return np.where(x >= 0, r, np.where(y >= 0, PSEUDO_HALF_TURN - r, -PSEUDO_HALF_TURN - r))


def _wrap_pseudo(difference: np.ndarray) -> np.ndarray:
    """A difference of pseudo-angles into [-2, 2): the shorter way round."""
    return (difference + PSEUDO_HALF_TURN) % (2 * PSEUDO_HALF_TURN) - PSEUDO_HALF_TURN


def _spans(arc_origin: np.ndarray, lo: np.ndarray, width: np.ndarray,
           keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rays inside each arc [lo, lo + width] (in pseudo-angles from origin `arc_origin`, lo
    in (-2, 2], width at most a half turn) among the sorted ray `keys` (origin * KEY_STRIDE +
    pseudo-angle): (first ray, ray count, arc index) per span. An arc past +2 goes on from -2
    as a second span."""
    base = arc_origin * KEY_STRIDE
    hi = lo + width
    wraps = np.flatnonzero(hi > PSEUDO_HALF_TURN)
    low = np.concatenate([base + lo, base[wraps] - PSEUDO_HALF_TURN])
    high = np.concatenate([base + np.minimum(hi, PSEUDO_HALF_TURN), base[wraps] + hi[wraps] - 2 * PSEUDO_HALF_TURN])
    first = np.searchsorted(keys, low, side="left")
    count = np.searchsorted(keys, high, side="right") - first
    source = np.concatenate([np.arange(len(lo)), wraps])
    keep = count > 0
    return first[keep], count[keep], source[keep]


def _pairs(first: np.ndarray, count: np.ndarray, source: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every (ray, arc) pair of the spans."""
    offsets = np.repeat(np.cumsum(count) - count, count)
    ray = np.repeat(first, count) + (np.arange(int(count.sum())) - offsets)
    return ray, np.repeat(source, count)


def _crossings(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """bool, broadcast: the ray from each point towards +x crosses the face (even-odd rule)."""
    a, b = faces[..., 0, :], faces[..., 1, :]
    straddles = (a[..., 1] > points[..., 1]) != (b[..., 1] > points[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[..., 0] + (points[..., 1] - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
    return straddles & (points[..., 0] < x)


def facing_sides(faces: np.ndarray, normal: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(K, 2) bool: whether each face's side along +normal, and along -normal, can face the
    `reference` point's region. A face of a sealed loop (faces joined end to end into one
    closed ring, each point shared by exactly two of them) faces one way only: into the loop
    if the reference is inside it (a room), out of it otherwise (a pillar, a cabinet, a room
    the reference is not in). A ray from that region meets the loop's facing sides first, so
    the others never block it. Any other face faces both ways."""
    keep = np.ones((len(faces), 2), dtype=bool)
    _, ids = np.unique(faces.reshape(-1, 2), axis=0, return_inverse=True)
    ids = ids.reshape(-1, 2)
    points = int(ids.max()) + 1
    degree = np.bincount(ids.ravel(), minlength=points)
    adjacency = coo_matrix((np.ones(len(ids)), (ids[:, 0], ids[:, 1])), shape=(points, points))
    _, component = connected_components(adjacency, directed=False)
    face_component = component[ids[:, 0]]
    sizes = np.bincount(face_component, minlength=component.max() + 1)
    open_points = np.bincount(component, weights=degree != 2, minlength=len(sizes))
    point_count = np.bincount(component, minlength=len(sizes))
    sealed = (open_points == 0) & (sizes == point_count) & (sizes >= 3)
    for loop in np.flatnonzero(sealed):
        members = np.flatnonzero(face_component == loop)
        ring = faces[members]
        length = np.linalg.norm(ring[:, 1] - ring[:, 0], axis=1)
        probe = ring.mean(axis=1) + SIDE_PROBE * length[:, None] * normal[members]
        plus_inside = np.concatenate([_crossings(probe[k:k + PROBE_CHUNK, None, :], ring[None]).sum(axis=1) % 2
                                      for k in range(0, len(probe), PROBE_CHUNK)]) == 1
        reference_inside = _crossings(reference[None], ring).sum() % 2 == 1
        keep[members, 0] = plus_inside == reference_inside
        keep[members, 1] = ~keep[members, 0]
    return keep


class Outlines:
    """Every face grown by a radius: its two parallel sides and a circle at each endpoint (a
    circle is inside the grown face, so a ray from outside meets the outline first). Only the
    sides that face the `reference` point's region are kept (facing_sides): the rays cast are
    all from there."""

    def __init__(self, faces: np.ndarray, radius: float, reference: np.ndarray):
        self.radius = radius
        e = faces[:, 1] - faces[:, 0]
        normal = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]
        shift = radius * normal[:, None, :]
        keep = facing_sides(faces, normal, reference)
        self.sides = np.concatenate([(faces + shift)[keep[:, 0]], (faces - shift)[keep[:, 1]]])  # (S, 2, 2)
        self._half_lengths = 0.5 * np.linalg.norm(self.sides[:, 1] - self.sides[:, 0], axis=1)
        self._mids = self.sides.mean(axis=1)
        self.centres = np.unique(faces.reshape(-1, 2), axis=0)                                    # (P, 2)

    def blocked(self, origins: np.ndarray, ray_origin: np.ndarray, directions: np.ndarray,
                lengths: np.ndarray) -> np.ndarray:
        """(T,) bool: ray k, from origins[ray_origin[k]] (outside every grown face) along the unit
        directions[k], meets an outline before lengths[k]. Each outline piece is tested only
        against the rays of each origin inside the angle it subtends from there, nearest pieces
        first (SHELLS): a ray already blocked, or shorter than the shell's distance, is not
        tested any further."""
        blocked = np.zeros(len(directions), dtype=bool)
        keys = ray_origin * KEY_STRIDE + pseudo_angle(directions[:, 0], directions[:, 1])
        order = np.argsort(keys)
        keys, lengths_sorted = keys[order], lengths[order]

        side_rel = self.sides[None] - origins[:, None, None, :]             # (B, S, 2, 2)
        ends = pseudo_angle(side_rel[..., 0], side_rel[..., 1])
        sweep = _wrap_pseudo(ends[..., 1] - ends[..., 0])
        side_lo = np.where(sweep >= 0, ends[..., 0], ends[..., 1])
        mid = self._mids[None] - origins[:, None, :]
        side_near = np.hypot(mid[..., 0], mid[..., 1]) - self._half_lengths   # at most its distance

        circle_rel = self.centres[None] - origins[:, None, :]                # (B, P, 2)
        dist = np.hypot(circle_rel[..., 0], circle_rel[..., 1])
        sin_half = np.minimum(self.radius / dist, 1.0)   # the tangents from the origin, as
        cos_half = np.sqrt(1.0 - sin_half ** 2)          # the direction turned by -+ the half angle
        ux, uy = circle_rel[..., 0] / dist, circle_rel[..., 1] / dist
        circle_lo = pseudo_angle(ux * cos_half + uy * sin_half, uy * cos_half - ux * sin_half)
        circle_hi = pseudo_angle(ux * cos_half - uy * sin_half, uy * cos_half + ux * sin_half)
        circle_width = _wrap_pseudo(circle_hi - circle_lo) % (2 * PSEUDO_HALF_TURN)  # a half turn when inside

        n_sides, n_circles = len(self.sides), len(self.centres)
        arc_origin = np.concatenate([np.repeat(np.arange(len(origins)), n_sides),
                                     np.repeat(np.arange(len(origins)), n_circles)])
        lo = np.concatenate([side_lo.ravel(), circle_lo.ravel()])
        width = np.concatenate([np.abs(sweep).ravel(), circle_width.ravel()])
        near = np.concatenate([side_near.ravel(), (dist - self.radius).ravel()])
        shell = np.clip(np.searchsorted(SHELLS, near, side="right") - 1, 0, len(SHELLS) - 1)
        n_side_arcs = len(origins) * n_sides

        for k, reach in enumerate(SHELLS):
            live = np.flatnonzero(~blocked[order] & (lengths_sorted > reach))
            if len(live) == 0:
                break
            arcs = np.flatnonzero(shell == k)
            ray, arc = _pairs(*_spans(arc_origin[arcs], lo[arcs], width[arcs], keys[live]))
            ray, arc = order[live[ray]], arcs[arc]
            on_side = arc < n_side_arcs
            o, side = np.divmod(arc[on_side], n_sides)
            self._side_hits(blocked, ray[on_side], side_rel[o, side, 0], side, directions, lengths)
            o, circle = np.divmod(arc[~on_side] - n_side_arcs, n_circles)
            self._circle_hits(blocked, ray[~on_side], circle_rel[o, circle], dist[o, circle], directions, lengths)
        return blocked

    def _side_hits(self, blocked, ray, start, side, directions, lengths) -> None:
        """Mark the rays that cross a side (from `start`, relative to the ray's origin) in time."""
        d = directions[ray]
        e = self.sides[side, 1] - self.sides[side, 0]
        denom = cross(d, e)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = cross(start, e) / denom
            s = cross(start, d) / denom
        blocked[ray[(t > 0) & (t < lengths[ray]) & (s >= -CAST_TOL) & (s <= 1 + CAST_TOL)]] = True

    def _circle_hits(self, blocked, ray, centre, dist, directions, lengths) -> None:
        """Mark the rays that enter a circle (centre relative to the ray's origin) in time."""
        along = np.einsum("ij,ij->i", directions[ray], centre)
        inside = self.radius ** 2 - (dist ** 2 - along ** 2)
        t = along - np.sqrt(np.maximum(inside, 0.0))
        blocked[ray[(inside >= 0) & (along > 0) & (t < lengths[ray])]] = True


def visible_pairs(points: np.ndarray, neighbours: np.ndarray, faces: np.ndarray, clearance: float,
                  group: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(i, j) with i < j: the pairs of points whose straight segment keeps `clearance` from
    every face (to within CAST_TOL) and is tangent to the ring of each end that has one
    (`neighbours` from corner_rings; NaN for points without a ring: start, goal, visit
    samples). Pairs whose `group`s are equal and >= 0 are skipped. points[0] (the start) is
    the reference of facing_sides: pairs among points that cannot be reached from it may
    come out wrong (they never matter)."""
    n = len(points)
    outlines = Outlines(faces, clearance - CAST_TOL, points[0]) if len(faces) else None
    unit_a, unit_b = (neighbours[:, k] - points for k in (0, 1))
    unit_a /= np.linalg.norm(unit_a, axis=1)[:, None]
    unit_b /= np.linalg.norm(unit_b, axis=1)[:, None]
    rows, cols = [], []
    for start in range(0, n - 1, ORIGIN_BLOCK):
        origins = np.arange(start, min(start + ORIGIN_BLOCK, n - 1))
        d = points[None, :, :] - points[origins][:, None, :]                # (B, n, 2)
        mask = np.arange(n)[None, :] > origins[:, None]
        if group is not None:
            go, gt = group[origins][:, None], group[None, :]
            mask &= (go < 0) | (gt != go)
        d2 = d[..., 0] ** 2 + d[..., 1] ** 2
        mask &= _tangent(d, d2, unit_a[origins][:, None], unit_b[origins][:, None])
        mask &= _tangent(d, d2, unit_a[None], unit_b[None])
        local, j = np.nonzero(mask)
        d = d[local, j]
        length = np.sqrt(d2[local, j])
        keep = length > 0
        local, j, d, length = local[keep], j[keep], d[keep] / length[keep, None], length[keep]
        if outlines is not None and len(j):
            clear = ~outlines.blocked(points[origins], local, d, length)
            local, j = local[clear], j[clear]
        rows.append(origins[local])
        cols.append(j)
    if not rows:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    return np.concatenate(rows), np.concatenate(cols)
