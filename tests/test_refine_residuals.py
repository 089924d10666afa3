"""refine._residuals gives, bit for bit, what it gave before its two material lookups were
made one (the old code kept here as the reference), on a map with thick walls and a
cabinet, for points in the open, on faces, inside the material and off the grid."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from emc.config import load_config
from emc.perceptor.distance_field import OUTSIDE, _in_mask, _regions, build_distance_field
from emc.perceptor.refine import _residuals

CONFIG = load_config().localize
# a room whose walls are 0.2 m thick (outer and inner outline), and a solid cabinet in it
_OUTER = [[-0.2, -0.2], [5.2, -0.2], [5.2, 4.2], [-0.2, 4.2]]
_INNER = [[0.0, 0.0], [5.0, 0.0], [5.0, 4.0], [0.0, 4.0]]
_CABINET = [[2.0, 1.5], [2.8, 1.5], [2.8, 2.1], [2.0, 2.1]]
SEGMENTS = np.array([[ring[k], ring[(k + 1) % 4]] for ring in (_OUTER, _INNER, _CABINET) for k in range(4)], dtype=float)
FIELD = build_distance_field(SEGMENTS, CONFIG.resolution, CONFIG.margin)
MATERIAL = _regions(FIELD, CONFIG.open_clearance)[0]


def _old_residuals(q, dirs, field, material, config):
    d, g = field._sample(q)
    if not material.any():
        return d, g
    inside = _in_mask(field, material, q)
    ahead = inside & (np.einsum("ij,ij->i", dirs, g) < 0.0)
    back = ahead | (~inside & _in_mask(field, material, q - config.back_face * dirs))
    if not back.any():
        return d, g
    idx = np.nonzero(back)[0]
    qb, db = q[idx], dirs[idx]
    h = 2.0 * field.resolution
    steps = h * np.arange(int(math.ceil(config.reject_distance / h)) + 1)
    ts = np.where(inside[idx], 0.0, config.back_face)[:, None] + steps[None, :]
    probe = qb[:, None, :] - ts[:, :, None] * db[:, None, :]
    within = _in_mask(field, material, probe.reshape(-1, 2)).reshape(ts.shape)
    active = within.all(axis=1)
    t = ts[np.arange(len(idx)), np.argmax(~within, axis=1)] + field.resolution
    entry = qb - t[:, None] * db
    de, ge = field._sample(entry)
    norm = np.hypot(ge[:, 0], ge[:, 1])
    n = np.where(norm[:, None] > 0.5, ge / np.maximum(norm, 1e-9)[:, None], -db)
    r = de + t * np.einsum("ij,ij->i", db, n)
    r = np.where(active, OUTSIDE, r)
    d = d.copy()
    g = g.copy()
    d[idx], g[idx] = r, n
    return d, g


def test_the_map_has_material():
    assert MATERIAL.any()


@settings(max_examples=300, deadline=None)
@given(points=hnp.arrays(float, st.tuples(st.integers(1, 60), st.just(2)), elements=st.floats(-1.0, 6.0)),
       bearing=hnp.arrays(float, 60, elements=st.floats(-math.pi, math.pi)))
def test_the_residuals_are_bit_for_bit_the_two_lookup_ones(points, bearing):
    dirs = np.column_stack((np.cos(bearing[:len(points)]), np.sin(bearing[:len(points)])))
    new, old = _residuals(points, dirs, FIELD, MATERIAL, CONFIG), _old_residuals(points, dirs, FIELD, MATERIAL, CONFIG)
    assert new[0].tobytes() == old[0].tobytes() and new[1].tobytes() == old[1].tobytes()
