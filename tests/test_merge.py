"""Merge: scan walls fused into the local map (zero frame) over time. Scans are ray cast
with the simulator's `cast` (±1 cm uniform noise, fixed seeds), fitted with `fit_walls`
and merged at exact poses."""
from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest

from emc.config import load_config
from emc.geometry import Pose
from emc.io import LaserData
from emc.perceptor.merge import confirmed_indices, connections, is_confirmed, merge
from emc.perceptor.scan import fit_walls
from emc.perceptor.types import Door, LocalMap, Wall
from sim.laser import cast

CFG = load_config().merge
CORNERS = np.array([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)])
ROOM = np.array([[CORNERS[i], CORNERS[(i + 1) % 4]] for i in range(4)])
PATH = [Pose(1.0, 1.0, 0.8), Pose(1.8, 1.6, 1.6), Pose(2.6, 2.2, 2.4), Pose(3.0, 3.0, -2.6),
        Pose(2.2, 2.8, -1.2)]
DT = 0.05  # 20 Hz scans


def scan_walls(segments: np.ndarray, pose: Pose, rng: np.random.Generator, beams: int = 1000,
               angle_min: float = -2.0, angle_max: float = 2.0, noise: float = 0.01) -> list[Wall]:
    inc = (angle_max - angle_min) / (beams - 1)
    ranges = cast((pose.x, pose.y), pose.a, angle_min, inc, beams, np.asarray(segments, dtype=float))
    ranges = ranges + rng.uniform(-noise, noise, beams)
    ranges[~(ranges <= 10.0)] = np.inf
    return fit_walls(LaserData(0.01, 10.0, angle_min, angle_max, inc, 0.0, ranges.astype(np.float32)))


def run(segments, poses, seed: int = 0, local: LocalMap | None = None, t0: float = 0.0,
        config=None) -> tuple[LocalMap, float]:
    rng = np.random.default_rng(seed)
    local = LocalMap() if local is None else local
    t = t0
    for pose in poses:
        local = merge(local, scan_walls(segments, pose, rng), pose, t, config)
        t += DT
    return local, t


def line_error(w: Wall, truth: np.ndarray) -> tuple[float, float]:
    """(max distance of the wall's ends to truth's line, undirected angle in degrees)."""
    u = (truth[1] - truth[0]) / np.hypot(*(truth[1] - truth[0]))
    off = max(abs(u[0] * (p[1] - truth[0][1]) - u[1] * (p[0] - truth[0][0])) for p in (w.start, w.end))
    d = w.end - w.start
    ang = abs(math.degrees(math.atan2(u[0] * d[1] - u[1] * d[0], u @ d)))
    return off, min(ang, 180.0 - ang)


def on_line(local: LocalMap, truth, off: float = 0.05) -> list[Wall]:
    return [w for w in local.walls if line_error(w, np.asarray(truth, dtype=float))[0] <= off
            and line_error(w, np.asarray(truth, dtype=float))[1] <= 3.0]


def shared_corners(local: LocalMap) -> np.ndarray:
    """The points where two wall ends coincide (snapped corners)."""
    pts = []
    for i, ei, j, ej in connections(local, 1e-9):
        pts.append((local.walls[i].start, local.walls[i].end)[ei])
    return np.array(pts).reshape(-1, 2)


def nearest(points: np.ndarray, p) -> float:
    return float(np.min(np.hypot(*(points - np.asarray(p)).T))) if len(points) else math.inf


# ------------------------------------------------------------------------- a room along a path

def test_room_seen_from_a_path_is_its_four_walls_with_snapped_corners():
    local, _ = run(ROOM, PATH)
    assert 4 <= len(local.walls) <= 6
    long_walls = [w for w in local.walls if w.length > 1.0]
    assert len(long_walls) == 4
    for k, truth in enumerate(ROOM):
        match = on_line(local, truth)
        assert len(match) == 1, (k, match)
        off, ang = line_error(match[0], truth)
        assert off <= 0.02 and ang <= 1.0
        assert match[0].length == pytest.approx(4.0, abs=0.04)
        assert is_confirmed(match[0], CFG)
    corners = shared_corners(local)
    assert len(corners) == 4
    for c in CORNERS:
        assert nearest(corners, c) <= 0.02
    assert local.corners == [] and local.exit is None


