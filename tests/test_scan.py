"""Scan: laser -> walls in the robot frame. Synthetic scans are ray cast with the
simulator's `cast` plus uniform noise of ±1 cm (fixed seed); the real PICO scans of
2019-05-07 (standing still in a room) check stability on real data."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from emc.config import load_config
from emc.geometry import Pose
from emc.io import LaserData
from emc.perceptor.scan import fit_walls, scan_to_points
from sim.laser import cast

REAL_SCANS = Path(__file__).resolve().parents[1] / "maps" / "reference" / "pico_real_scans_2019-05-07.npz"
CORNERS = np.array([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)])


def square(size: float = 4.0) -> np.ndarray:
    c = CORNERS * (size / 4.0)
    return np.array([[c[i], c[(i + 1) % 4]] for i in range(4)])


def make_scan(segments: np.ndarray, pose: Pose, *, beams: int = 1000, angle_min: float = -2.0,
              angle_max: float = 2.0, noise: float = 0.01, seed: int = 0, range_min: float = 0.01,
              range_max: float = 10.0) -> LaserData:
    inc = (angle_max - angle_min) / (beams - 1)
    ranges = cast((pose.x, pose.y), pose.a, angle_min, inc, beams, np.asarray(segments, dtype=float))
    ranges = ranges + np.random.default_rng(seed).uniform(-noise, noise, beams)
    ranges[~(ranges <= range_max)] = np.inf
    return LaserData(range_min, range_max, angle_min, angle_max, inc, 0.0, ranges.astype(np.float32))


def in_world(walls, pose: Pose) -> list[np.ndarray]:
    return [pose.transform_points(np.array([w.start, w.end])) for w in walls]


def line_error(seg: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(max distance of seg's ends to truth's line, undirected angle between them in degrees)."""
    u = (truth[1] - truth[0]) / np.hypot(*(truth[1] - truth[0]))
    off = max(abs(u[0] * (p[1] - truth[0][1]) - u[1] * (p[0] - truth[0][0])) for p in seg)
    d = seg[1] - seg[0]
    ang = abs(math.degrees(math.atan2(u[0] * d[1] - u[1] * d[0], u @ d)))
    return off, min(ang, 180.0 - ang)


def best_truth(seg: np.ndarray, truths: np.ndarray) -> tuple[int, float, float]:
    errs = [line_error(seg, t) for t in truths]
    k = min(range(len(truths)), key=lambda i: errs[i][0] + 0.01 * errs[i][1])
    return k, *errs[k]


def visible_beams(segments: np.ndarray, pose: Pose, beams: int = 1000, angle_min: float = -2.0,
                  angle_max: float = 2.0) -> np.ndarray:
    """How many beams of a noiseless scan end on each segment."""
    inc = (angle_max - angle_min) / (beams - 1)
    counts = np.zeros(len(segments), dtype=int)
    for k, seg in enumerate(segments):
        alone = cast((pose.x, pose.y), pose.a, angle_min, inc, beams, seg[None])
        full = cast((pose.x, pose.y), pose.a, angle_min, inc, beams, segments)
        counts[k] = int(np.sum(np.isfinite(alone) & (np.abs(alone - full) < 1e-9)))
    return counts


# ------------------------------------------------------------------------- a square room

def test_centre_of_square_room_gives_its_four_walls():
    pose = Pose(2.0, 2.0, math.pi / 4)  # ±2 rad sees two walls whole, two in part
    walls = fit_walls(make_scan(square(), pose))
    assert len(walls) == 4
    world = in_world(walls, pose)
    hit = set()
    for seg in world:
        k, off, ang = best_truth(seg, square())
        assert off <= 0.02 and ang <= 1.0, (seg, k, off, ang)
        hit.add(k)
    assert hit == {0, 1, 2, 3}
    ends = np.concatenate(world)
    # the three corners in view each end two walls
    for corner in CORNERS[1:]:
        assert np.sum(np.hypot(*(ends - corner).T) <= 0.03) == 2, corner
    # the two walls seen in part end where the outermost beams hit them
    right_edge = np.array((2.0 + 2.0 / math.tan(2.0 - math.pi / 4), 0.0))   # beam at -2 rad
    left_edge = np.array((0.0, 2.0 + 2.0 * math.tan(math.pi - math.pi / 4 - 2.0)))  # beam at +2 rad
    for edge in (right_edge, left_edge):
        assert np.min(np.hypot(*(ends - edge).T)) <= 0.03, edge
    assert all(w.n_points >= 50 for w in walls)
    assert sum(w.n_points for w in walls) >= 990  # nearly every beam lies on a wall


