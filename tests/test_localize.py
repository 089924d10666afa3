"""Localisation on the global map: the distance field, the global fit (first time, heading
unknown, clutter about), and the per-tick alignment at full speed (drift, odometry jumps,
broken beams). Scans come from the simulator on maps/hospital_2019.json unless a test builds
its own world. Tolerances are the issue's acceptance bounds."""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import CONFIG, make_sim
from emc.config import replace
from emc.geometry import Pose, wrap_angle
from emc.perceptor.localize import (OUTSIDE, DistanceField, FitResult, align, build_distance_field, global_fit,
                                    map_segments, refine)
from emc.perceptor.refine import refine_many
from emc.perceptor.proximity import scan_points
from sim.world import load_world

ROOT = Path(__file__).resolve().parent.parent
# the drive the benchmark measures is the one these tests bound: load it from there
_spec = importlib.util.spec_from_file_location("benchmarks_localize", ROOT / "benchmarks" / "localize.py")
bench = sys.modules.setdefault("benchmarks_localize", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(bench)

LOC = CONFIG.localize
PICO_LASER = {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}
POS_TOL, HEADING_TOL = 0.03, math.radians(1.0)


@pytest.fixture(scope="module")
def hospital():
    """(field, start area) of the hospital map as the robot is handed it."""
    return bench.hospital_field(CONFIG)


def errors(estimate: Pose, truth: Pose) -> tuple[float, float]:
    return math.hypot(estimate.x - truth.x, estimate.y - truth.y), abs(float(wrap_angle(estimate.a - truth.a)))


def assert_found(fit: FitResult, truth: Pose) -> None:
    pos, heading = errors(fit.pose, truth)
    assert pos < POS_TOL and heading < HEADING_TOL, (fit, truth)


def start_poses(count: int, seed: int) -> list[Pose]:
    """Poses in the 2019 start area (x 4.5-5.5, y 2-3, walls at x = 4.5 and y = 2), random
    headings, the footprint clear of the walls whatever the heading (its half-diagonal is 0.224 m)."""
    rng = np.random.default_rng(seed)
    return [Pose(float(rng.uniform(4.73, 5.35)), float(rng.uniform(2.23, 2.85)), float(rng.uniform(-math.pi, math.pi)))
            for _ in range(count)]


# ---------------------------------------------------------------------------------------------
# The distance field
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("wall_y", [0.0, 0.013])  # on the grid, and between two nodes
def test_distance_to_a_single_wall(wall_y):
    res = 0.02
    field = build_distance_field(np.array([[[0.0, wall_y], [4.0, wall_y]]]), res, 1.0)
    assert isinstance(field, DistanceField) and field.distance.dtype == np.float32
    above, below = np.array([[2.0, wall_y + 0.3]]), np.array([[2.0, wall_y - 0.3]])
    assert field.lookup(above)[0] == pytest.approx(0.3, abs=res)
    assert field.lookup(below)[0] == pytest.approx(0.3, abs=res)
    # the gradient points away from the wall, with unit length
    assert field.gradient(above)[0] == pytest.approx([0.0, 1.0], abs=0.05)
    assert field.gradient(below)[0] == pytest.approx([0.0, -1.0], abs=0.05)
    # beyond the wall's end the distance is to the end point
    assert field.lookup(np.array([[4.3, wall_y + 0.4]]))[0] == pytest.approx(0.5, abs=res)
    # outside the grid: far from everything, and flat
    outside = np.array([[-5.0, 0.0], [2.0, 50.0]])
    assert np.all(field.lookup(outside) >= OUTSIDE)
    assert np.all(field.gradient(outside) == 0.0)


def test_lookup_is_bilinear_between_nodes():
    field = build_distance_field(np.array([[[0.0, 0.0], [0.0, 3.0]]]), 0.05, 1.0)
    xs = np.linspace(0.2, 0.6, 17)
    d = field.lookup(np.column_stack((xs, np.full_like(xs, 1.5))))
    assert d == pytest.approx(xs, abs=1e-5)  # |x| is linear: interpolation is exact off the wall


def test_map_segments_are_walls_and_cabinets_not_doors(hospital):
    gmap = load_world(ROOT / "maps" / "hospital_2019.json", "hospital").map
    segs = map_segments(gmap)
    assert segs.shape == (len(gmap.walls) + sum(len(c) for c in gmap.cabinets), 2, 2)
    field, _ = hospital
    # a doorway is open: its centre is as far from the map as its half width
    door = gmap.door_segments()[4]
    centre = door.mean(axis=0)
    half = float(np.hypot(*(door[1] - door[0]))) / 2
    assert field.lookup(centre[None])[0] == pytest.approx(half, abs=0.02)
    # a cabinet's front is part of the map
    front = gmap.cabinet_front(3).mean(axis=0)
    assert field.lookup(front[None])[0] < 0.01


# ---------------------------------------------------------------------------------------------
# Global fit
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("laser", [None, PICO_LASER], ids=["sim-laser", "pico-laser"])
def test_global_fit_in_the_start_area_from_one_scan(hospital, laser):
    field, area = hospital
    for k, start in enumerate(start_poses(5, seed=11 if laser is None else 12)):
        points, truth = bench.first_scan_points(CONFIG, start, seed=k, **({"laser": laser} if laser else {}))
        fit = global_fit(points, field, area, LOC)
        assert fit.unique, (start, fit)
        assert_found(fit, truth)
        assert fit.inliers > 0.9 and fit.score < 0.02
        assert fit.runner_up_score - fit.score > LOC.unique_margin


BOX = {"polygon": [[5.3, 2.2], [5.7, 2.2], [5.7, 2.6], [5.3, 2.6]]}   # 0.4 x 0.4 m, 0.4 m from the robot


@pytest.mark.parametrize("heading", [-2.5, -1.0, 0.0, 1.2, 2.8])
def test_global_fit_with_a_box_next_to_the_robot(hospital, heading):
    field, area = hospital
    points, truth = bench.first_scan_points(CONFIG, Pose(4.9, 2.5, heading), objects=[BOX])
    fit = global_fit(points, field, area, LOC)
    assert fit.unique, fit
    assert_found(fit, truth)


@pytest.mark.parametrize("heading", [-2.5, -1.0, 0.0, 1.2, 2.8])
def test_global_fit_with_a_person_standing_next_to_the_robot(hospital, heading):
    field, area = hospital
    person = {"path": [[5.0, 2.95]], "radius": 0.2}   # standing still, 0.25 m from the robot's side
    points, truth = bench.first_scan_points(CONFIG, Pose(5.0, 2.5, heading), people=[person])
    fit = global_fit(points, field, area, LOC)
    assert fit.unique, fit
    assert_found(fit, truth)


def test_a_featureless_rectangle_is_not_unique():
    """A plain 4 x 3 m room: every pose has a twin turned by half a turn about the centre.
    The fit finds one of the two, says it is not unique, and names the other."""
    w, h = 4.0, 3.0
    data = {"points": [{"x": 0.0, "y": 0.0}, {"x": w, "y": 0.0}, {"x": w, "y": h}, {"x": 0.0, "y": h}],
            "walls": [[0, 1], [1, 2], [2, 3], [3, 0]],
            "scenario": {"start": {"x": 1.3, "y": 1.1, "a": 0.4}}}
    sim = make_sim(data)
    truth = sim.true_pose()
    field = build_distance_field(np.array([[[0, 0], [w, 0]], [[w, 0], [w, h]], [[w, h], [0, h]], [[0, h], [0, 0]]],
                                          dtype=float), LOC.resolution, LOC.margin)
    fit = global_fit(scan_points(sim.read_laser_data()), field, None, LOC)
    assert fit.unique is False
    twin = Pose(w - truth.x, h - truth.y, float(wrap_angle(truth.a + math.pi)))
    assert fit.runner_up is not None
    found = sorted([fit.pose, fit.runner_up], key=lambda p: errors(p, truth)[0])
    for pose, expected in zip(found, (truth, twin)):
        pos, heading = errors(pose, expected)
        assert pos < POS_TOL and heading < HEADING_TOL
    assert abs(fit.runner_up_score - fit.score) < 0.005


def test_whole_map_search_in_the_hallway(hospital):
    """One scan in the hallway, anywhere on the map: right, or honestly not unique (the
    hallway is a long corridor and its box and the person hide some of it)."""
    field, _ = hospital
    sure = (Pose(3.6, 1.5, 1.57), Pose(3.2, 2.5, 2.8))           # these see enough of it
    for start in (*sure, Pose(3.6, 2.0, 1.2), Pose(4.05, 2.0, 0.0)):
        points, truth = bench.first_scan_points(CONFIG, start)
        fit = global_fit(points, field, None, LOC)
        if start in sure:
            assert fit.unique, (start, fit)
        if fit.unique:
            assert_found(fit, truth)


def test_whole_map_search_from_a_full_turn(hospital):
    """Where one scan is ambiguous, the points of a full turn on the spot (expressed in the
    current robot frame by odometry) are not; the latest scan then polishes the heading the
    accumulated points carry odometry drift in."""
    from sim.simulator import Simulator
    from sim.world import parse_world
    field, _ = hospital
    start = Pose(4.0, 1.5, -0.3)
    points, _ = bench.first_scan_points(CONFIG, start)
    assert not global_fit(points, field, None, LOC).unique

    world = parse_world(bench.hospital_data(start={"x": start.x, "y": start.y, "a": start.a}), "h", "hospital")
    sim = Simulator(world, 0, realtime=False)
    odom = sim.read_odometry_data()
    scans = [(Pose(odom.x, odom.y, odom.a), scan_points(sim.read_laser_data()))]
    turned, previous, tick = 0.0, scans[0][0], 0
    while turned < 2 * math.pi:
        sim.send_base_reference(0.0, 0.0, CONFIG.robot.max_va)
        sim.clock.sleep_until(sim.time + bench.TICK)
        odom, scan = sim.read_odometry_data(), sim.read_laser_data()
        now = Pose(odom.x, odom.y, odom.a)
        turned += abs(float(wrap_angle(now.a - previous.a)))
        previous, tick = now, tick + 1
        if scan is not None:
            latest = scan_points(scan)      # seen from `previous`, the current robot frame
            if tick % 4 == 0:
                scans.append((now, latest))
    assert sim.reason is None
    accumulated = np.concatenate([at.relative_to(previous).transform_points(p) for at, p in scans])
    fit = global_fit(accumulated, field, None, LOC)
    truth = sim.true_pose()
    assert fit.unique, fit
    pos, heading = errors(fit.pose, truth)
    assert pos < POS_TOL and heading < math.radians(1.5)
    polished, share, _ = refine(latest, field, fit.pose, LOC)
    assert share > 0.8
    assert_found(FitResult(polished, 0.0, share, True, None, math.inf), truth)


def test_global_fit_without_points_is_no_answer(hospital):
    field, area = hospital
    fit = global_fit(np.zeros((0, 2)), field, area, LOC)
    assert fit.unique is False and fit.score == math.inf and fit.runner_up is None


# ---------------------------------------------------------------------------------------------
# Refine and align
# ---------------------------------------------------------------------------------------------

def test_refine_pulls_an_offset_pose_in_and_ignores_a_box(hospital):
    field, _ = hospital
    points, truth = bench.first_scan_points(CONFIG, Pose(4.9, 2.5, 0.3), objects=[BOX])
    start = Pose(truth.x + 0.12, truth.y - 0.08, truth.a + 0.05)
    pose, share, rms = refine(points, field, start, LOC)
    pos, heading = errors(pose, truth)
    assert pos < 0.005 and heading < math.radians(0.3)
    assert 0.6 < share < 0.95          # the box's points are not on the map
    assert rms < 0.01                  # the others are, to the laser's noise


@pytest.mark.parametrize("iterations", [None, 3])
def test_refine_many_is_refine_from_each_start(hospital, iterations):
    """The batch the global fit refines its candidates with steps every start together; each
    must come out exactly as alone: converged, stopped for want of points on the map, or
    still on its way (3 steps), near the truth or far off it."""
    field, _ = hospital
    points, truth = bench.first_scan_points(CONFIG, Pose(4.9, 2.5, 0.3), objects=[BOX])
    rng = np.random.default_rng(4)
    starts = [Pose(truth.x + float(dx), truth.y + float(dy), truth.a + float(da))
              for dx, dy, da in rng.normal(0.0, (0.2, 0.2, 0.2), (12, 3))] + [Pose(-20.0, 0.0, 0.0)]
    together = refine_many(points, field, starts, LOC, iterations)
    alone = [refine(points, field, start, LOC, iterations) for start in starts]
    assert [(p.as_tuple(), share, rms) for p, share, rms in together] == \
           [(p.as_tuple(), share, rms) for p, share, rms in alone]
    assert together[-1][1] == 0.0                                 # off the map: nothing to pull it
    assert (errors(together[0][0], truth)[0] < 0.01) == (iterations is None)  # converged, or on its way


def test_candidate_score_looks_only_at_faces_a_beam_can_reach_first():
    """On a big map the score ray-casts only the faces nearer than the farthest point: the
    same score and inliers as casting every face of the map, at poses all over it."""
    from emc.perceptor.global_fit import _candidate_score, _first_hits
    from sim.hospital_gen import generate_hospital
    from sim.world import parse_world
    world = parse_world(generate_hospital(3), "generated 3", "hospital")
    field = build_distance_field(map_segments(world.map), LOC.resolution, LOC.margin)
    rng = np.random.default_rng(2)
    points = rng.uniform(-4.0, 4.0, (300, 2))
    (xmin, ymin), (xmax, ymax) = field.segments.reshape(-1, 2).min(axis=0), field.segments.reshape(-1, 2).max(axis=0)
    for x, y, a in rng.uniform((xmin, ymin, -math.pi), (xmax, ymax, math.pi), (20, 3)):
        pose = Pose(float(x), float(y), float(a))
        q = pose.transform_points(points)
        d = field.lookup(q)
        r = np.hypot(points[:, 0], points[:, 1])
        through = r > _first_hits(np.array((x, y)), (q - (x, y)) / r[:, None], field.segments) + LOC.see_through
        cost = np.where(through, LOC.truncate, np.minimum(d, LOC.truncate))
        inlier = (d < LOC.inlier_distance) & ~through
        assert _candidate_score(points, field, pose, LOC) == (float(cost.mean()), float(inlier.mean()))


def test_align_keeps_the_prediction_on_a_scan_that_is_not_the_map(hospital):
    field, _ = hospital
    predicted = Pose(5.0, 2.5, 0.3)
    rng = np.random.default_rng(0)
    clutter = rng.uniform(-0.3, 0.3, (400, 2)) + (0.6, 0.0)   # a scan of nothing but a blob ahead
    pose, share, accepted, *_ = align(clutter, field, predicted, LOC)
    assert not accepted and pose == predicted and share < LOC.min_inliers


WALL_OF_BOXES = {"polygon": [[5.15, 2.1], [5.45, 2.1], [5.45, 2.9], [5.15, 2.9]]}   # 0.8 m wide, 0.25 m ahead


@pytest.mark.parametrize("heading", [0.0, 0.3])
def test_a_view_mostly_of_boxes_confirms_the_prediction_where_the_odometry_says(hospital, heading):
    """Too little of the map in view to correct the estimate (under min_inliers), but what there
    is lies where the odometry says: the alignment is not taken, and it is consistent (tracking
    is not lost for it; campaign h2019-00074 lost it wedged between two boxes, 8 mm off)."""
    field, _ = hospital
    points, truth = bench.first_scan_points(CONFIG, Pose(4.9, 2.5, heading), objects=[WALL_OF_BOXES])
    points = points[:: CONFIG.perceptor.align_beam_stride]
    at_truth = align(points, field, truth, LOC)
    assert not at_truth.accepted and LOC.confirm_inliers <= at_truth.inliers < LOC.min_inliers
    assert at_truth.consistent and at_truth.pose == truth
    for off in (Pose(0.3, 0.0, 0.0), Pose(0.0, 0.25, 0.1)):   # a real error of the estimate
        knocked = Pose(truth.x + off.x, truth.y + off.y, truth.a + off.a)
        result = align(points, field, knocked, LOC)
        assert not result.accepted and not result.consistent, (off, result)


def test_align_refuses_an_implausibly_large_correction(hospital):
    field, _ = hospital
    points, truth = bench.first_scan_points(CONFIG, Pose(5.0, 2.5, 0.3))
    far = Pose(truth.x + 0.35, truth.y + 0.3, truth.a)  # 0.46 m off: beyond max_jump
    config = replace(CONFIG, "localize", align_iterations=20).localize
    pose, _, accepted, *_ = align(points, field, far, config)
    assert not accepted and pose == far
    near = Pose(truth.x + 0.05, truth.y - 0.04, truth.a + 0.03)
    pose, share, accepted, *_ = align(points, field, near, LOC)
    assert accepted and share > 0.9
    pos, heading = errors(pose, truth)
    assert pos < 0.005 and heading < math.radians(0.3)


def assert_within_bounds(track) -> None:
    assert track.reason is None and track.finished      # the whole route, no collision
    assert track.fit_unique and track.fit_error[0] < POS_TOL and track.fit_error[1] < HEADING_TOL
    s = track.summary()
    assert s["max_speed"] > 0.70 and s["max_turn_rate"] > 1.19   # really at full speed
    assert s["mean_pos_m"] <= 0.03 and s["mean_heading_rad"] <= math.radians(1.0), s
    assert s["max_pos_m"] <= 0.08 and s["max_heading_rad"] <= math.radians(3.0), s


def test_align_tracks_a_full_speed_drive_with_drift(hospital):
    field, _ = hospital
    track = bench.track_drive(CONFIG, seed=0, field=field, odometry={"drift": 0.01})
    assert_within_bounds(track)
    assert np.mean(track.accepted) > 0.95


def test_align_with_ten_percent_invalid_beams(hospital):
    field, _ = hospital
    track = bench.track_drive(CONFIG, seed=1, field=field, odometry={"drift": 0.01},
                              faults={"laser_invalid": 0.1})
    assert_within_bounds(track)


@pytest.mark.parametrize("t", [4.0, 9.5], ids=["at-the-door", "in-the-hallway"])
def test_align_recovers_from_an_odometry_jump(hospital, t):
    field, _ = hospital
    jump = {"t": t, "dx": 0.2, "dy": -0.15, "da": 0.1}
    track = bench.track_drive(CONFIG, seed=2, field=field, odometry={"drift": 0.01}, faults={"odometry_jump": [jump]})
    assert track.reason is None and track.finished
    times = np.array(track.times)
    predicted, estimated = np.array(track.prediction_errors), np.array(track.position_errors)
    assert predicted[times > t].max() > 0.2                       # the jump reached the prediction
    later = times >= t + 1.0
    assert estimated[later].max() < 0.05                          # recovered within 1 s
    assert estimated[times < t].max() <= 0.08
    assert np.mean(estimated) <= 0.03


# ---------------------------------------------------------------------------------------------
# Doorways in the comparison of candidates (campaign hospital 16)
# ---------------------------------------------------------------------------------------------

def test_a_start_in_a_hallway_lined_with_shut_doors_fits_uniquely_when_doorways_count():
    """Campaign hospital 16: a start area in a long hallway whose doorways are mostly shut
    (closed and request doors). At the true pose 18% of the first scan lay on shut doors and
    missed the map, so the hallway's mirror image scored within the uniqueness margin and the
    run was given up after four turns. Points on a doorway are explained (a door may be shut):
    the first scan alone now fits, uniquely, at the truth."""
    from emc.campaign.runs import RunSpec, world_of
    from emc.global_map import parse_map
    from sim.simulator import Simulator
    from sim.world import parse_world

    data, _, _, _ = world_of(RunSpec("hospital-00016", "hospital", 16))
    world = parse_world(data, "hospital-00016", "hospital")
    gmap = parse_map(world.robot_view, source="hospital-00016", challenge="hospital")
    points = scan_points(Simulator(world, 16).read_laser_data())
    field = build_distance_field(map_segments(gmap), LOC.resolution, LOC.margin)
    truth = world.scenario.start
    without = global_fit(points, field, gmap.start_area, LOC)
    assert not without.unique     # what the run met: the mirror image too close
    fit = global_fit(points, field, gmap.start_area, LOC, gmap.door_segments())
    assert fit.unique
    assert_found(fit, Pose(truth.x, truth.y, truth.a))
