"""proximity.remembered_walls gives, bit for bit, the points it gave when every sample's
fraction and wall were indexed one by one (the old code kept here as the reference)."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from emc.io import LaserData
from emc.perceptor.proximity import in_blind_sector, remembered_walls
from emc.segments import point_segment_distance

SCAN = LaserData(0.01, 10.0, -2.0, 2.0, 4.0 / 999, 0.0, np.ones(1000, dtype=np.float32))


def _old_remembered_walls(walls_robot, scan, radius, spacing):
    if len(walls_robot) == 0:
        return np.empty((0, 2))
    close = point_segment_distance(np.zeros(2), walls_robot[:, 0], walls_robot[:, 1]) <= radius
    a, ab = walls_robot[close, 0], walls_robot[close, 1] - walls_robot[close, 0]
    if len(a) == 0:
        return np.empty((0, 2))
    lengths = np.hypot(ab[:, 0], ab[:, 1])
    counts = np.maximum(2, np.ceil(lengths / spacing).astype(int) + 1)
    owner = np.repeat(np.arange(len(a)), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    t = (np.arange(counts.sum()) - first) / (counts[owner] - 1)
    points = a[owner] + t[:, None] * ab[owner]
    near = np.hypot(points[:, 0], points[:, 1]) <= radius
    return points[near & in_blind_sector(points, scan)]


@settings(max_examples=300, deadline=None)
@given(walls=hnp.arrays(float, st.tuples(st.integers(0, 15), st.just(2), st.just(2)),
                        elements=st.floats(-4.0, 4.0) | st.just(0.0)),
       radius=st.floats(0.1, 3.0), spacing=st.sampled_from([0.01, 0.03, 0.1, 1.0]))
def test_the_wall_points_are_the_old_ones(walls, radius, spacing):
    new, old = remembered_walls(walls, SCAN, radius, spacing), _old_remembered_walls(walls, SCAN, radius, spacing)
    assert new.shape == old.shape and new.tobytes() == old.tobytes()