@pytest.mark.parametrize("pose", [Pose(1.0, 1.2, 0.3), Pose(3.1, 2.6, 2.4), Pose(0.6, 3.3, -1.2),
                                  Pose(2.5, 0.5, -2.9)])
def test_every_wall_in_view_found_once_and_on_its_true_line(pose):
    walls = fit_walls(make_scan(square(), pose, seed=3))
    seen = visible_beams(square(), pose)
    expected = {k for k in range(4) if seen[k] >= 20}
    found = []
    for seg in in_world(walls, pose):
        k, off, ang = best_truth(seg, square())
        assert off <= 0.02 and ang <= 1.0, (seg, k, off, ang)
        found.append(k)
    assert sorted(found) == sorted(expected)


def test_walls_run_in_beam_order_and_start_at_their_first_point():
    pose = Pose(2.0, 2.0, math.pi / 4)
    scan = make_scan(square(), pose)
    walls = fit_walls(scan)
    bearings = [math.atan2(*((w.start + w.end) / 2)[::-1]) for w in walls]
    assert bearings == sorted(bearings)
    for w in walls:
        a0, a1 = math.atan2(w.start[1], w.start[0]), math.atan2(w.end[1], w.end[0])
        assert a0 < a1  # start is at the lower beam angle (right), end at the higher
    pts = scan_to_points(scan)
    assert np.hypot(*(pts[0] - walls[0].start)) <= 0.02
    assert np.hypot(*(pts[-1] - walls[-1].end)) <= 0.02


# ------------------------------------------------------------------------- gaps

def gapped_room(behind: bool) -> np.ndarray:
    """The 4 m room with a 1 m gap (y 1.5 to 2.5) in its right wall; optionally a short
    corridor behind it (walls y = 1.5 and 2.5 to x = 6, closed at x = 6)."""
    segs = [[(0, 0), (4, 0)], [(4, 0), (4, 1.5)], [(4, 2.5), (4, 4)], [(4, 4), (0, 4)], [(0, 4), (0, 0)]]
    if behind:
        segs += [[(4, 1.5), (6, 1.5)], [(6, 1.5), (6, 2.5)], [(6, 2.5), (4, 2.5)]]
    return np.array(segs, dtype=float)


@pytest.mark.parametrize("behind", [False, True], ids=["nothing behind", "corridor behind"])
def test_a_gap_in_a_wall_splits_it_and_is_not_bridged(behind):
    pose = Pose(2.0, 2.0, 0.0)
    walls = fit_walls(make_scan(gapped_room(behind), pose))
    on_right = []
    for seg in in_world(walls, pose):
        if line_error(seg, np.array([(4.0, 0.0), (4.0, 4.0)]))[0] <= 0.05:
            on_right.append(sorted((seg[0][1], seg[1][1])))
    on_right.sort()
    assert len(on_right) == 2, on_right
    (lo0, hi0), (lo1, hi1) = on_right
    assert hi0 == pytest.approx(1.5, abs=0.03)
    assert lo1 == pytest.approx(2.5, abs=0.03)
    assert lo0 < 0.3 and hi1 > 3.7   # the pieces reach the corners (at ±45 degrees)
    if behind:  # the back of the corridor is a wall of its own, not joined to anything
        back = [s for s in in_world(walls, pose) if line_error(s, np.array([(6.0, 1.5), (6.0, 2.5)]))[0] <= 0.02]
        assert len(back) == 1