def test_merged_walls_count_their_scans_and_points():
    rng = np.random.default_rng(4)
    pose = Pose(2.0, 2.0, 0.4)
    first = scan_walls(ROOM, pose, rng)
    local = merge(LocalMap(), first, pose, 10.0)
    assert len(local.walls) == len(first)
    assert all(w.seen == 1 and w.last_seen == 10.0 for w in local.walls)
    assert not confirmed_indices(local, CFG)
    second = scan_walls(ROOM, pose, rng)
    local2 = merge(local, second, pose, 10.05)
    assert len(local2.walls) == len(first)
    assert all(w.seen == 2 and w.last_seen == 10.05 for w in local2.walls)
    assert sum(w.n_points for w in local2.walls) == (sum(w.n_points for w in first)
                                                       + sum(w.n_points for w in second))
    # the input map is not changed
    assert all(w.seen == 1 for w in local.walls)
    local3 = merge(local2, scan_walls(ROOM, pose, rng), pose, 10.1)
    assert confirmed_indices(local3, CFG) == list(range(len(local3.walls)))


def test_scan_walls_are_moved_into_the_zero_frame():
    # the same room seen from a pose far from the zero frame's origin, turned: the local map
    # holds the room where it is, not where it is relative to the robot
    shift = Pose(-3.0, 5.0, 2.0)
    room = np.array([[shift.transform_points(seg[None, 0])[0], shift.transform_points(seg[None, 1])[0]]
                     for seg in ROOM])
    poses = [shift.compose(p) for p in PATH]
    local, _ = run(room, poses)
    for truth in room:
        match = on_line(local, truth)
        assert len(match) == 1
        off, ang = line_error(match[0], truth)
        assert off <= 0.02 and ang <= 1.0


def test_a_door_between_two_collinear_walls_is_not_merged_away():
    # a 0.8 m opening in the top wall (x 1.6 to 2.4), nothing behind it
    room = np.array([[(0, 0), (4, 0)], [(4, 0), (4, 4)], [(4, 4), (2.4, 4)], [(1.6, 4), (0, 4)],
                     [(0, 4), (0, 0)]], dtype=float)
    local, _ = run(room, PATH + PATH)
    top = on_line(local, [(0, 4), (4, 4)])
    assert len(top) == 2
    xs = sorted(sorted((w.start[0], w.end[0])) for w in top)
    assert xs[0][1] == pytest.approx(1.6, abs=0.03)
    assert xs[1][0] == pytest.approx(2.4, abs=0.03)


# ------------------------------------------------------------------------- pruning

def test_a_spurious_short_wall_seen_once_is_pruned_after_prune_after():
    board = np.array([[(1.7, 1.4), (2.3, 1.4)]])           # something that is there for one scan
    pose = Pose(2.0, 3.0, -math.pi / 2)                      # looking down at it
    rng = np.random.default_rng(2)
    local = merge(LocalMap(), scan_walls(np.concatenate((ROOM, board)), pose, rng), pose, 0.0)
    assert len(on_line(local, board[0], off=0.03)) == 1
    t = DT
    while t < CFG.prune_after - 1e-9:
        local = merge(local, scan_walls(ROOM, pose, rng), pose, t)
        t += DT
        assert len(on_line(local, board[0], off=0.03)) == 1, t   # not yet
    for _ in range(3):
        local = merge(local, scan_walls(ROOM, pose, rng), pose, t)
        t += DT
    assert on_line(local, board[0], off=0.03) == []
    # the room walls it was seen with are confirmed and stay
    assert len([w for w in local.walls if w.length > 1.0]) == 3
    assert all(is_confirmed(w, CFG) for w in local.walls)


def test_confirmed_walls_stay_when_no_longer_seen():
    local, t = run(ROOM, [PATH[0]] * 4)
    before = len(local.walls)
    assert before >= 3
    for _ in range(int(3 * CFG.prune_after / DT)):
        local = merge(local, [], PATH[0], t)
        t += DT
    assert len(local.walls) == before


def test_prune_after_is_configurable():
    pose = Pose(2.0, 2.0, 0.0)
    rng = np.random.default_rng(0)
    local = merge(LocalMap(), scan_walls(ROOM, pose, rng), pose, 0.0)
    quick = dataclasses.replace(CFG, prune_after=0.2)
    assert merge(local, [], pose, 0.15, quick).walls != []
    assert merge(local, [], pose, 0.25, quick).walls == []
    assert merge(local, [], pose, 0.25).walls != []


# ------------------------------------------------------------------------- stability

def test_laser_noise_does_not_move_a_confirmed_corner():
    pose = Pose(1.5, 1.5, math.pi / 4)     # sees the corners (4, 0), (4, 4), (0, 4)
    rng = np.random.default_rng(7)
    local, t = LocalMap(), 0.0
    history = []
    for k in range(50):
        local = merge(local, scan_walls(ROOM, pose, rng), pose, t)
        t += DT
        if k >= CFG.confirm_scans - 1:
            corners = shared_corners(local)
            history.append([corners[np.argmin(np.hypot(*(corners - c).T))] for c in CORNERS[1:]])
    history = np.array(history)             # (scans, 3 corners, 2)
    assert len(local.walls) == 4
    for c, track in zip(CORNERS[1:], history.transpose(1, 0, 2)):
        assert np.max(np.hypot(*(track - track[0]).T)) <= 0.01
        assert np.max(np.hypot(*(track - c).T)) <= 0.02


