"""The simulated laser: beam layout as the scenario asks, distances against geometry, noise
bounds, REP-117 out-of-range values, what blocks a beam (walls, shut doors, people), and
`sim.laser.cast` against a brute-force intersection."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import (beam_nearest, make_sim, pose, ray_circle, ray_segment, square_room)
from sim.laser import cast


def _room_distance(theta: float, half: float = 2.0) -> float:
    """From the centre of a square room of side 2*half, heading 0: distance to the wall at theta."""
    return half / max(abs(math.cos(theta)), abs(math.sin(theta)))


# ------------------------------------------------------------------------- layout and distances

def test_default_scan_layout_and_straight_ahead_distance():
    sim = make_sim(square_room(4.0))
    scan = sim.read_laser_data()
    assert scan is not None
    assert len(scan.ranges) == 1000
    assert scan.angle_min == -2.0 and scan.angle_max == 2.0
    assert scan.angle_increment == pytest.approx(4.0 / 999, abs=1e-15)
    assert scan.angles()[-1] == pytest.approx(2.0, abs=1e-12)
    assert scan.range_min == 0.01 and scan.range_max == 10.0
    assert scan.ranges.dtype == np.float32
    k = beam_nearest(scan, 0.0)
    assert k in (499, 500)
    noise = 0.01
    theta = scan.angles()[k]
    assert abs(scan.ranges[k] - 2.0 / math.cos(theta)) <= noise + 1e-6
    assert abs(scan.ranges[k] - 2.0) <= noise + 1e-5  # 2/cos(0.002) is 2 + 4e-6


def test_pico_scan_layout_when_the_scenario_asks_for_it():
    laser = {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}
    scan = make_sim(square_room(4.0, laser=laser)).read_laser_data()
    assert len(scan.ranges) == 1081
    assert scan.angle_min == -2.356 and scan.angle_max == 2.356
    assert scan.angle_increment == pytest.approx(4.712 / 1080, abs=1e-15)
    assert scan.angles()[0] == -2.356
    assert scan.angles()[-1] == pytest.approx(2.356, abs=1e-12)
    assert scan.angles()[540] == pytest.approx(0.0, abs=1e-12)
    assert abs(scan.ranges[540] - 2.0) <= 0.01 + 1e-6


def test_every_beam_reads_the_wall_within_noise_corners_included():
    noise = 0.01
    sim = make_sim(square_room(4.0))
    scan = sim.read_laser_data()
    expected = np.array([_room_distance(t) for t in scan.angles()])
    err = scan.ranges.astype(float) - expected
    assert np.all(np.abs(err) <= noise + 1e-6)
    # the noise is really there and uses its range, both signs
    assert err.max() > 0.5 * noise and err.min() < -0.5 * noise
    # the beams nearest the corners (bearing ±pi/4) still on the front wall read 2 / cos
    angles = scan.angles()
    for k in (int(np.flatnonzero(angles <= math.pi / 4)[-1]), int(np.flatnonzero(angles >= -math.pi / 4)[0])):
        theta = angles[k]
        assert abs(abs(theta) - math.pi / 4) < scan.angle_increment
        assert abs(scan.ranges[k] - 2.0 / math.cos(theta)) <= noise + 1e-6
        assert scan.ranges[k] > 2.8


def test_noise_free_scan_is_exact_and_turns_with_the_robot():
    sim = make_sim(square_room(4.0, start=pose(2.0, 2.0, 0.3), laser={"noise": 0.0}))
    scan = sim.read_laser_data()
    expected = np.array([_room_distance(t + 0.3) for t in scan.angles()])
    np.testing.assert_allclose(scan.ranges, expected, rtol=0, atol=1e-6)  # float32 of ~3 m


def test_off_centre_ranges_follow_the_robot_position():
    sim = make_sim(square_room(4.0, start=pose(1.0, 3.0, 0.0), laser={"noise": 0.0}))
    scan = sim.read_laser_data()
    right_wall = scan.ranges[beam_nearest(scan, 0.0)]
    left_side = scan.ranges[beam_nearest(scan, math.pi / 2)]
    theta0 = scan.angles()[beam_nearest(scan, 0.0)]
    assert right_wall == pytest.approx(3.0 / math.cos(theta0), abs=1e-6)
    theta1 = scan.angles()[beam_nearest(scan, math.pi / 2)]
    assert left_side == pytest.approx(1.0 / math.sin(theta1), abs=1e-6)


def test_out_of_range_beams_read_plus_infinity():
    scan = make_sim(square_room(4.0, laser={"range_max": 1.5})).read_laser_data()
    assert np.all(scan.ranges == np.inf)
    # part of the room in range: exactly the beams whose wall is within range_max
    scan = make_sim(square_room(4.0, laser={"range_max": 2.5, "noise": 0.0})).read_laser_data()
    expected = np.array([_room_distance(t) for t in scan.angles()])
    assert np.array_equal(scan.ranges == np.inf, expected > 2.5)
    assert np.all(np.isfinite(scan.ranges[expected <= 2.5]))
    assert 0 < np.count_nonzero(expected > 2.5) < len(expected)


def test_open_sky_reads_plus_infinity_where_nothing_is_hit():
    # the robot looks out of a room through a wide gap: walls only on three sides
    data = square_room(4.0, start=pose(2.0, 2.0, 0.0), laser={"noise": 0.0})
    data["walls"] = [[0, 1], [2, 3], [3, 0]]  # no right wall
    scan = make_sim(data).read_laser_data()
    assert scan.ranges[beam_nearest(scan, 0.0)] == np.inf
    assert np.isfinite(scan.ranges[beam_nearest(scan, math.pi / 2)])


def test_beams_closer_than_range_min_read_minus_infinity():
    # 5 cm from the wall in front, range_min 0.2: those beams report -inf (REP-117)
    scan = make_sim(square_room(4.0, start=pose(3.9, 2.0, 0.0), footprint=[[-0.05, -0.05], [0.05, -0.05],
                                                                         [0.05, 0.05], [-0.05, 0.05]],
                                laser={"range_min": 0.2, "noise": 0.0})).read_laser_data()
    k = beam_nearest(scan, 0.0)
    assert scan.ranges[k] == -np.inf
    assert np.isfinite(scan.ranges[beam_nearest(scan, math.pi / 2)])


# ------------------------------------------------------------------------- what blocks a beam

def _room_with_door() -> dict:
    """4 m room, an inner wall at x = 3 with a doorway from y 1.5 to 2.5 (door 0)."""
    return dict(extra_points=[(3.0, 0.0), (3.0, 1.5), (3.0, 2.5), (3.0, 4.0)],
                extra_walls=[[4, 5], [6, 7]], doors=[[5, 6]])


def test_a_shut_door_blocks_the_laser_and_an_open_one_does_not():
    start = pose(1.0, 2.0, 0.0)
    open_scan = make_sim(square_room(4.0, start=start, **_room_with_door())).read_laser_data()
    shut_scan = make_sim(square_room(4.0, start=start, closed_doors=[0], **_room_with_door())).read_laser_data()
    k = beam_nearest(open_scan, 0.0)
    theta = open_scan.angles()[k]
    assert abs(open_scan.ranges[k] - 3.0 / math.cos(theta)) <= 0.01 + 1e-6  # the far wall
    assert abs(shut_scan.ranges[k] - 2.0 / math.cos(theta)) <= 0.01 + 1e-6  # the door
    # beams that miss the doorway hit the inner wall either way
    j = beam_nearest(open_scan, -0.9)
    assert abs(open_scan.ranges[j] - shut_scan.ranges[j]) <= 0.02 + 1e-6
    assert open_scan.ranges[j] < 2.0 / math.cos(0.9) + 0.011


def test_a_standing_person_blocks_the_laser():
    person = {"path": [[3.0, 2.0]], "radius": 0.25}
    sim = make_sim(square_room(4.0, start=pose(1.0, 2.0, 0.0), people=[person]))
    scan = sim.read_laser_data()
    k = beam_nearest(scan, 0.0)
    theta = scan.angles()[k]
    exact = ray_circle((1.0, 2.0), theta, 3.0, 2.0, 0.25)
    assert exact == pytest.approx(1.75, abs=1e-4)
    assert abs(scan.ranges[k] - exact) <= 0.01 + 1e-6
    assert abs(scan.ranges[k] - 1.75) <= 0.01 + 1e-4
    # beams that pass beside the person reach the wall
    j = beam_nearest(scan, 0.3)
    assert scan.ranges[j] > 2.9


# ------------------------------------------------------------------------- cast vs brute force

def _brute_force(origin, heading, angle_min, increment, beams, segments, circles=()):
    out = np.full(beams, np.inf)
    for k in range(beams):
        theta = heading + angle_min + increment * k
        best = math.inf
        for a, b in segments:
            best = min(best, ray_segment(origin, theta, a, b))
        for cx, cy, r in circles:
            best = min(best, ray_circle(origin, theta, cx, cy, r))
        out[k] = best
    return out


@pytest.mark.parametrize("fov", [(-2.0, 2.0, 1000), (-math.pi, math.pi - 2 * math.pi / 720, 720),
                                 (-2.356, 2.356, 1081)])
def test_cast_agrees_with_brute_force_on_random_segments(fov):
    rng = np.random.default_rng(7)
    segments = rng.uniform(-5.0, 5.0, (40, 2, 2))
    amin, amax, beams = fov
    inc = (amax - amin) / (beams - 1)
    for _ in range(3):
        origin = tuple(rng.uniform(-3.0, 3.0, 2))
        heading = float(rng.uniform(-math.pi, math.pi))
        got = cast(origin, heading, amin, inc, beams, segments)
        want = _brute_force(origin, heading, amin, inc, beams, segments)
        assert np.array_equal(np.isinf(got), np.isinf(want))
        finite = np.isfinite(want)
        assert finite.sum() > beams // 4
        np.testing.assert_allclose(got[finite], want[finite], rtol=0, atol=1e-9)


def test_cast_covers_beams_past_plus_minus_pi():
    # a laser whose beams run from 0 to 2pi (legal: any angle_min < angle_max): the beams
    # past +pi must still see what lies there
    rng = np.random.default_rng(11)
    segments = rng.uniform(-5.0, 5.0, (30, 2, 2))
    beams = 720
    inc = 2 * math.pi / beams
    for _ in range(3):
        origin = tuple(rng.uniform(-2.0, 2.0, 2))
        heading = float(rng.uniform(-math.pi, math.pi))
        got = cast(origin, heading, 0.0, inc, beams, segments)
        want = _brute_force(origin, heading, 0.0, inc, beams, segments)
        assert np.array_equal(np.isinf(got), np.isinf(want))
        finite = np.isfinite(want)
        np.testing.assert_allclose(got[finite], want[finite], rtol=0, atol=1e-9)


def test_cast_agrees_with_brute_force_on_random_circles():
    rng = np.random.default_rng(3)
    beams = 720
    amin, inc = -math.pi, 2 * math.pi / beams
    for _ in range(3):
        origin = tuple(rng.uniform(-1.0, 1.0, 2))
        centres = rng.uniform(-4.0, 4.0, (12, 2))
        radii = rng.uniform(0.1, 0.8, 12)
        circles = np.column_stack((centres, radii))
        # the laser never starts inside a person
        circles = circles[np.hypot(*(centres - origin).T) > radii + 0.05]
        heading = float(rng.uniform(-math.pi, math.pi))
        got = cast(origin, heading, amin, inc, beams, np.zeros((0, 2, 2)), circles)
        want = _brute_force(origin, heading, amin, inc, beams, [], circles)
        assert np.array_equal(np.isinf(got), np.isinf(want))
        finite = np.isfinite(want)
        assert finite.any()
        np.testing.assert_allclose(got[finite], want[finite], rtol=0, atol=1e-9)


def test_cast_sees_a_large_near_circle_across_the_back():
    # a circle behind the robot subtends more than the part of its arc below -pi: beams on
    # the +pi side of the wrap (here up to the PICO's 2.356 rad) still hit it
    amin, amax, beams = -2.356, 2.356, 1081
    inc = (amax - amin) / (beams - 1)
    circles = np.array([[1.07 * math.cos(-3.0), 1.07 * math.sin(-3.0), 1.0]])
    got = cast((0.0, 0.0), 0.0, amin, inc, beams, np.zeros((0, 2, 2)), circles)
    want = _brute_force((0.0, 0.0), 0.0, amin, inc, beams, [], circles)
    assert np.isfinite(want).sum() > 0
    assert np.array_equal(np.isinf(got), np.isinf(want))
    finite = np.isfinite(want)
    np.testing.assert_allclose(got[finite], want[finite], rtol=0, atol=1e-9)


def test_cast_circle_hit_distance_is_exact():
    circles = np.array([[3.0, 0.0, 0.5]])
    got = cast((0.0, 0.0), 0.0, -0.2, 0.1, 5, np.zeros((0, 2, 2)), circles)
    assert got[2] == pytest.approx(2.5, abs=1e-12)  # beam 2 is at angle 0
    for k in range(5):
        theta = -0.2 + 0.1 * k
        s = 3.0 * math.sin(theta)
        want = 3.0 * math.cos(theta) - math.sqrt(0.25 - s * s) if abs(s) <= 0.5 else math.inf
        assert got[k] == pytest.approx(want, abs=1e-12) if math.isfinite(want) else got[k] == math.inf
    # both beams at ±0.2 miss (3 sin 0.2 = 0.596 > 0.5), beams at ±0.1 hit
    assert math.isinf(got[0]) and math.isinf(got[4]) and np.isfinite(got[1]) and np.isfinite(got[3])


def test_cast_nearest_of_overlapping_things_wins_and_behind_is_ignored():
    segments = np.array([[[2.0, -1.0], [2.0, 1.0]], [[5.0, -1.0], [5.0, 1.0]], [[-1.0, -1.0], [-1.0, 1.0]]])
    circles = np.array([[4.0, 0.0, 0.5]])
    got = cast((0.0, 0.0), 0.0, 0.0, 0.1, 1, segments, circles)
    assert got[0] == pytest.approx(2.0, abs=1e-12)
    got = cast((0.0, 0.0), math.pi, 0.0, 0.1, 1, segments, circles)
    assert got[0] == pytest.approx(1.0, abs=1e-12)
    got = cast((0.0, 0.0), 0.0, 0.0, 0.1, 1, segments[1:], circles)
    assert got[0] == pytest.approx(3.5, abs=1e-12)


def test_the_ground_truth_laser_points_are_where_the_valid_beams_end():
    """The truth's scan points (made when asked, not every scan) lie at each valid beam's
    range along its direction from the true pose, in the beams' order."""
    sim = make_sim(square_room(4.0))
    sim.run_until(0.5)
    truth, scan = sim.truth(), sim._laser
    ranges = scan.ranges.astype(float)
    valid = np.isfinite(ranges)
    p = truth.pose
    # the scan's ranges are float32 roundings of the ones the points were made from
    expected = np.column_stack((p.x + ranges[valid] * np.cos(p.a + scan.angles()[valid]),
                                p.y + ranges[valid] * np.sin(p.a + scan.angles()[valid])))
    assert truth.scan_points.shape == expected.shape
    assert np.abs(truth.scan_points - expected).max() < 1e-5
