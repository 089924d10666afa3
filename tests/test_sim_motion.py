"""The simulated base and odometry: holonomic driving in the robot frame, per-axis speed caps,
acceleration limits, odometry against the truth with and without wheel drift, the power-on
offset, "only new data" readers, and the standstill judge."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import drive, make_sim, odom_pose, pose, square_room, stop
from sim.settings import SimSettings
from emc.geometry import Pose

BIG = 20.0  # an empty room large enough that nothing is ever touched


def _big_room(x=10.0, y=10.0, a=0.0, **scenario) -> dict:
    return square_room(BIG, start=pose(x, y, a), **scenario)


# ------------------------------------------------------------------------- driving

def test_half_a_metre_per_second_for_two_seconds_drives_one_metre_along_the_heading():
    heading = 0.7
    sim = make_sim(_big_room(a=heading))
    start = sim.true_pose()
    drive(sim, 0.5, 0.0, 0.0, 2.0)
    stop(sim, 1.0)
    end = sim.true_pose()
    rel = end.relative_to(start)
    assert rel.x == pytest.approx(1.0, abs=0.02)
    assert abs(rel.y) < 1e-9 and abs(rel.a) < 1e-9
    # in the world frame: along (cos 0.7, sin 0.7)
    d = np.array((end.x - start.x, end.y - start.y))
    assert np.linalg.norm(d) == pytest.approx(1.0, abs=0.02)
    assert d @ np.array((-math.sin(heading), math.cos(heading))) == pytest.approx(0.0, abs=1e-9)
    assert d[0] > 0 and d[1] > 0
    assert sim.result()["distance_m"] == pytest.approx(float(np.linalg.norm(d)), abs=1e-3)
    assert not sim.ended


def test_sideways_and_turning_references_move_in_the_robot_frame():
    sim = make_sim(_big_room(a=math.pi / 2))
    drive(sim, 0.0, 0.4, 0.0, 1.0)  # +y of a robot facing +y is world -x
    stop(sim, 1.0)
    p = sim.true_pose()
    assert p.x == pytest.approx(10.0 - 0.4, abs=0.02)
    assert p.y == pytest.approx(10.0, abs=1e-9)
    drive(sim, 0.0, 0.0, 1.0, 1.0)
    stop(sim, 1.0)
    assert sim.true_pose().a == pytest.approx(math.pi / 2 + 1.0, abs=0.02)
    assert sim.true_pose().x == pytest.approx(p.x, abs=1e-9)


def _true_speeds(sim, ticks: int, dt: float = 0.01):
    """Per sub-step: robot-frame (vx, vy) and turn rate from the true pose differences."""
    out = []
    prev = sim.true_pose()
    for _ in range(ticks):
        sim.step(dt)
        cur = sim.true_pose()
        c, s = math.cos(prev.a), math.sin(prev.a)
        dx, dy = cur.x - prev.x, cur.y - prev.y
        out.append(((c * dx + s * dy) / dt, (-s * dx + c * dy) / dt,
                    ((cur.a - prev.a + math.pi) % (2 * math.pi) - math.pi) / dt))
        prev = cur
    return np.array(out)


@pytest.mark.parametrize("command,axis,cap", [((2.0, 0.0, 0.0), 0, 0.5), ((-2.0, 0.0, 0.0), 0, 0.5),
                                              ((0.0, 2.0, 0.0), 1, 0.5), ((0.0, -3.0, 0.0), 1, 0.5),
                                              ((0.0, 0.0, 5.0), 2, 1.2), ((0.0, 0.0, -5.0), 2, 1.2)])
def test_each_axis_is_capped(command, axis, cap):
    sim = make_sim(_big_room(a=0.3))
    sim.send_base_reference(*command)
    speeds = _true_speeds(sim, 150)
    along = speeds[:, axis]
    assert np.all(np.abs(along) <= cap + 1e-9)
    assert np.abs(along[-1]) == pytest.approx(cap, abs=1e-9)  # and it gets there
    others = np.delete(speeds, axis, axis=1)
    assert np.all(np.abs(others) < 1e-9)


def test_all_axes_capped_together_and_a_nan_command_stops():
    sim = make_sim(_big_room())
    sim.send_base_reference(9.0, -9.0, 9.0)
    assert sim.command == (0.5, -0.5, 1.2)
    speeds = _true_speeds(sim, 150)
    assert np.all(np.abs(speeds[:, :2]) <= 0.5 + 1e-9) and np.all(np.abs(speeds[:, 2]) <= 1.2 + 1e-9)
    assert np.hypot(speeds[-1, 0], speeds[-1, 1]) == pytest.approx(math.hypot(0.5, 0.5), abs=1e-9)
    sim.send_base_reference(float("nan"), 0.2, float("inf"))
    assert sim.command == (0.0, 0.2, 0.0)


def test_acceleration_is_limited():
    sim = make_sim(_big_room())
    sim.send_base_reference(0.5, 0.0, 1.2)
    start = sim.true_pose()
    sim.run_until(0.05)  # one control tick
    vx, vy, va = sim.velocity
    assert vx < 0.5 and vx == pytest.approx(1.5 * 0.05, abs=1e-9)  # max_acc_xy 1.5 m/s^2
    assert va < 1.2 and va == pytest.approx(3.0 * 0.05, abs=1e-9)  # max_acc_a 3 rad/s^2
    moved = sim.true_pose().relative_to(start).x
    assert 0 < moved < 0.5 * 0.05 / 2 + 1e-3
    # braking is limited too: from 0.5 m/s, 50 ms later still moving
    sim.run_until(1.0)
    sim.send_base_reference(0.0, 0.0, 0.0)
    sim.run_until(1.05)
    assert sim.velocity[0] == pytest.approx(0.5 - 0.075, abs=1e-9)


# ------------------------------------------------------------------------- odometry

def _rotating_drive(sim):
    drive(sim, 0.3, 0.1, 0.5, 3.0)
    stop(sim, 0.5)
    sim.run_until(sim.time + 0.05)


def test_odometry_without_drift_equals_the_truth_relative_to_the_start():
    sim = make_sim(_big_room(a=0.4, odometry={"drift": 0.0}), seed=5)
    first = sim.read_odometry_data()
    assert first is not None and first.timestamp == 0.0
    start = sim.true_pose()
    _rotating_drive(sim)
    last = sim.read_odometry_data()
    assert last is not None and last.timestamp > 3.0
    odo = odom_pose(last).relative_to(odom_pose(first))
    true = sim.true_pose().relative_to(start)
    assert true.a == pytest.approx(1.5, abs=0.05) and math.hypot(true.x, true.y) > 0.5  # it did drive
    assert odo.x == pytest.approx(true.x, abs=1e-6)
    assert odo.y == pytest.approx(true.y, abs=1e-6)
    assert odo.a == pytest.approx(true.a, abs=1e-6)


def test_odometry_tracks_the_truth_while_driving_too():
    sim = make_sim(_big_room(a=-1.0, odometry={"drift": 0.0}), seed=2)
    first = odom_pose(sim.read_odometry_data())
    start = sim.true_pose()
    sim.send_base_reference(0.4, -0.2, -0.8)
    for _ in range(40):
        sim.run_until(sim.time + 0.02)  # odometry at 50 Hz: a reading every 20 ms
        reading = sim.read_odometry_data()
        assert reading is not None and reading.timestamp == pytest.approx(sim.time, abs=1e-9)
        odo = odom_pose(reading).relative_to(first)
        true = sim.true_pose().relative_to(start)
        assert np.allclose(odo.as_tuple(), true.as_tuple(), atol=1e-6)


def test_first_odometry_reading_is_never_all_zero():
    readings = []
    for seed in range(5):
        r = make_sim(_big_room(), seed=seed).read_odometry_data()
        assert (r.x, r.y, r.a) != (0.0, 0.0, 0.0)
        assert abs(r.x) <= 5.0 and abs(r.y) <= 5.0 and -math.pi <= r.a < math.pi
        readings.append((r.x, r.y, r.a))
    assert len(set(readings)) == 5  # drawn from the seed


def test_first_odometry_reading_is_the_given_offset():
    r = make_sim(_big_room(odometry={"offset": pose(1.5, -2.0, 0.25)}), seed=3).read_odometry_data()
    assert (r.x, r.y, r.a) == (1.5, -2.0, 0.25)


def test_offset_reading_moves_in_the_offset_frame():
    # odometry drift 0, offset heading 0.5: driving 1 m forward moves the reading along 0.5 rad
    sim = make_sim(_big_room(a=2.0, odometry={"drift": 0.0, "offset": pose(1.0, 1.0, 0.5)}))
    drive(sim, 0.5, 0.0, 0.0, 2.0)
    stop(sim)
    sim.run_until(sim.time + 0.05)
    r = sim.read_odometry_data()
    dist = sim.true_pose().relative_to(Pose(10.0, 10.0, 2.0)).x
    assert r.x == pytest.approx(1.0 + dist * math.cos(0.5), abs=1e-6)
    assert r.y == pytest.approx(1.0 + dist * math.sin(0.5), abs=1e-6)
    assert r.a == pytest.approx(0.5, abs=1e-9)


def _drifted_relative(seed: int) -> tuple[Pose, Pose]:
    sim = make_sim(_big_room(a=0.4, odometry={"drift": 0.01}), seed=seed)
    first = odom_pose(sim.read_odometry_data())
    start = sim.true_pose()
    _rotating_drive(sim)
    return odom_pose(sim.read_odometry_data()).relative_to(first), sim.true_pose().relative_to(start)


def test_odometry_with_drift_departs_from_the_truth_and_depends_on_the_seed():
    odo0, true0 = _drifted_relative(0)
    odo1, true1 = _drifted_relative(1)
    assert np.allclose(true0.as_tuple(), true1.as_tuple(), atol=1e-12)  # same true drive
    err0 = math.hypot(odo0.x - true0.x, odo0.y - true0.y)
    err1 = math.hypot(odo1.x - true1.x, odo1.y - true1.y)
    assert err0 > 1e-3 and err1 > 1e-3
    assert err0 < 0.1 and err1 < 0.1  # a mismatch of at most 1 %, not nonsense
    assert math.hypot(odo0.x - odo1.x, odo0.y - odo1.y) > 1e-4


def test_readers_return_none_when_nothing_new():
    sim = make_sim(_big_room())
    assert sim.read_laser_data() is not None
    assert sim.read_odometry_data() is not None
    assert sim.read_laser_data() is None
    assert sim.read_odometry_data() is None
    sim.run_until(0.01)  # neither the 20 Hz laser nor the 50 Hz odometry is due yet
    assert sim.read_laser_data() is None
    assert sim.read_odometry_data() is None
    sim.run_until(0.02)
    odo = sim.read_odometry_data()
    assert odo is not None and odo.timestamp == pytest.approx(0.02, abs=1e-9)
    assert sim.read_laser_data() is None
    sim.run_until(0.05)
    scan = sim.read_laser_data()
    assert scan is not None and scan.timestamp == pytest.approx(0.05, abs=1e-9)
    assert sim.read_laser_data() is None
    # a reader that falls behind gets the newest reading only
    sim.run_until(0.5)
    assert sim.read_laser_data().timestamp == pytest.approx(0.5, abs=1e-9)
    assert sim.read_odometry_data().timestamp == pytest.approx(0.5, abs=1e-9)
    assert sim.read_laser_data() is None and sim.read_odometry_data() is None


# ------------------------------------------------------------------------- standstill

def test_an_idle_run_stands_still_all_the_time():
    sim = make_sim(_big_room(time_limit=2.0))
    sim.run_until(10.0)
    result = sim.result()
    assert result["reason"] == "timeout"
    assert result["max_standstill_s"] == pytest.approx(2.0, abs=0.011)
    assert result["distance_m"] == 0.0


def test_a_driving_run_barely_stands_still():
    sim = make_sim(_big_room(time_limit=2.0))
    sim.send_base_reference(0.3, 0.0, 0.0)
    sim.run_until(10.0)
    assert sim.result()["max_standstill_s"] <= 0.03  # only the first sub-steps of speeding up


def test_turning_on_the_spot_is_not_standing_still():
    sim = make_sim(_big_room(time_limit=2.0))
    sim.send_base_reference(0.0, 0.0, 0.5)
    sim.run_until(10.0)
    assert sim.result()["max_standstill_s"] <= 0.03
    assert sim.result()["distance_m"] == pytest.approx(0.0, abs=1e-9)


def test_standstill_is_the_longest_stretch():
    sim = make_sim(_big_room(time_limit=3.0))
    sim.run_until(0.5)           # 0.5 s still
    drive(sim, 0.3, 0.0, 0.0, 0.5)
    sim.send_base_reference(0.0, 0.0, 0.0)
    sim.run_until(10.0)          # braking (0.2 s), then about 1.8 s still
    longest = sim.result()["max_standstill_s"]
    assert 1.7 <= longest <= 2.0


def test_the_simulated_caps_are_the_simulators_own_whatever_the_robot_is_configured_to():
    # the Simulator takes no robot config at all: a robot asking for 2 m/s gets PICO's caps
    sim = make_sim(_big_room())
    sim.send_base_reference(2.0, -2.0, 5.0)
    assert sim.command == (0.5, -0.5, 1.2)
    speeds = _true_speeds(sim, 150)
    assert np.all(np.abs(speeds[:, :2]) <= 0.5 + 1e-9) and np.all(np.abs(speeds[:, 2]) <= 1.2 + 1e-9)
    assert speeds[-1] == pytest.approx([0.5, -0.5, 1.2], abs=1e-9)
    # and the simulator's own settings do move them
    sim = make_sim(_big_room(), settings=SimSettings(max_vx=0.3))
    sim.send_base_reference(2.0, 0.0, 0.0)
    assert sim.command == (0.3, 0.0, 0.0)


def test_the_simulators_settings_are_range_checked_naming_the_key():
    with pytest.raises(ValueError, match="sim.max_vx"):
        SimSettings(max_vx=0.0)
    with pytest.raises(ValueError, match="sim.physics_dt"):
        SimSettings(physics_dt=-0.01)