def test_a_well_seen_wall_moves_little_for_one_offset_scan():
    pose = Pose(2.0, 2.0, 0.0)
    local, t = run(ROOM, [pose] * 30, seed=3)
    right = on_line(local, ROOM[1])[0]
    # one scan from a pose 5 cm off (as after an odometry glitch): the wall moves < 1 cm
    rng = np.random.default_rng(9)
    walls = scan_walls(ROOM, Pose(2.05, 2.0, 0.0), rng)
    after = merge(local, walls, pose, t)
    moved = on_line(after, ROOM[1], off=0.1)
    assert len(moved) == 1
    shift = abs(0.5 * (moved[0].start[0] + moved[0].end[0]) - 0.5 * (right.start[0] + right.end[0]))
    assert 0.0005 < shift < 0.01


# ------------------------------------------------------------------------- joining

def test_a_wall_split_by_a_box_is_joined_when_the_box_is_gone():
    box = np.array([(1.8, 2.4), (2.2, 2.4), (2.2, 2.8), (1.8, 2.8)])
    box_segs = np.array([[box[i], box[(i + 1) % 4]] for i in range(4)])
    pose = Pose(2.0, 1.0, math.pi / 2)      # facing the top wall, the box in between
    top = ROOM[2]
    local, t = run(np.concatenate((ROOM, box_segs)), [pose] * 6, seed=1)
    pieces = on_line(local, top)
    assert len(pieces) == 2                  # the box's shadow splits the top wall
    gap = sorted(sorted((w.start[0], w.end[0])) for w in pieces)
    assert gap[0][1] < 1.8 and gap[1][0] > 2.2
    local, t = run(ROOM, [pose] * 3, seed=2, local=local, t0=t)
    whole = on_line(local, top)
    assert len(whole) == 1
    xs = sorted((whole[0].start[0], whole[0].end[0]))
    assert xs[0] < 1.0 and xs[1] > 3.0       # one wall across where the shadow was
    off, ang = line_error(whole[0], top)
    assert off <= 0.02 and ang <= 1.0
    assert whole[0].seen >= 6


def test_collinear_map_walls_overlapping_or_near_are_joined():
    # two map walls on one line, 10 cm apart (less than max_gap), with a third far off it
    local = LocalMap(walls=[
        Wall(np.array([0.0, 0.0]), np.array([1.0, 0.0]), 100, seen=5, last_seen=0.0),
        Wall(np.array([1.1, 0.005]), np.array([2.0, 0.005]), 100, seen=5, last_seen=0.0),
        Wall(np.array([3.0, 0.0]), np.array([4.0, 0.0]), 100, seen=5, last_seen=0.0),
    ])
    out = merge(local, [], Pose(), 0.0)
    assert len(out.walls) == 2
    joined = min(out.walls, key=lambda w: w.start[0])
    assert joined.start[0] == pytest.approx(0.0, abs=1e-3) and joined.end[0] == pytest.approx(2.0, abs=1e-3)
    assert joined.n_points == 200 and joined.seen == 5
    # a scan wall bridging the gap to the third joins all of them
    bridge = [Wall(np.array([1.8, 0.0]), np.array([3.2, 0.0]), 50)]
    out = merge(out, bridge, Pose(), 0.05)
    assert len(out.walls) == 1
    assert sorted((out.walls[0].start[0], out.walls[0].end[0])) == pytest.approx([0.0, 4.0], abs=1e-3)


def test_walls_at_an_angle_or_offset_are_not_merged():
    base = Wall(np.array([0.0, 0.0]), np.array([2.0, 0.0]), 200, seen=5, last_seen=0.0)
    steep = Wall(np.array([0.5, 0.0]), np.array([0.5 + math.cos(2 * CFG.max_angle),
                                                 math.sin(2 * CFG.max_angle)]), 50)
    parallel_far = Wall(np.array([0.5, 2 * CFG.max_offset]), np.array([1.5, 2 * CFG.max_offset]), 50)
    beyond = Wall(np.array([2.0 + 2 * CFG.max_gap, 0.0]), np.array([3.0, 0.0]), 50)
    out = merge(LocalMap(walls=[base]), [steep, parallel_far, beyond], Pose(), 0.0)
    assert len(out.walls) == 4
    assert out.walls[0].seen == 5 and out.walls[0].n_points == 200
    close = Wall(np.array([0.5, 0.5 * CFG.max_offset]), np.array([2.0 + 0.5 * CFG.max_gap, 0.5 * CFG.max_offset]), 50)
    out = merge(LocalMap(walls=[base]), [close], Pose(), 0.0)
    assert len(out.walls) == 1 and out.walls[0].seen == 6 and out.walls[0].n_points == 250
    assert out.walls[0].end[0] == pytest.approx(2.0 + 0.5 * CFG.max_gap, abs=1e-3)


