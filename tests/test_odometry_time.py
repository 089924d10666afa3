"""Time in the perceptor: the odometry history (emc/perceptor/odometry_history.py) that puts
late and sweeping scans where they were taken, odometry jumps absorbed into the zero frame
(emc/perceptor/locate.py), and the Perceptor block doing both through the world model."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from emc.config import load_config
from emc.geometry import Pose
from emc.io import LaserData, OdometryData
from emc.perceptor.locate import is_odometry_jump, locate, rebased_zero
from emc.perceptor.odometry_history import OdometryHistory, deskewed_points
from emc.perceptor.proximity import beam_trig, scan_points
from emc.perceptor.perceptor import Perceptor
from emc.world_model import Mode, Twist, WorldModel

CONFIG = load_config()
BEAMS = 541
WALL_RANGE = 0.4     # m: within the proximity radius all round
ANGLES = np.linspace(-2.0, 2.0, BEAMS)


def _history(samples) -> OdometryHistory:
    h = OdometryHistory(span=1.0, extrapolate=0.1)
    for t, x, y, a in samples:
        h.add(t, Pose(x, y, a))
    return h


def test_poses_between_readings_are_interpolated_and_the_heading_unwrapped():
    h = _history([(0.0, 0.0, 0.0, 3.1), (0.1, 1.0, 0.0, -3.1)])   # turned 0.083 rad through +-pi
    p = h.pose_at(0.05)
    assert p.x == pytest.approx(0.5) and abs(abs(p.a) - math.pi) < 1e-9


def test_past_the_newest_reading_the_motion_goes_on_for_a_while_only():
    h = _history([(0.0, 0.0, 0.0, 0.0), (0.1, 0.05, 0.0, 0.1)])
    assert h.pose_at(0.15).x == pytest.approx(0.075)
    assert h.pose_at(5.0).x == pytest.approx(0.05 + 0.5 * 0.1)     # held at extrapolate = 0.1 s
    assert h.pose_at(-3.0).x == 0.0                                # before the oldest: the oldest


def test_old_readings_are_dropped_beyond_the_span():
    h = OdometryHistory(span=0.2, extrapolate=0.0)
    for k in range(100):
        h.add(0.02 * k, Pose(0.01 * k, 0.0, 0.0))
    assert h.pose_at(0.0).x == pytest.approx(0.01 * (99 - 11), abs=0.011)


def _wall_ranges(pose_at_beam: np.ndarray, wall_x: float) -> np.ndarray:
    """Ranges to the line x = wall_x (map frame) from per-beam robot poses (N, 3)."""
    heading = pose_at_beam[:, 2] + ANGLES
    return (wall_x - pose_at_beam[:, 0]) / np.cos(heading)


def test_a_turning_robot_sees_a_straight_wall_once_its_sweep_is_undone():
    turn_rate, sweep = 1.2, 0.025                      # PICO turning flat out, the Hokuyo's sweep
    times = np.linspace(0.0, sweep, BEAMS)
    poses = np.column_stack((np.zeros(BEAMS), np.zeros(BEAMS), turn_rate * times))
    front = np.abs(ANGLES) < 0.6
    ranges = _wall_ranges(poses, 2.0)[front]
    h = _history([(t, 0.0, 0.0, turn_rate * t) for t in np.linspace(-0.1, 0.1, 11)])
    fixed = deskewed_points(ranges, ANGLES[front], times[front], h, frame_time=0.0)
    naive = np.column_stack((ranges * np.cos(ANGLES[front]), ranges * np.sin(ANGLES[front])))
    assert np.ptp(fixed[:, 0]) < 1e-9                   # the wall at x = 2 is straight again
    assert np.ptp(naive[:, 0]) > 0.02                   # seen naively it is skewed by centimetres


def test_a_late_scan_is_put_into_the_frame_of_the_newest_pose():
    h = _history([(0.0, 0.0, 0.0, 0.0), (0.1, 0.05, 0.0, 0.0)])     # 0.5 m/s forward
    ranges = np.full(3, 1.0)
    angles = np.array([0.0, 0.1, -0.1])
    points = deskewed_points(ranges, angles, np.zeros(3), h, frame_time=0.1)
    np.testing.assert_allclose(points[0], [0.95, 0.0], atol=1e-12)     # taken 5 cm back


def _reading(t, x, y, a):
    return OdometryData(x, y, a, timestamp=t)


def test_a_jump_is_what_the_base_cannot_drive_in_the_time():
    before = _reading(1.0, 2.0, 3.0, 0.5)
    assert not is_odometry_jump(before, _reading(1.02, 2.012, 3.005, 0.52), 0.71, 1.2, 0.05, 0.05)
    assert is_odometry_jump(before, _reading(1.02, 2.3, 3.0, 0.5), 0.71, 1.2, 0.05, 0.05)
    assert is_odometry_jump(before, _reading(1.02, 2.0, 3.0, 0.8), 0.71, 1.2, 0.05, 0.05)
    assert not is_odometry_jump(before, _reading(2.0, 2.3, 3.0, 0.8), 0.71, 1.2, 0.05, 0.05)  # a second later: driven


def test_the_rebased_zero_frame_carries_the_pose_on_through_a_jump():
    zero = Pose(5.0, -2.0, 1.0)
    before, after = _reading(1.0, 6.0, -1.0, 1.3), _reading(1.02, 6.3, -1.0, 1.6)
    motion = Pose(0.01, 0.0, 0.02)
    new_zero = rebased_zero(zero, before, after, motion)
    expected = locate(before, zero).compose(motion)
    got = locate(after, new_zero)
    assert (got.x, got.y, got.a) == pytest.approx((expected.x, expected.y, expected.a), abs=1e-12)


def _scan(t: float, time_increment: float = 0.0) -> LaserData:
    return LaserData(0.01, 10.0, -2.0, 2.0, 4.0 / (BEAMS - 1), t, np.full(BEAMS, WALL_RANGE, dtype=np.float32),
                     time_increment)


def _tick(perceptor, world, t, odom=None, scan=None):
    world.time = t
    world.odometry_is_new, world.laser_is_new = odom is not None, scan is not None
    if odom is not None:
        world.odometry = odom
    if scan is not None:
        world.laser = scan
    perceptor.step(world)


def test_the_perceptor_does_not_believe_an_odometry_jump():
    perceptor, world = Perceptor(CONFIG), WorldModel()
    world.perceptor_mode = Mode.MODE_EXECUTE
    world.command = Twist(0.5, 0.0, 0.0)
    jump = Pose(0.3, 0.0, 0.3)                            # the reading jumps 0.3 m and 0.3 rad at k = 10
    for k in range(20):                                   # driving at 0.5 m/s, readings at 50 Hz
        t = 0.02 * k
        true = Pose(10.0 + 0.5 * t, 0.0, 0.0)
        read = jump.compose(true) if k >= 10 else true
        _tick(perceptor, world, t, odom=_reading(t, read.x, read.y, read.a))
    assert world.odometry_jumps == 1
    assert world.pose.x == pytest.approx(0.5 * 0.38, abs=1e-9)
    assert world.pose.y == pytest.approx(0.0, abs=1e-9) and world.pose.a == pytest.approx(0.0, abs=1e-9)


def test_points_without_a_new_scan_follow_the_robot_and_age():
    perceptor, world = Perceptor(CONFIG), WorldModel()
    world.perceptor_mode = Mode.MODE_EXECUTE
    _tick(perceptor, world, 0.0, odom=_reading(0.0, 0.0, 0.0, 0.0), scan=_scan(0.0))
    ahead = world.proximity[np.argmin(np.abs(np.arctan2(world.proximity[:, 1], world.proximity[:, 0])))]
    for k in range(1, 6):                                 # 0.1 s on at 0.5 m/s, the laser silent
        _tick(perceptor, world, 0.02 * k, odom=_reading(0.02 * k, 0.01 * k, 0.0, 0.0))
    nearest = world.proximity[np.argmin(np.linalg.norm(world.proximity - (ahead - [0.05, 0.0]), axis=1))]
    np.testing.assert_allclose(nearest, ahead - [0.05, 0.0], atol=1e-9)
    assert world.scan_age == pytest.approx(0.1)


def test_a_scan_read_late_is_placed_where_it_was_taken():
    perceptor, world = Perceptor(CONFIG), WorldModel()
    world.perceptor_mode = Mode.MODE_EXECUTE
    for k in range(6):
        _tick(perceptor, world, 0.02 * k, odom=_reading(0.02 * k, 0.01 * k, 0.0, 0.0))
    _tick(perceptor, world, 0.1, scan=_scan(0.04))          # taken at 0.04 (x = 0.02), read at 0.1 (x = 0.05)
    front = world.proximity[np.argmin(np.abs(np.arctan2(world.proximity[:, 1], world.proximity[:, 0])))]
    assert front[0] == pytest.approx(WALL_RANGE - 0.03, abs=0.01) and world.scan_age == pytest.approx(0.06)


_stamp_steps = st.lists(st.floats(1e-4, 0.2), min_size=1, max_size=30)
_coordinates = st.floats(-50.0, 50.0)
_headings = st.floats(-10.0, 10.0)


@settings(max_examples=300, deadline=None)
@given(steps=_stamp_steps, data=st.data(), span=st.floats(0.05, 2.0), extrapolate=st.floats(0.0, 0.3),
       ask=st.floats(-0.5, 7.0) | st.just(float("nan")))
def test_the_scalar_pose_is_bit_for_bit_the_array_one(steps, data, span, extrapolate, ask):
    """`xya_at` (scalar arithmetic, for a scan taken at one instant) gives exactly the bits of
    `poses_at` (numpy) at any time, between, before and past the readings."""
    h = OdometryHistory(span=span, extrapolate=extrapolate)
    t = 0.0
    for step in steps:
        t += step
        h.add(t, Pose(data.draw(_coordinates), data.draw(_coordinates), data.draw(_headings)))
    t_ask = ask if math.isnan(ask) else ask * t / 6.0
    for when in (t_ask, h._samples[0][0], h._samples[-1][0]):
        expected = h.poses_at(np.array([when]))[0]
        got = np.array(h.xya_at(when))
        assert got.tobytes() == expected.tobytes()


@settings(max_examples=100, deadline=None)
@given(beams=st.integers(2, 1100), angle_min=st.floats(-3.2, 0.0), increment=st.floats(1e-4, 0.01),
       data=st.data())
def test_scan_points_from_the_kept_beam_trig_are_the_bits_of_cos_and_sin_of_the_valid_beams(beams, angle_min,
                                                                                          increment, data):
    ranges = data.draw(hnp.arrays(np.float32, beams, elements=st.floats(0.0, 12.0, width=32)
                                  | st.sampled_from([np.inf, -np.inf, np.nan])))
    scan = LaserData(0.01, 10.0, angle_min, angle_min + increment * (beams - 1), increment, 0.0, ranges)
    r = ranges.astype(float)
    valid = np.isfinite(r) & (r >= scan.range_min) & (r <= scan.range_max)
    a = scan.angles()[valid]
    expected = np.column_stack((r[valid] * np.cos(a), r[valid] * np.sin(a)))
    assert scan_points(scan).tobytes() == expected.tobytes()
    assert scan_points(scan).tobytes() == expected.tobytes()      # from the cache
    h = _history([(0.0, 0.0, 0.0, 0.0), (0.1, 0.05, 0.01, 0.2)])
    cos, sin = beam_trig(scan)
    times = np.linspace(0.0, 0.05, int(valid.sum()))
    assert (deskewed_points(r[valid], None, times, h, 0.1, (cos[valid], sin[valid])).tobytes()
            == deskewed_points(r[valid], a, times, h, 0.1).tobytes())