def test_two_collinear_walls_with_a_small_step_between_them_are_two_walls():
    # the same line, but a door jamb 10 cm deep between the halves: not one wall
    segs = np.array([[(4, 0), (4, 1.8)], [(4, 1.8), (4.1, 1.8)], [(4.1, 1.8), (4.1, 4)],
                     [(0, 0), (4, 0)], [(4.1, 4), (0, 4)]], dtype=float)
    pose = Pose(2.0, 2.0, 0.0)
    walls = in_world(fit_walls(make_scan(segs, pose)), pose)
    xs = sorted(float(np.mean(s[:, 0])) for s in walls if abs(s[0][0] - s[1][0]) < 0.05 and s[:, 0].mean() > 3.5)
    assert len(xs) == 2 and xs[0] == pytest.approx(4.0, abs=0.02) and xs[1] == pytest.approx(4.1, abs=0.02)


# ------------------------------------------------------------------------- invalid beams

def test_invalid_beams_are_dropped():
    pose = Pose(2.0, 2.0, math.pi / 4)
    scan = make_scan(square(), pose)
    r = scan.ranges.copy()
    r[3::11] = np.nan
    r[5::13] = np.inf
    r[7::17] = -np.inf
    r[9::19] = 0.0
    r[11::23] = 0.005      # below range_min
    r[13::29] = 25.0       # above range_max
    bad = LaserData(scan.range_min, scan.range_max, scan.angle_min, scan.angle_max, scan.angle_increment,
                    scan.timestamp, r)
    pts = scan_to_points(bad)
    assert np.all(np.isfinite(pts))
    assert len(pts) < len(r) - 200
    assert np.all(np.hypot(pts[:, 0], pts[:, 1]) <= 10.0)
    walls = fit_walls(bad)
    assert len(walls) == 4
    for w in walls:
        assert np.all(np.isfinite(w.start)) and np.all(np.isfinite(w.end))
    for seg in in_world(walls, pose):
        _, off, ang = best_truth(seg, square())
        assert off <= 0.02 and ang <= 1.0


@pytest.mark.parametrize("ranges", [np.zeros(0), np.full(1000, np.nan), np.full(1000, np.inf),
                                    np.full(1000, -np.inf), np.zeros(1000), np.full(1000, 0.001),
                                    np.array([1.0]), np.array([1.0, 1.0, 1.0])],
                         ids=["no beams", "all nan", "all inf", "all -inf", "all zero", "all too close",
                              "one beam", "three beams"])
def test_empty_or_invalid_scan_gives_no_walls(ranges):
    scan = LaserData(0.01, 10.0, -2.0, 2.0, 4.0 / 999, 0.0, ranges.astype(np.float32))
    assert fit_walls(scan) == []
    assert scan_to_points(scan).shape[1] == 2


def test_scan_points_follow_this_scans_beam_geometry():
    scan = make_scan(square(), Pose(2.0, 2.0, 0.0), noise=0.0)
    pts = scan_to_points(scan)
    # a scan whose angles start elsewhere puts the same ranges elsewhere
    shifted = dataclasses.replace(scan, angle_min=scan.angle_min + 0.5, angle_max=scan.angle_max + 0.5)
    moved = scan_to_points(shifted)
    np.testing.assert_allclose(Pose(0, 0, 0.5).transform_points(pts), moved, atol=1e-5)
    # and the walls rotate with them
    w0, w1 = fit_walls(scan), fit_walls(shifted)
    assert len(w0) == len(w1)
    for a, b in zip(w0, w1):
        assert math.remainder(b.angle - a.angle - 0.5, 2 * math.pi) == pytest.approx(0.0, abs=1e-3)


def test_pico_geometry_1081_beams_over_270_degrees():
    amin = -2.356194496154785
    pose = Pose(1.3, 2.6, 0.7)
    scan = make_scan(square(), pose, beams=1081, angle_min=amin, angle_max=-amin, seed=5,
                     range_min=0.023, range_max=60.0)
    assert scan.angle_increment == pytest.approx(0.004363323, abs=1e-8)
    walls = fit_walls(scan)
    assert len(walls) == 4
    found = set()
    for seg in in_world(walls, pose):
        k, off, ang = best_truth(seg, square())
        assert off <= 0.02 and ang <= 1.0
        found.add(k)
    assert found == {0, 1, 2, 3}


