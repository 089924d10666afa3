"""The potential field's repulsion and free distance (emc/drive/potential_field.py) give, bit
for bit, what they gave before the repulsion took the unit vectors of its pushing points
only and the free distance began from the first axis's slab (the old code kept here as the
reference)."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from emc.drive.potential_field import beam_weights, footprint_clearance, free_distance, repulsion


def _old_repulsion(points, half_x, half_y, influence, gain, laser=None, cap=0.0):
    if len(points) == 0:
        return np.zeros(2)
    dist, unit = footprint_clearance(points, half_x, half_y)
    near = (dist < influence) & (dist > 1e-6)
    if not np.any(near):
        return np.zeros(2)
    magnitude = gain * (1.0 / dist[near] - 1.0 / influence)
    w = np.ones(len(magnitude)) if laser is None else beam_weights(points[near], laser, cap)
    return -(unit[near] * (magnitude * w)[:, None]).sum(axis=0) / max(1.0, math.sqrt(float(w.sum())))


def _old_free_distance(points, direction, half_x, half_y):
    if len(points) == 0:
        return math.inf
    lo = np.full(len(points), -np.inf)
    hi = np.full(len(points), np.inf)
    for axis, half in ((0, half_x), (1, half_y)):
        u = direction[axis]
        p = points[:, axis]
        if abs(u) < 1e-12:
            hi = np.where(np.abs(p) <= half, hi, -np.inf)
        else:
            a, b = (p - half) / u, (p + half) / u
            lo = np.maximum(lo, np.minimum(a, b))
            hi = np.minimum(hi, np.maximum(a, b))
    ahead = (lo <= hi) & (hi >= 0.0)
    inside = ahead & (lo < 0.0)
    towards = points @ direction > 0.0
    blocking = ahead & (~inside | towards)
    return float(np.maximum(lo[blocking], 0.0).min()) if np.any(blocking) else math.inf


_coordinate = st.floats(-1.0, 1.0) | st.sampled_from([0.0, 0.1, -0.1, 0.2, -0.2, 0.13, 0.23])
_points = hnp.arrays(float, st.tuples(st.integers(0, 60), st.just(2)), elements=_coordinate)


@settings(max_examples=400, deadline=None)
@given(points=_points, laser=st.sampled_from([None, (-2.0, 2.0, 0.004)]))
def test_the_repulsion_is_bit_for_bit_the_old_one(points, laser):
    new, old = repulsion(points, 0.1, 0.2, 0.4, 0.02, laser, 0.1), _old_repulsion(points, 0.1, 0.2, 0.4, 0.02, laser, 0.1)
    assert new.tobytes() == old.tobytes()


@settings(max_examples=400, deadline=None)
@given(points=_points, bearing=st.floats(-math.pi, math.pi) | st.sampled_from([0.0, math.pi / 2, math.pi, -math.pi / 2]))
def test_the_free_distance_is_the_old_one(points, bearing):
    direction = np.array([math.cos(bearing), math.sin(bearing)])
    assert free_distance(points, direction, 0.13, 0.23) == _old_free_distance(points, direction, 0.13, 0.23)
