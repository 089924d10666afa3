"""The doorway band (emc/perceptor/hospital_map.py) only picks out points: the doorways seen
shut and the points off the doorways are the same with it as without it, whatever the
band's cell, for points on, beside, near the ends of and far from the doorways."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from emc.config import load_config
from emc.perceptor.hospital_map import door_band, near_doorways, off_doorways, shut_doorways

P = load_config().perceptor
_coordinate = st.floats(-3.0, 3.0)
_doors = hnp.arrays(float, st.tuples(st.integers(1, 5), st.just(2), st.just(2)), elements=_coordinate)


def _points_about(doors: np.ndarray, data) -> np.ndarray:
    """Points along the doorways a little off their lines (as a shut door's), and anywhere."""
    k = data.draw(st.integers(0, 80))
    which = np.array(data.draw(st.lists(st.integers(0, len(doors) - 1), min_size=k, max_size=k)), dtype=int)
    along = data.draw(hnp.arrays(float, k, elements=st.floats(-0.2, 1.2)))
    off = data.draw(hnp.arrays(float, (k, 2), elements=st.floats(-0.08, 0.08)))
    on = doors[which, 0] + along[:, None] * (doors[which, 1] - doors[which, 0]) + off
    anywhere = data.draw(hnp.arrays(float, (data.draw(st.integers(0, 30)), 2), elements=st.floats(-5.0, 5.0)))
    return np.concatenate((on.reshape(-1, 2), anywhere))


@settings(max_examples=300, deadline=None)
@given(doors=_doors, cell=st.sampled_from([0.01, 0.03, P.door_band_cell, 0.2]), data=st.data())
def test_the_band_changes_no_answer(doors, cell, data):
    points = _points_about(doors, data)
    band = door_band(doors, P.door_tolerance, cell)
    assert (shut_doorways(points, doors, P.door_tolerance, P.door_min_share, P.door_bin, band)
            == shut_doorways(points, doors, P.door_tolerance, P.door_min_share, P.door_bin))
    assert np.array_equal(off_doorways(points, doors, P.door_tolerance, band),
                          off_doorways(points, doors, P.door_tolerance))


def test_the_band_leaves_out_what_is_far_from_every_doorway():
    doors = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    band = door_band(doors, P.door_tolerance, P.door_band_cell)
    points = np.array([[0.5, 0.02], [0.5, 0.5], [3.0, 0.0], [-2.0, 0.0]])
    assert near_doorways(band, points).tolist() == [True, False, False, False]