def test_config_bounds_are_used():
    base = load_config().scan
    pose = Pose(2.0, 2.0, math.pi / 4)
    scan = make_scan(square(), pose)
    assert len(fit_walls(scan, base)) == 4
    # walls need more points than any wall has: nothing
    assert fit_walls(scan, dataclasses.replace(base, min_points=2000)) == []
    # walls must be longer than the room: nothing
    assert fit_walls(scan, dataclasses.replace(base, min_length=6.0)) == []
    # a max error larger than the room: one run is one wall (the whole L of walls)
    assert len(fit_walls(scan, dataclasses.replace(base, max_error=10.0, mean_error=10.0))) == 1
    # a max error below the noise: the walls break into fragments too small to keep
    kept = sum(w.n_points for w in fit_walls(scan, dataclasses.replace(base, max_error=0.004)))
    assert kept < 0.2 * sum(w.n_points for w in fit_walls(scan, base))
    # a mean error below the noise (±1 cm uniform: 5.8 mm RMS): most points lost too
    kept = sum(w.n_points for w in fit_walls(scan, dataclasses.replace(base, mean_error=0.004)))
    assert kept < 0.5 * sum(w.n_points for w in fit_walls(scan, base))


def test_a_round_obstacle_is_not_one_straight_wall():
    # a 0.5 m radius pillar in front: a curve, split by the error bounds into short chords
    pose = Pose(2.0, 2.0, 0.0)
    inc = 4.0 / 999
    ranges = cast((2.0, 2.0), 0.0, -2.0, inc, 1000, square(), np.array([[3.0, 2.0, 0.4]]))
    ranges = ranges + np.random.default_rng(1).uniform(-0.01, 0.01, 1000)
    scan = LaserData(0.01, 10.0, -2.0, 2.0, inc, 0.0, ranges.astype(np.float32))
    walls = fit_walls(scan)
    for w in walls:
        mid = pose.transform_points(((w.start + w.end) / 2)[None])[0]
        if np.hypot(*(mid - (3.0, 2.0))) < 0.6:
            # a chord of the pillar: its ends lie on the circle, and it is short
            assert w.length < 0.45


# ------------------------------------------------------------------------- the real PICO

@pytest.fixture(scope="module")
def real_scans():
    d = np.load(REAL_SCANS)
    return [LaserData(float(d["range_min"]), float(d["range_max"]), float(d["angle_min"]),
                      float(d["angle_max"]), float(d["angle_increment"]), float(t), r)
            for t, r in zip(d["stamps"], d["ranges"])]


def _offset(w) -> float:
    n = np.array((-w.direction[1], w.direction[0]))
    return float(n @ w.start)


def test_real_pico_scans_give_stable_walls(real_scans):
    assert len(real_scans) == 243 and len(real_scans[0].ranges) == 1081
    angles, offsets, counts = [], [], []
    for scan in real_scans:
        walls = fit_walls(scan)
        counts.append(sum(w.length > 0.8 for w in walls))
        longest = max(walls, key=lambda w: w.length)
        angles.append(longest.angle)
        offsets.append(_offset(longest))
        assert 2.2 < longest.length < 2.6   # the 2.4 m wall ahead-left, the same one every scan
    # the room seen from where PICO stood: six walls longer than 0.8 m in every scan
    assert set(counts) == {6}
    angles = np.degrees(np.unwrap(angles))
    assert np.ptp(angles) < 1.0
    assert np.ptp(offsets) < 0.02


def test_real_pico_scans_show_a_right_angled_corner(real_scans):
    for scan in real_scans[::10]:
        walls = fit_walls(scan)
        longest = max(walls, key=lambda w: w.length)
        best = None
        for w in walls:
            if w is longest:
                continue
            for p in (w.start, w.end):
                for q in (longest.start, longest.end):
                    gap = float(np.hypot(*(p - q)))
                    if best is None or gap < best[0]:
                        best = (gap, w)
        gap, other = best
        assert gap < 0.05   # two walls end in one corner ...
        between = abs(math.degrees(math.remainder(other.angle - longest.angle, math.pi)))
        assert 85.0 < between <= 90.0  # ... at roughly a right angle
