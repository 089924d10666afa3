"""The bounds' visibility graph (sim/visibility.py): ring vertices only at convex corners, the
faces of sealed loops facing one way, and the fast edge test against a brute-force one."""
from __future__ import annotations

import math

import numpy as np
import pytest

from emc.segments import cross, segment_distance
from sim.visibility import (CAST_TOL, RING, corner_rings, facing_sides, points_clear, pseudo_angle,
                            relaxed_clearance, visible_pairs)

CLEARANCE = 0.1


def _loop(corners) -> np.ndarray:
    c = np.asarray(corners, dtype=float)
    return np.stack([c, np.roll(c, -1, axis=0)], axis=1)


def _square(cx, cy, half, turn=0.0) -> np.ndarray:
    k = np.arange(4) * math.pi / 2 + math.pi / 4 + turn
    return _loop(np.column_stack([cx + half * math.sqrt(2) * np.cos(k), cy + half * math.sqrt(2) * np.sin(k)]))


def _world(seed: int) -> np.ndarray:
    """A 6 m room (a sealed loop), six turned pillars and three loose thin walls."""
    rng = np.random.default_rng(seed)
    faces = [_loop([(0, 0), (6, 0), (6, 6), (0, 6)])]
    for _ in range(6):
        faces.append(_square(*rng.uniform(1.0, 5.0, 2), rng.uniform(0.1, 0.3), rng.uniform(0, math.pi)))
    for _ in range(3):
        a = rng.uniform(0.5, 5.5, 2)
        faces.append((np.stack([a, a + rng.uniform(-1.5, 1.5, 2)]))[None])
    return np.concatenate(faces)


def test_pseudo_angle_orders_directions_like_the_angle():
    theta = np.linspace(-math.pi, math.pi, 2001)[1:]
    p = pseudo_angle(np.cos(theta), np.sin(theta))
    assert np.all(np.diff(p) > 0) and -2.0 < p.min() and p.max() == pytest.approx(2.0)
    # a half turn is 2 in pseudo-angle
    half = pseudo_angle(-np.cos(theta), -np.sin(theta))
    assert np.allclose(np.abs(half - p), 2.0)


def test_rings_sit_on_the_clearance_circle_of_convex_corners_only():
    # an L-shaped wall: its outer corner (0, 0) is convex on one side, concave on the other
    faces = np.array([[[0.0, 0.0], [2.0, 0.0]], [[0.0, 0.0], [0.0, 2.0]]])
    points, neighbours = corner_rings(faces, CLEARANCE)
    at_corner = np.linalg.norm(points, axis=1) < CLEARANCE + 1e-9
    assert np.allclose(np.linalg.norm(points[at_corner], axis=1), CLEARANCE)
    # only on the outside of the corner (x < 0 or y < 0), never in the concave quadrant
    assert at_corner.sum() > 0 and not np.any((points[at_corner] > 0).all(axis=1))
    assert np.all(points_clear(points, faces, relaxed_clearance(CLEARANCE)))
    # each vertex's ring neighbours are the adjacent vertices of its octagon
    side = 2 * CLEARANCE * math.sin(math.pi / RING)
    assert np.allclose(np.linalg.norm(neighbours - points[:, None], axis=2), side)
    # a room's inside corners get no ring vertex inside the room
    room = _loop([(0, 0), (3, 0), (3, 3), (0, 3)])
    inside = corner_rings(room, CLEARANCE)[0]
    assert not np.any((inside > 0).all(axis=1) & (inside < 3).all(axis=1))


def test_sealed_loops_face_the_reference_only():
    pillar = _square(2.0, 2.0, 0.1)
    room = _loop([(0, 0), (4, 0), (4, 4), (0, 4)])
    wall = np.array([[[1.0, 3.0], [3.0, 3.5]]])
    faces = np.concatenate([room, pillar, wall])
    e = faces[:, 1] - faces[:, 0]
    normal = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]
    keep = facing_sides(faces, normal, np.array([1.0, 1.0]))
    # the kept side of each loop face is the one towards the reference's region
    mids = faces.mean(axis=1)
    into_room = (normal[:4] * (np.array([2.0, 2.0]) - mids[:4])).sum(axis=1) > 0
    assert np.array_equal(keep[:4, 0], into_room) and np.array_equal(keep[:4, 1], ~into_room)
    out_of_pillar = (normal[4:8] * (mids[4:8] - np.array([2.0, 2.0]))).sum(axis=1) > 0
    assert np.array_equal(keep[4:8, 0], out_of_pillar) and np.array_equal(keep[4:8, 1], ~out_of_pillar)
    assert keep[8].all()  # a loose wall faces both ways
    # seen from outside the room, its walls face out
    outside = facing_sides(faces, normal, np.array([-1.0, 1.0]))
    assert np.array_equal(outside[:4, 0], ~into_room)


def _brute_force(points, neighbours, faces, clearance):
    """Every pair, tangent at its ring ends and at least `clearance` from every face."""
    pairs = set()
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            d = points[j] - points[i]
            tangent = True
            for k in (i, j):
                if not np.isnan(neighbours[k]).any():
                    a, b = neighbours[k] - points[k]
                    tangent &= cross(d, a) * cross(d, b) >= -1e-9 * (d @ d) * np.linalg.norm(a) * np.linalg.norm(b)
            if tangent and segment_distance(points[i], points[j], faces[:, 0], faces[:, 1]).min() >= clearance:
                pairs.add((i, j))
    return pairs


@pytest.mark.parametrize("seed", range(3))
def test_visible_pairs_are_exactly_the_clear_tangent_pairs(seed):
    faces = _world(seed)
    rings, neighbours = corner_rings(faces, CLEARANCE)
    free = np.array([[0.5, 0.5], [5.5, 5.5], [3.0, 0.4]])       # start first: inside the room
    free = free[points_clear(free, faces, CLEARANCE)]
    points = np.concatenate([free, rings])
    neighbours = np.concatenate([np.full((len(free), 2, 2), np.nan), neighbours])
    relaxed = relaxed_clearance(CLEARANCE)
    i, j = visible_pairs(points, neighbours, faces, relaxed)
    fast = set(zip(i.tolist(), j.tolist()))
    slow = _brute_force(points, neighbours, faces, relaxed - CAST_TOL)
    assert len(fast) > 100
    assert fast == slow


def test_pairs_of_one_group_are_skipped():
    points = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 1.0]])
    neighbours = np.full((4, 2, 2), np.nan)
    i, j = visible_pairs(points, neighbours, np.zeros((0, 2, 2)), 0.1, group=np.array([-1, 0, 0, 1]))
    assert set(zip(i.tolist(), j.tolist())) == {(0, 1), (0, 2), (0, 3), (1, 3), (2, 3)}
