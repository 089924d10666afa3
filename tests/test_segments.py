"""emc/segments.py: the point-to-segment distance gives, bit for bit, what it gave as the
np.clip / np.linalg.norm code it replaced (kept here as the reference)."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from emc.segments import face_bounds, faces_near, point_segment_distance


def _old_point_segment_distance(p, a, b):
    ab = b - a
    t = np.clip(((p - a) * ab).sum(axis=-1) / np.maximum((ab * ab).sum(axis=-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


_coordinate = st.floats(-20.0, 20.0) | st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5])
_points = hnp.arrays(float, st.tuples(st.integers(0, 12), st.just(2)), elements=_coordinate)


@settings(max_examples=400, deadline=None)
@given(points=_points, data=st.data())
def test_the_distance_is_bit_for_bit_the_clip_and_norm_one(points, data):
    k = data.draw(st.integers(0, 6))
    a = data.draw(hnp.arrays(float, (k, 2), elements=_coordinate))
    b = data.draw(st.sampled_from(["any", "degenerate"]))
    b = a.copy() if b == "degenerate" else data.draw(hnp.arrays(float, (k, 2), elements=_coordinate))
    # as the callers use it: points against each segment (N, K), one point against many, many against one
    for p, sa, sb in ((points[:, None, :], a[None], b[None]), (np.zeros(2), a, b),
                      (points, points[::-1], points[::-1] * 0.5)):
        new, old = point_segment_distance(p, sa, sb), _old_point_segment_distance(p, sa, sb)
        assert new.shape == old.shape and new.tobytes() == old.tobytes()


def _old_faces_near(segments, centre, radius):
    lo, hi = segments.min(axis=1), segments.max(axis=1)
    keep = np.all((lo <= np.asarray(centre) + radius) & (hi >= np.asarray(centre) - radius), axis=1)
    return segments[keep]


@settings(max_examples=300, deadline=None)
@given(segments=hnp.arrays(float, st.tuples(st.integers(0, 20), st.just(2), st.just(2)), elements=_coordinate),
       centre=st.tuples(_coordinate, _coordinate), radius=st.floats(0.0, 10.0))
def test_faces_near_keeps_what_it_kept_with_and_without_the_kept_bounds(segments, centre, radius):
    old = _old_faces_near(segments, centre, radius)
    for bounds in (None, face_bounds(segments)):
        assert np.array_equal(faces_near(segments, centre, radius, bounds), old)
