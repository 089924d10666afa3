"""The distance field's lookups (emc/perceptor/distance_field.py) give, bit for bit, what
they gave as the per-axis numpy code they replaced (kept here as the reference): on and
off the grid, at cell edges, and for non-finite points."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from emc.perceptor.distance_field import OUTSIDE, DistanceField, _cells, _in_mask, build_distance_field

SEGMENTS = np.array([[[0.0, 0.0], [4.0, 0.0]], [[4.0, 0.0], [4.0, 3.0]], [[4.0, 3.0], [0.0, 3.0]],
                     [[0.0, 3.0], [0.0, 0.0]], [[1.0, 1.0], [2.5, 1.2]]])
FIELD = build_distance_field(SEGMENTS, 0.05, 0.3)
MASK = FIELD.distance < 0.1


def _old_corners(field: DistanceField, points: np.ndarray):
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    h, w = field.distance.shape
    u = (pts[:, 0] - field.origin[0]) / field.resolution
    v = (pts[:, 1] - field.origin[1]) / field.resolution
    with np.errstate(invalid="ignore"):
        inside = (u >= 0.0) & (u < w - 1) & (v >= 0.0) & (v < h - 1)
    j0 = np.minimum(np.maximum(np.where(np.isfinite(u), u, 0.0), 0), w - 2).astype(np.intp)
    i0 = np.minimum(np.maximum(np.where(np.isfinite(v), v, 0.0), 0), h - 2).astype(np.intp)
    corners = field.distance.ravel()[(i0 * w + j0)[:, None] + np.array((0, 1, w, w + 1))]
    return corners[:, 0], corners[:, 1], corners[:, 2], corners[:, 3], u - j0, v - i0, inside


def _old_sample(field: DistanceField, points: np.ndarray):
    d00, d01, d10, d11, fu, fv, inside = _old_corners(field, points)
    top = d00 + fu * (d01 - d00)
    bottom = d10 + fu * (d11 - d10)
    grad = np.empty((len(fu), 2))
    grad[:, 0] = ((1.0 - fv) * (d01 - d00) + fv * (d11 - d10)) / field.resolution
    grad[:, 1] = (bottom - top) / field.resolution
    dist = top + fv * (bottom - top)
    if not inside.all():
        dist[~inside] = OUTSIDE
        grad[~inside] = 0.0
    return dist, grad


def _old_lookup(field: DistanceField, points: np.ndarray):
    d00, d01, d10, d11, fu, fv, inside = _old_corners(field, points)
    top = d00 + fu * (d01 - d00)
    dist = top + fv * (d10 + fu * (d11 - d10) - top)
    if not inside.all():
        dist[~inside] = OUTSIDE
    return dist


def _old_cells(field: DistanceField, points: np.ndarray):
    h, w = field.distance.shape
    j = np.rint((points[:, 0] - field.origin[0]) / field.resolution)
    i = np.rint((points[:, 1] - field.origin[1]) / field.resolution)
    ok = (i >= 0) & (i < h) & (j >= 0) & (j < w)
    return np.where(ok, i * w + j, 0).astype(np.intp), ok


_coordinate = (st.floats(-1.0, 5.0) | st.sampled_from([-0.3, -0.25, 0.0, 0.05, 4.3, 4.25, 3.3, 1e9, -1e9])
               | st.sampled_from([np.nan, np.inf, -np.inf]))
_points = hnp.arrays(float, st.tuples(st.integers(0, 40), st.just(2)), elements=_coordinate)


@settings(max_examples=300, deadline=None)
@given(points=_points)
def test_the_lookups_are_bit_for_bit_the_per_axis_ones(points):
    with np.errstate(invalid="ignore"):
        dist, grad = FIELD._sample(points)
        old_dist, old_grad = _old_sample(FIELD, points)
        assert dist.tobytes() == old_dist.tobytes() and grad.tobytes() == old_grad.tobytes()
        assert FIELD.lookup(points).tobytes() == _old_lookup(FIELD, points).tobytes()
        flat, ok = _cells(FIELD, points)       # an infinite point's index is garbage, masked by ok
        old_flat, old_ok = _old_cells(FIELD, points)
        assert np.array_equal(ok, old_ok) and np.array_equal(flat[ok], old_flat[ok])
        assert np.array_equal(_in_mask(FIELD, MASK, points), old_ok & MASK.ravel()[old_flat])


@settings(max_examples=200, deadline=None)
@given(points=_points)
def test_the_corners_of_finite_points_are_the_per_axis_ones(points):
    finite = points[np.all(np.isfinite(points), axis=1)]
    new = FIELD._corners(FIELD._grid(finite))
    old = _old_corners(FIELD, finite)
    assert all(a.tobytes() == b.tobytes() for a, b in zip(new, old))



def _old_regions(field: DistanceField, open_clearance: float):
    """distance_field._regions as it was, with the per-region maximum by np.maximum.at."""
    from scipy import ndimage
    off = field.distance > 0.6 * field.resolution
    labels, count = ndimage.label(off)
    border = np.unique(np.concatenate((labels[0], labels[-1], labels[:, 0], labels[:, -1])))
    widest = np.zeros(count + 1, dtype=np.float32)
    if count:
        with np.errstate(invalid="ignore"):
            np.maximum.at(widest, labels.ravel(), field.distance.ravel())
    widest[0] = 0.0
    kind_material = widest < open_clearance
    kind_material[0] = False
    kind_material[border] = False
    kind_inside = ~kind_material
    kind_inside[0] = False
    kind_inside[border] = False
    if kind_inside.any():
        kind_material[border] = True
        kind_material[0] = False
    material = kind_material[labels]
    inside = kind_inside[labels]
    if not inside.any():
        inside = off & ~material
    return material, inside


@settings(max_examples=200, deadline=None)
@given(distance=hnp.arrays(np.float32, st.tuples(st.integers(3, 14), st.integers(3, 14)),
                           elements=st.sampled_from([np.float32(v) for v in (0.0, 0.01, 0.05, 0.1, 0.2, 0.3, np.nan)])),
       open_clearance=st.sampled_from([0.05, 0.1, 0.15, 0.25]))
def test_the_regions_are_those_of_the_per_region_maximum(distance, open_clearance):
    """A region is material when no node of it is open_clearance from the walls: the same
    regions as when its maximum distance was taken (NaN nodes included)."""
    from emc.perceptor.distance_field import _regions
    field = DistanceField((0.0, 0.0), 0.05, distance)
    material, inside = _regions(field, open_clearance)
    old_material, old_inside = _old_regions(field, open_clearance)
    assert np.array_equal(material, old_material) and np.array_equal(inside, old_inside)