# ------------------------------------------------------------------------- corners

def test_close_ends_snap_to_the_intersection_of_the_lines():
    a = Wall(np.array([0.0, 0.0]), np.array([2.0, 0.03]), 200, seen=5)
    b = Wall(np.array([2.05, 0.1]), np.array([2.0, 2.0]), 200, seen=5)
    out = merge(LocalMap(walls=[a, b]), [], Pose(), 0.0)
    wa, wb = out.walls
    assert np.array_equal(wa.end, wb.start)
    # the corner lies on both (unchanged) lines
    for w, orig in ((wa, a), (wb, b)):
        assert line_error(w, np.array([orig.start, orig.end]))[0] < 1e-9
    assert connections(out, 1e-9) == [(0, 1, 1, 0)]
    # ends farther apart than corner_radius stay loose
    c = Wall(np.array([2.0 + 2 * CFG.corner_radius, 0.1]), np.array([2.0 + 2 * CFG.corner_radius, 2.0]), 200, seen=5)
    out = merge(LocalMap(walls=[a, c]), [], Pose(), 0.0)
    assert connections(out, CFG.corner_radius) == []


def test_parallel_close_ends_snap_to_their_midpoint():
    # a step: two parallel walls offset by more than max_offset, ends touching
    a = Wall(np.array([0.0, 0.0]), np.array([2.0, 0.0]), 200, seen=5)
    b = Wall(np.array([2.0, 0.12]), np.array([4.0, 0.12]), 200, seen=5)
    out = merge(LocalMap(walls=[a, b]), [], Pose(), 0.0)
    assert len(out.walls) == 2
    np.testing.assert_allclose(out.walls[0].end, [2.0, 0.06])
    np.testing.assert_allclose(out.walls[1].start, [2.0, 0.06])


def test_a_fresh_fragment_does_not_drag_a_confirmed_corner():
    a = Wall(np.array([0.0, 0.0]), np.array([2.0, 0.0]), 2000, seen=20)
    b = Wall(np.array([2.0, 0.0]), np.array([2.0, 2.0]), 2000, seen=20)
    frag = Wall(np.array([1.95, 0.08]), np.array([1.7, 0.4]), 10)
    out = merge(LocalMap(walls=[a, b]), [frag], Pose(), 0.0)
    assert len(out.walls) == 3
    np.testing.assert_allclose(out.walls[0].end, [2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(out.walls[1].start, [2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(out.walls[2].start, [2.0, 0.0], atol=1e-12)


def test_connections_lists_ends_within_the_radius():
    local = LocalMap(walls=[
        Wall(np.array([0.0, 0.0]), np.array([1.0, 0.0]), 10),
        Wall(np.array([1.0, 0.05]), np.array([1.0, 1.0]), 10),
        Wall(np.array([1.0, 1.0]), np.array([0.0, 1.0]), 10),
        Wall(np.array([5.0, 5.0]), np.array([6.0, 5.0]), 10),
    ])
    assert connections(local, 0.1) == [(0, 1, 1, 0), (1, 1, 2, 0)]
    assert connections(local, 0.01) == [(1, 1, 2, 0)]
    assert connections(LocalMap(), 1.0) == []


def test_doors_and_exit_are_carried_over_and_inputs_untouched():
    door = Door(np.array([0.0, 0.0]), np.array([1.0, 0.0]), True, "convex+convex")
    local = LocalMap(walls=[Wall(np.array([0.0, 0.0]), np.array([2.0, 0.0]), 200, seen=5)], doors=[door])
    snapshot = copy.deepcopy(local)
    scan = [Wall(np.array([0.5, 1.0]), np.array([1.5, 1.0]), 40)]
    out = merge(local, scan, Pose(0.0, -1.0, 0.0), 1.0)
    assert out is not local and out.doors == [door]
    assert len(out.walls) == 1 and out.walls[0].seen == 6
    assert local.walls[0].seen == snapshot.walls[0].seen
    np.testing.assert_array_equal(local.walls[0].start, snapshot.walls[0].start)
    np.testing.assert_array_equal(local.walls[0].end, snapshot.walls[0].end)
    np.testing.assert_array_equal(scan[0].start, [0.5, 1.0])
