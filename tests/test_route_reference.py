"""The shortcut look's helpers (emc/planner/route.py, free_roadmap.py) give what they gave
before their per-call overheads were cut (the old code kept here as the reference):
points_along with all legs' lengths at once, raster_links_clear with its sample fractions
made once per count and its requirements broadcast, straight_reach asking for the links in
order and stopping at the first blocked one (each link with the sample count it had among
all of them)."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from emc.free_space import Grid
from emc.planner.free_roadmap import SAMPLE_STEP, ClearanceMap, raster_links_clear
from emc.planner.roadmap import min_segment_distance
from emc.planner.route import points_along, straight_reach


def _old_points_along(start, ahead, step):
    points, legs, is_end = [], [], []
    a = np.asarray(start, dtype=float).reshape(2)
    for j, b in enumerate(np.asarray(ahead, dtype=float).reshape(-1, 2)):
        n = int(np.hypot(*(b - a)) // step)
        if n > 0:
            points.append(a + (b - a) * (np.arange(1, n + 1) / (n + 1))[:, None])
            legs += [j] * n
            is_end += [False] * n
        points.append(b[None])
        legs.append(j)
        is_end.append(True)
        a = b
    if not points:
        return np.zeros((0, 2)), np.zeros(0, dtype=int), np.zeros(0, dtype=bool)
    return np.vstack(points), np.array(legs, dtype=int), np.array(is_end, dtype=bool)


class _Grid:
    origin, resolution = (-0.5, -0.5), 0.05


class _Map:
    """A ClearanceMap's two fields that raster_links_clear reads."""
    grid = _Grid()

    def __init__(self, clear):
        self.clear = clear


def _old_raster_links_clear(cmap, a, b, need, near, end_a, end_b):
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    n = len(a)
    ok = np.ones(n, dtype=bool)
    if n == 0:
        return ok
    res = cmap.grid.resolution
    length = np.linalg.norm(b - a, axis=1)
    count = np.maximum(2, np.ceil(length / (SAMPLE_STEP * res)).astype(int) + 1)
    h, w = cmap.clear.shape
    flat_clear = cmap.clear.ravel()
    idx = np.argsort(count, kind="stable")       # one chunk: the test's links are few
    m = int(count[idx].max())
    t = np.linspace(0.0, 1.0, m)[None, :]
    px = a[idx, 0:1] + t * (b[idx, 0:1] - a[idx, 0:1])
    py = a[idx, 1:2] + t * (b[idx, 1:2] - a[idx, 1:2])
    j = np.rint((px - cmap.grid.origin[0]) / res).astype(np.intp)
    i = np.rint((py - cmap.grid.origin[1]) / res).astype(np.intp)
    inside = (i >= 0) & (i < h) & (j >= 0) & (j < w)
    got = np.where(inside, flat_clear[np.where(inside, i * w + j, 0)], 0.0)
    along = t * length[idx, None]
    req = np.broadcast_to(need[idx, None], got.shape).copy()
    head = along < near
    tail = along > length[idx, None] - near
    req = np.where(head, np.minimum(req, end_a[idx, None]), req)
    req = np.where(tail, np.minimum(req, end_b[idx, None]), req)
    ok[idx] = np.all(got >= req - 0.5 * math.sqrt(2) * res, axis=1)
    return ok


_xy = st.floats(-1.0, 3.0)


@settings(max_examples=300, deadline=None)
@given(start=hnp.arrays(float, 2, elements=_xy), ahead=hnp.arrays(float, st.tuples(st.integers(0, 6), st.just(2)),
                                                                 elements=_xy), step=st.floats(0.05, 1.0))
def test_points_along_are_the_old_ones(start, ahead, step):
    new, old = points_along(start, ahead, step), _old_points_along(start, ahead, step)
    assert all(x.tobytes() == y.tobytes() and x.dtype == y.dtype for x, y in zip(new, old))


@settings(max_examples=200, deadline=None)
@given(clear=hnp.arrays(float, (40, 40), elements=st.sampled_from([0.0, 0.1, 0.2, 0.3, 0.5])),
       ends=hnp.arrays(float, st.tuples(st.integers(1, 12), st.just(4)), elements=_xy),
       data=st.data())
def test_the_raster_links_are_the_old_ones(clear, ends, data):
    k = len(ends)
    need = data.draw(hnp.arrays(float, k, elements=st.sampled_from([0.1, 0.2, 0.25])))
    end_a = data.draw(hnp.arrays(float, k, elements=st.sampled_from([0.05, 0.1, 0.3])))
    end_b = data.draw(hnp.arrays(float, k, elements=st.sampled_from([0.05, 0.1, 0.3])))
    args = (_Map(clear), ends[:, :2], ends[:, 2:], need, 0.3, end_a, end_b)
    assert np.array_equal(raster_links_clear(*args), _old_raster_links_clear(*args))


def _old_straight_reach(cmap, here, ahead, clearance, seen):
    """route.straight_reach as it was: every link at once."""
    if len(ahead) == 0:
        return 0
    starts = np.repeat(np.asarray(here, dtype=float).reshape(1, 2), len(ahead), axis=0)
    own_here = np.full(len(ahead), min(clearance, float(cmap.at(starts[:1])[0])))
    own_end = np.minimum(cmap.at(ahead), clearance)
    clear = _old_raster_links_clear(cmap, starts, ahead, np.full(len(ahead), clearance), clearance, own_here, own_end)
    if len(seen):
        clear &= min_segment_distance(starts, ahead, seen) > clearance
    return int(np.argmin(clear)) if not clear.all() else len(clear)


@settings(max_examples=300, deadline=None)
@given(clear=hnp.arrays(np.float32, (40, 40), elements=st.sampled_from([np.float32(v) for v in (0.0, 0.2, 0.3, 0.5)])),
       here=hnp.arrays(float, 2, elements=st.floats(0.0, 1.5)),
       ahead=hnp.arrays(float, st.tuples(st.integers(0, 20), st.just(2)), elements=st.floats(-0.5, 2.5)),
       seen=hnp.arrays(float, st.tuples(st.integers(0, 3), st.just(2), st.just(2)), elements=st.floats(-0.5, 2.5)),
       clearance=st.sampled_from([0.1, 0.25]))
def test_the_straight_reach_is_the_old_one(clear, here, ahead, seen, clearance):
    cmap = ClearanceMap(Grid((-0.5, -0.5), 0.075, clear.shape), clear, np.ones(clear.shape, dtype=bool))
    assert straight_reach(cmap, here, ahead, clearance, seen) == _old_straight_reach(cmap, here, ahead, clearance, seen)
