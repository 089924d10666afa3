"""The same world, seed and config give the same run, bit for bit; another seed other noise."""
from __future__ import annotations

import math

import numpy as np

from conftest import make_sim, pose, square_room

WORLD = square_room(
    4.0, start=pose(1.0, 1.0, 0.3), time_limit=3.0,
    people=[{"path": [[3.0, 0.5], [3.0, 3.5]], "speed": 0.3}],
    odometry={"drift": 0.005},
    faults={"laser_invalid": 0.05, "odometry_jump": [{"t": 1.0, "dx": 0.1, "dy": 0.0, "da": 0.05}]})


def _run(seed: int):
    """A scripted drive; every scan's ranges and every odometry reading, and the result."""
    sim = make_sim(WORLD, seed=seed)
    scans, odometry = [], []
    for tick in range(80):
        sim.send_base_reference(0.3 * math.cos(tick / 10), 0.1, 0.4 * math.sin(tick / 7))
        sim.run_until(sim.time + 0.05)
        scan = sim.read_laser_data()
        if scan is not None:
            scans.append(scan.ranges.copy())
        odo = sim.read_odometry_data()
        if odo is not None:
            odometry.append((odo.x, odo.y, odo.a, odo.timestamp))
        if tick == 30:
            sim.speak("hello")
    return sim.result(), scans, odometry, sim.true_pose()


def test_same_seed_same_run():
    r1, scans1, odo1, pose1 = _run(4)
    r2, scans2, odo2, pose2 = _run(4)
    assert r1 == r2
    assert r1["reason"] == "timeout" and r1["distance_m"] > 0.3  # a real run, not a trivial one
    assert len(scans1) == len(scans2) == 59  # 0.05 .. 2.95 s: none once the run has ended at 3 s
    for a, b in zip(scans1, scans2):
        assert np.array_equal(a, b, equal_nan=True)
    assert odo1 == odo2
    assert pose1 == pose2


def test_another_seed_gives_other_noise_but_the_same_motion():
    _, scans1, odo1, pose1 = _run(4)
    _, scans2, odo2, pose2 = _run(5)
    assert pose1 == pose2  # the truth follows the commands only
    first1, first2 = scans1[0], scans2[0]
    assert not np.array_equal(first1, first2, equal_nan=True)
    ok = np.isfinite(first1) & np.isfinite(first2) & (first1 != 0) & (first2 != 0)
    diff = np.abs(first1[ok] - first2[ok])
    assert np.count_nonzero(diff > 1e-4) > 0.9 * ok.sum()  # noise on nearly every beam
    assert np.all(diff <= 0.02 + 1e-6)  # two noise draws of ±0.01 apart
    assert odo1[0][:3] != odo2[0][:3]  # the power-on offset is drawn from the seed


def test_a_fresh_simulator_does_not_share_state_with_an_earlier_one():
    a = make_sim(WORLD, seed=9).read_laser_data().ranges
    sim = make_sim(WORLD, seed=9)
    sim.run_until(1.0)
    b = make_sim(WORLD, seed=9).read_laser_data().ranges
    assert np.array_equal(a, b, equal_nan=True)
