"""Every injected fault of `scenario.faults`: laser dropout, invalid beams, odometry jumps,
doors that shut during the run (never onto the robot), and temporary obstacles."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import beam_nearest, drive, fresh_scan, make_sim, pose, square_room

TICK = 0.05


def _ticks(sim, until: float):
    """Run 50 ms control ticks up to `until`; yield (time, scan or None) after each."""
    while sim.time < until - 1e-9:
        sim.run_until(sim.time + TICK)
        yield sim.time, sim.read_laser_data()


# ------------------------------------------------------------------------- laser dropout

def test_no_scan_arrives_during_a_laser_dropout():
    sim = make_sim(square_room(4.0, faults={"laser_dropout": [[0.5, 1.0], [1.5, 1.6]]}))
    assert sim.read_laser_data() is not None
    got = list(_ticks(sim, 2.0))
    stamps = [scan.timestamp for _, scan in got if scan is not None]
    for t, scan in got:
        in_span = 0.5 + 1e-6 < t < 1.0 - 1e-6 or 1.5 + 1e-6 < t < 1.6 - 1e-6
        if in_span:
            assert scan is None, t
        elif t < 0.5 - 1e-6 or 1.05 - 1e-6 < t < 1.5 - 1e-6 or t > 1.65 - 1e-6:
            assert scan is not None, t  # a new scan every 50 ms outside the spans
    assert not any(0.5 + 1e-6 < s < 1.0 - 1e-6 for s in stamps)
    assert not any(1.5 + 1e-6 < s < 1.6 - 1e-6 for s in stamps)
    assert any(1.0 - 1e-6 <= s <= 1.1 for s in stamps)  # scans come back right after
    assert any(s >= 1.95 for s in stamps)


def test_odometry_keeps_arriving_during_a_laser_dropout():
    sim = make_sim(square_room(4.0, faults={"laser_dropout": [[0.0, 1.0]]}))
    assert sim.read_laser_data() is None  # not even the first scan
    sim.run_until(0.5)
    assert sim.read_laser_data() is None
    assert sim.read_odometry_data() is not None


# ------------------------------------------------------------------------- invalid beams

def test_laser_invalid_breaks_that_fraction_of_every_scan():
    sim = make_sim(square_room(4.0, faults={"laser_invalid": 0.2}))
    broken_sets = []
    for _ in range(3):
        scan = fresh_scan(sim)
        r = scan.ranges
        broken = np.isnan(r) | np.isinf(r) | (r == 0.0)
        assert np.count_nonzero(broken) == 200
        # all four kinds of garbage appear, and the rest are good readings of the room
        assert np.isnan(r).any() and (r == np.inf).any() and (r == -np.inf).any() and (r == 0.0).any()
        good = r[~broken]
        assert np.all((good > 1.98) & (good < 2.0 * math.sqrt(2) + 0.02))
        broken_sets.append(frozenset(np.flatnonzero(broken)))
    assert len(set(broken_sets)) == 3  # different beams every scan


def test_no_invalid_beams_without_the_fault():
    scan = make_sim(square_room(4.0)).read_laser_data()
    assert np.all(np.isfinite(scan.ranges)) and np.all(scan.ranges > 0.0)


@pytest.mark.parametrize("fraction,count", [(1.0, 1000), (0.001, 1), (0.5, 500)])
def test_laser_invalid_counts(fraction, count):
    scan = make_sim(square_room(4.0, faults={"laser_invalid": fraction})).read_laser_data()
    r = scan.ranges
    assert np.count_nonzero(np.isnan(r) | np.isinf(r) | (r == 0.0)) == count


# ------------------------------------------------------------------------- odometry jump

def test_odometry_jumps_while_the_robot_stays_put():
    jump = {"t": 0.5, "dx": 0.3, "dy": -0.2, "da": 0.1}
    data = square_room(4.0, start=pose(2.0, 2.0, 0.4),
                       odometry={"drift": 0.0, "offset": pose(1.0, 2.0, 0.5)},
                       faults={"odometry_jump": [jump]})
    sim = make_sim(data)
    first = sim.read_odometry_data()
    assert (first.x, first.y, first.a) == (1.0, 2.0, 0.5)
    sim.run_until(0.45)
    before = sim.read_odometry_data()
    assert (before.x, before.y, before.a) == pytest.approx((1.0, 2.0, 0.5), abs=1e-12)
    sim.run_until(0.6)
    after = sim.read_odometry_data()
    # the reading itself jumps by (dx, dy, da)
    assert after.x - before.x == pytest.approx(0.3, abs=1e-9)
    assert after.y - before.y == pytest.approx(-0.2, abs=1e-9)
    assert after.a - before.a == pytest.approx(0.1, abs=1e-9)
    # the truth did not move
    assert sim.true_pose().as_tuple() == pytest.approx((2.0, 2.0, 0.4), abs=1e-12)
    assert sim.result()["distance_m"] == 0.0
    # and it happens once
    sim.run_until(1.5)
    later = sim.read_odometry_data()
    assert (later.x, later.y, later.a) == pytest.approx((after.x, after.y, after.a), abs=1e-12)


def test_odometry_keeps_integrating_from_the_jumped_reading():
    jump = {"t": 0.2, "dx": 0.0, "dy": 0.0, "da": math.pi / 2}
    data = square_room(8.0, start=pose(2.0, 4.0, 0.0), odometry={"drift": 0.0, "offset": pose(0.0, 0.0, 0.0)},
                       faults={"odometry_jump": [jump]})
    sim = make_sim(data)
    sim.run_until(0.3)
    drive(sim, 0.5, 0.0, 0.0, 2.0)
    drive(sim, 0.0, 0.0, 0.0, 1.0)
    moved = sim.true_pose().x - 2.0
    r = sim.read_odometry_data()
    # after a quarter-turn jump, driving forward shows up along the reading's +y
    assert r.x == pytest.approx(0.0, abs=1e-9)
    assert r.y == pytest.approx(moved, abs=1e-6)
    assert r.a == pytest.approx(math.pi / 2, abs=1e-9)


# ------------------------------------------------------------------------- doors shutting

DOORWAY = dict(extra_points=[(3.0, 0.0), (3.0, 1.5), (3.0, 2.5), (3.0, 4.0)],
               extra_walls=[[4, 5], [6, 7]], doors=[[5, 6]])


def _door_shut(sim) -> bool:
    door = np.array([[3.0, 1.5], [3.0, 2.5]])
    return any(np.array_equal(s, door) for s in sim.truth().segments)


def test_a_door_shuts_at_its_time():
    data = square_room(4.0, start=pose(1.0, 2.0, 0.0), faults={"close_door": [{"t": 1.0, "door": 0}]}, **DOORWAY)
    sim = make_sim(data)
    sim.run_until(0.9)
    scan = fresh_scan(sim)
    k = beam_nearest(scan, 0.0)
    assert not _door_shut(sim)
    assert abs(scan.ranges[k] - 3.0) <= 0.01 + 1e-5  # through the doorway to the wall
    sim.run_until(1.05)
    assert _door_shut(sim)
    scan = fresh_scan(sim)
    assert abs(scan.ranges[k] - 2.0) <= 0.01 + 1e-5  # the door
    assert sim.collisions == 0


def test_a_door_never_shuts_onto_the_robot():
    # the robot stands in the doorway at t = 1 and backs out from t = 1.5
    data = square_room(4.0, start=pose(3.0, 2.0, 0.0), faults={"close_door": [{"t": 1.0, "door": 0}]}, **DOORWAY)
    sim = make_sim(data)
    sim.run_until(1.4)
    assert not _door_shut(sim) and not sim.ended
    sim.send_base_reference(-0.5, 0.0, 0.0)
    shut_at = None
    while sim.time < 4.0:
        front = sim.footprint_world()[:, 0].max()  # where the robot is when the step shuts the door
        sim.step(0.01)
        if _door_shut(sim):
            shut_at = front
            break
        assert not sim.ended
    assert shut_at is not None  # it did shut once the robot was out
    assert shut_at < 3.0  # ... and not before the whole footprint had left the doorway
    assert shut_at > 3.0 - 0.5 * 0.01 - 1e-6  # ... at the first sub-step it could
    drive(sim, 0.0, 0.0, 0.0, 0.5)
    assert sim.collisions == 0 and not sim.ended
    scan = fresh_scan(sim)
    k = beam_nearest(scan, 0.0)
    x = sim.true_pose().x
    assert abs(scan.ranges[k] - (3.0 - x)) <= 0.01 + 1e-4


def test_a_shut_door_stays_shut_and_is_solid():
    data = square_room(4.0, start=pose(2.0, 2.0, 0.0), faults={"close_door": [{"t": 0.2, "door": 0}]}, **DOORWAY)
    sim = make_sim(data)
    drive(sim, 0.5, 0.0, 0.0, 4.0)
    assert sim.reason == "collision"
    assert sim.footprint_world()[:, 0].max() == pytest.approx(3.0, abs=0.01)


# ------------------------------------------------------------------------- temporary obstacle

def test_a_block_stands_there_from_t0_to_t1_only():
    box = [[2.5, 1.8], [2.9, 1.8], [2.9, 2.2], [2.5, 2.2]]
    data = square_room(4.0, start=pose(1.0, 2.0, 0.0), faults={"block": [{"t0": 0.5, "t1": 1.0, "polygon": box}]})
    sim = make_sim(data)
    k = None
    readings = {}
    for t, scan in _ticks(sim, 1.5):
        if scan is not None:
            k = beam_nearest(scan, 0.0) if k is None else k
            readings[round(scan.timestamp, 3)] = float(scan.ranges[k])
    for t, r in readings.items():
        if 0.5 < t < 1.0 - 1e-6:
            assert abs(r - 1.5) <= 0.01 + 1e-5, t  # the box face at x = 2.5
        elif t < 0.5 - 1e-6 or t > 1.0 + 1e-6:
            assert abs(r - 3.0) <= 0.01 + 1e-5, t  # the wall
    assert any(0.5 < t < 1.0 for t in readings) and any(t > 1.0 for t in readings)
    assert sim.collisions == 0


def test_a_block_is_solid_while_it_stands():
    box = [[2.5, 1.5], [2.9, 1.5], [2.9, 2.5], [2.5, 2.5]]
    data = square_room(4.0, start=pose(1.0, 2.0, 0.0), faults={"block": [{"t0": 0.0, "t1": 100.0, "polygon": box}]})
    sim = make_sim(data)
    drive(sim, 0.5, 0.0, 0.0, 5.0)
    assert sim.reason == "collision"
    assert sim.footprint_world()[:, 0].max() == pytest.approx(2.5, abs=0.01)


def test_a_block_does_not_appear_onto_the_robot():
    box = [[1.8, 1.8], [2.2, 1.8], [2.2, 2.2], [1.8, 2.2]]  # right where the robot stands
    data = square_room(4.0, start=pose(2.0, 2.0, 0.0), faults={"block": [{"t0": 0.2, "t1": 5.0, "polygon": box}]})
    sim = make_sim(data)
    sim.run_until(1.0)
    assert not sim.ended and sim.collisions == 0
    assert len(sim.truth().segments) == 4  # only the walls
    drive(sim, -0.5, 0.0, 0.0, 2.0)  # back away: now it may appear
    assert len(sim.truth().segments) == 8
    assert sim.collisions == 0
    scan = fresh_scan(sim)
    k = beam_nearest(scan, 0.0)
    assert abs(scan.ranges[k] - (1.8 - sim.true_pose().x)) <= 0.01 + 1e-4


def test_a_block_waits_until_the_robot_is_half_a_metre_away():
    # a box due at t = 0.5 s 0.3 m ahead of the standing robot appears only once it backs off
    box = [[5.4, -0.2 + 5.0], [5.6, -0.2 + 5.0], [5.6, 0.2 + 5.0], [5.4, 0.2 + 5.0]]
    sim = make_sim(square_room(10.0, start=pose(5.0, 5.0, 0.0),
                               faults={"block": [{"t0": 0.5, "t1": 100.0, "polygon": box}]}))
    drive(sim, 0.0, 0.0, 0.0, 1.0)
    assert not sim._block_shapes                      # 0.3 m from the footprint: not yet
    drive(sim, -0.5, 0.0, 0.0, 1.0)                   # backs off to ~0.75 m
    drive(sim, 0.0, 0.0, 0.0, 0.2)
    assert sim._block_shapes and not sim.ended
