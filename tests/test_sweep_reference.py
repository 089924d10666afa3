"""sweep_is_clear (emc/drive/potential_field.py) answers as it did before it looked at what
is close now only when the motion comes within the margin (the old code kept here as the
reference), for random points, twists and horizons."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from emc.drive.potential_field import SAME_SURFACE, _distance_to_box, sweep_is_clear


def _old_sweep_is_clear(points: np.ndarray, velocity: np.ndarray, turn: float, horizon: float,
                   half_x: float, half_y: float, margin: float, steps: int = 5) -> bool:
    if len(points) == 0 or horizon <= 0.0 or (not np.any(velocity) and turn == 0.0):
        return True
    reach = math.hypot(half_x, half_y) + margin + float(np.hypot(*velocity)) * horizon
    near = points[np.hypot(points[:, 0], points[:, 1]) <= reach]
    if len(near) == 0:
        return True
    closest = float(_distance_to_box(near[:, 0], near[:, 1], half_x, half_y).min())
    dt = horizon / steps
    poses = np.empty((steps, 3))
    x = y = a = 0.0
    for k in range(steps):
        # the pose after each step of the constant twist (midpoint heading: exact enough at 5 steps)
        mid = a + 0.5 * turn * dt
        x += (math.cos(mid) * velocity[0] - math.sin(mid) * velocity[1]) * dt
        y += (math.sin(mid) * velocity[0] + math.cos(mid) * velocity[1]) * dt
        a += turn * dt
        poses[k] = (x, y, a)
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    dx, dy = near[None, :, 0] - poses[:, 0, None], near[None, :, 1] - poses[:, 1, None]
    # the points as seen from each pose, and how close each comes
    each = _distance_to_box(c * dx + s * dy, -s * dx + c * dy, half_x, half_y).min(axis=0)
    later = float(each.min())
    if later >= margin:
        return True
    if later < closest - 1e-3:
        return False
    # squeezed already (a point within the margin): the motion may bring other points as close
    # only if they belong to what squeezes it (the wall it slides along), not to something else
    # (a person behind the robot while a box is at its side)
    now = _distance_to_box(near[:, 0], near[:, 1], half_x, half_y)
    enter = (now >= margin) & (each < margin)     # points the motion brings within the margin
    if not enter.any():
        return True
    inside = now < margin
    if not inside.any():
        return False
    # one surface: points chained at most SAME_SURFACE apart
    pairs = cKDTree(near).query_pairs(SAME_SURFACE, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(near), len(near)))
    _, label = connected_components(graph, directed=False)
    return bool(np.isin(label[enter], label[inside]).all())


@settings(max_examples=500, deadline=None)
@given(points=hnp.arrays(float, st.tuples(st.integers(0, 40), st.just(2)), elements=st.floats(-0.5, 0.5)),
       velocity=hnp.arrays(float, 2, elements=st.floats(-0.5, 0.5) | st.just(0.0)),
       turn=st.floats(-1.0, 1.0) | st.just(0.0), horizon=st.floats(0.0, 0.6), margin=st.floats(0.0, 0.1))
def test_the_sweep_answers_as_before(points, velocity, turn, horizon, margin):
    args = (points, velocity, turn, horizon, 0.1, 0.2, margin)
    assert sweep_is_clear(*args) == _old_sweep_is_clear(*args)
