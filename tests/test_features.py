"""Identify: corners, doors and the exit, from the perceptor chain on synthetic scans.

Scans are ray cast with the simulator's `cast` from segment lists, with uniform noise of
±1 cm (fixed seeds), in the simulator's laser geometry (1000 beams over ±2 rad) and the
real PICO's (1081 beams over ±2.356 rad). To see a whole room the robot turns on the spot:
8 headings per spot, at exact poses, each scan going through the perceptor's chain
fit_walls -> merge -> identify, 50 ms apart, as the Perceptor block does.

All rooms are 5 m x 4 m around the origin (corners (±2.5, ±2)); openings are in the
bottom wall (y = -2) and their corridors run to y = -6, open at the end: out of the room
is -y.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from emc.config import load_config
from emc.geometry import Pose
from emc.io import LaserData
from emc.perceptor.features import find_corners, identify, see_through
from emc.perceptor.merge import merge
from emc.perceptor.scan import fit_walls
from emc.perceptor.types import CornerKind, Door, LocalMap
from sim.laser import cast

CFG = load_config()
SIM_LASER = {"beams": 1000, "angle_min": -2.0, "angle_max": 2.0}
PICO_LASER = {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}
LASERS = pytest.mark.parametrize("laser", [SIM_LASER, PICO_LASER], ids=["sim-laser", "pico-laser"])
NOISE = 0.01
DT = 0.05
HEADINGS = 8
OUT = np.array((0.0, -1.0))          # out of the room through the bottom wall


def chain(*points) -> list:
    """A polyline as segments."""
    return [[points[k], points[k + 1]] for k in range(len(points) - 1)]


ROOM_CORNERS = [(-2.5, -2.0), (2.5, -2.0), (2.5, 2.0), (-2.5, 2.0)]
ROOM = chain(*ROOM_CORNERS, ROOM_CORNERS[0])

# a 0.9 m gap in the bottom wall at x 0.5..1.4, a 4 m corridor behind it
GAP_A, GAP_B = np.array((0.5, -2.0)), np.array((1.4, -2.0))
GAP_CENTRE = (GAP_A + GAP_B) / 2
GAP_ROOM = chain((0.5, -6.0), (0.5, -2.0), (-2.5, -2.0), (-2.5, 2.0), (2.5, 2.0), (2.5, -2.0),
                 (1.4, -2.0), (1.4, -6.0))
# the centre of the room, then a spot in front of the gap from where both corridor walls show
GAP_SPOTS = [(0.0, 0.0), (0.95, -0.8)]

# a 1 m doorway at x -0.5..0.5, straight ahead of the room's centre
DOORWAY_ROOM = chain((-0.5, -6.0), (-0.5, -2.0), (-2.5, -2.0), (-2.5, 2.0), (2.5, 2.0), (2.5, -2.0),
                     (0.5, -2.0), (0.5, -6.0))

# a 0.9 m corridor flush with the bottom-left corner: its left wall continues the room's left wall
FLUSH_CENTRE = np.array((-2.05, -2.0))
FLUSH_ROOMS = {
    "one-wall": [[(-2.5, -6.0), (-2.5, 2.0)]] + chain((2.5, 2.0), (2.5, -2.0), (-1.6, -2.0), (-1.6, -6.0))
                + [[(2.5, 2.0), (-2.5, 2.0)]],
    "two-panels": [[(-2.5, -6.0), (-2.5, -2.0)], [(-2.5, -2.0), (-2.5, 2.0)]]
                  + chain((2.5, 2.0), (2.5, -2.0), (-1.6, -2.0), (-1.6, -6.0)) + [[(2.5, 2.0), (-2.5, 2.0)]],
}
FLUSH_SPOTS = [(0.0, 0.0), (-2.05, -0.8)]


def make_scan(segments, pose: Pose, rng: np.random.Generator, laser: dict, t: float = 0.0) -> LaserData:
    beams, amin, amax = laser["beams"], laser["angle_min"], laser["angle_max"]
    inc = (amax - amin) / (beams - 1)
    true = cast((pose.x, pose.y), pose.a, amin, inc, beams, np.asarray(segments, dtype=float))
    ranges = true + rng.uniform(-NOISE, NOISE, beams)
    ranges[~(true <= 10.0)] = np.inf                    # no return, as the simulator reports it
    return LaserData(0.01, 10.0, amin, amax, inc, t, ranges.astype(np.float32))


def corrupt(scan: LaserData, rng: np.random.Generator, share: float = 0.1) -> LaserData:
    """The scan with `share` of its beams replaced by NaN, ±inf or 0 (as the simulator's faults do)."""
    ranges = scan.ranges.copy()
    count = int(round(share * len(ranges)))
    broken = rng.choice(len(ranges), size=count, replace=False)
    ranges[broken] = rng.choice(np.array([np.nan, np.inf, -np.inf, 0.0], dtype=np.float32), size=count)
    return LaserData(scan.range_min, scan.range_max, scan.angle_min, scan.angle_max, scan.angle_increment,
                     scan.timestamp, ranges)


def perceive(segments, spots, laser: dict = SIM_LASER, seed: int = 0, a0: float = 0.0,
             headings: int = HEADINGS, invalid: float = 0.0, local: LocalMap | None = None) -> LocalMap:
    """The local map after turning on the spot at each of `spots` ((x, y), or (x, y, a0)),
    one scan every 360/headings degrees, through fit_walls -> merge -> identify."""
    rng = np.random.default_rng(seed)
    faults = np.random.default_rng(seed + 1000)
    local = LocalMap() if local is None else local
    t = 0.0
    for spot in spots:
        x, y = spot[:2]
        start = spot[2] if len(spot) > 2 else a0
        for k in range(headings):
            pose = Pose(x, y, start + 2 * math.pi * k / headings)
            scan = make_scan(segments, pose, rng, laser, t)
            if invalid:
                scan = corrupt(scan, faults, invalid)
            local = merge(local, fit_walls(scan, CFG.scan), pose, t, CFG.merge)
            local = identify(local, pose, scan.angles(), scan.ranges.astype(float), t, CFG.features)
            t += DT
    return local


def line_error(start, end, truth) -> tuple[float, float]:
    """(largest perpendicular offset of start and end from the line of `truth`, undirected
    angle between them in degrees)."""
    a, b = (np.asarray(p, dtype=float) for p in truth)
    u = (b - a) / np.hypot(*(b - a))
    off = max(abs(u[0] * (p[1] - a[1]) - u[1] * (p[0] - a[0])) for p in (start, end))
    d = np.asarray(end) - np.asarray(start)
    ang = abs(math.degrees(math.atan2(u[0] * d[1] - u[1] * d[0], u @ d)))
    return off, min(ang, 180.0 - ang)


def angle_deg(u, v) -> float:
    return abs(math.degrees(math.atan2(u[0] * v[1] - u[1] * v[0], float(np.dot(u, v)))))


def corners_of(local: LocalMap, kind: CornerKind) -> list[np.ndarray]:
    return [c.position for c in local.corners if c.kind is kind]


def near(points, target, tol: float) -> list:
    return [p for p in points if np.hypot(*(np.asarray(p) - target)) <= tol]


def open_doors(local: LocalMap) -> list[Door]:
    return [d for d in local.doors if d.is_open]


# ------------------------------------------------------------------------- walls

@LASERS
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_walls_of_a_room_seen_from_its_centre_within_2cm_and_1deg(laser, seed):
    local = perceive(ROOM, [(0.0, 0.0)], laser, seed=seed, a0=0.1 * seed)
    assert len(local.walls) == 4, [(w.start, w.end) for w in local.walls]
    matched = set()
    for wall in local.walls:
        errors = [line_error(wall.start, wall.end, truth) for truth in ROOM]
        k = min(range(4), key=lambda i: errors[i][0])
        off, ang = errors[k]
        assert off <= 0.02 and ang <= 1.0, (wall.start, wall.end, off, ang)
        matched.add(k)
        # and it spans its true wall (the ends are snapped into the corners)
        assert wall.length == pytest.approx(np.hypot(*np.subtract(*ROOM[k])), abs=0.04)
    assert matched == {0, 1, 2, 3}


# ------------------------------------------------------------------------- corners

@LASERS
@pytest.mark.parametrize("spot", [(0.0, 0.0), (1.2, 0.8), (-1.5, -1.0)])
def test_the_four_corners_of_a_closed_room_are_concave(laser, spot):
    local = perceive(ROOM, [spot], laser)
    assert len(local.corners) == 4
    assert all(c.kind is CornerKind.CONCAVE for c in local.corners), [(c.kind, c.position) for c in local.corners]
    for truth in ROOM_CORNERS:
        assert len(near([c.position for c in local.corners], truth, 0.03)) == 1, truth


@LASERS
@pytest.mark.parametrize("spot", [(0.0, 0.0), (0.0, 1.0), (0.3, -0.5)])
def test_the_jambs_of_a_doorway_with_a_corridor_are_convex(laser, spot):
    local = perceive(DOORWAY_ROOM, [spot], laser)
    convex = corners_of(local, CornerKind.CONVEX)
    assert len(convex) == 2, [(c.kind, c.position) for c in local.corners]
    for jamb in ((-0.5, -2.0), (0.5, -2.0)):
        assert len(near(convex, jamb, 0.03)) == 1, (jamb, convex)
    # the four room corners stay concave; the corridor's far ends (where the laser stopped
    # seeing it) are loose
    concave = corners_of(local, CornerKind.CONCAVE)
    assert len(concave) == 4 and all(len(near(concave, c, 0.03)) == 1 for c in ROOM_CORNERS)
    loose = corners_of(local, CornerKind.LOOSE)
    assert len(loose) == 2 and all(p[1] < -3.0 for p in loose), loose


@LASERS
def test_a_free_standing_wall_piece_has_loose_ends(laser):
    # one panel in open space, 2 m ahead of the robot
    local = perceive([[(2.0, -1.0), (2.0, 1.0)]], [(0.0, 0.0)], laser)
    assert len(local.walls) == 1
    loose = corners_of(local, CornerKind.LOOSE)
    assert len(loose) == 2 and len(local.corners) == 2
    assert near(loose, (2.0, -1.0), 0.03) and near(loose, (2.0, 1.0), 0.03)


@LASERS
def test_a_partition_standing_out_of_a_room_wall_has_a_loose_end(laser):
    # a 1.2 m partition hanging down from the top wall at x = 1; the robot is left of it
    segments = ROOM + [[(1.0, 2.0), (1.0, 0.8)]]
    local = perceive(segments, [(-0.5, -0.5)], laser)
    partition = [w for w in local.walls if line_error(w.start, w.end, [(1.0, 2.0), (1.0, 0.8)])[0] <= 0.02]
    assert len(partition) == 1
    loose = corners_of(local, CornerKind.LOOSE)
    assert len(near(loose, (1.0, 0.8), 0.03)) == 1, loose
    # where it meets the top wall it is not loose: it is joined to something
    assert not near(loose, (1.0, 2.0), 0.15), loose


def test_find_corners_on_given_walls():
    """The classification itself, on exact walls: an L seen from inside, the same L seen from
    outside, and a lone wall."""
    from emc.perceptor.types import Wall

    def wall(a, b):
        return Wall(np.array(a, dtype=float), np.array(b, dtype=float), 100)

    room_corner = [wall((0, 3), (0, 0)), wall((0, 0), (3, 0))]
    inside = find_corners(room_corner, np.array((1.0, 1.0)), CFG.features)
    outside = find_corners(room_corner, np.array((-1.0, -1.0)), CFG.features)
    joined = lambda cs: [c for c in cs if c.kind is not CornerKind.LOOSE]  # noqa: E731
    assert [c.kind for c in joined(inside)] == [CornerKind.CONCAVE]
    assert [c.kind for c in joined(outside)] == [CornerKind.CONVEX]
    np.testing.assert_allclose(joined(inside)[0].position, (0.0, 0.0))
    lone = find_corners([wall((2, -1), (2, 1))], np.zeros(2), CFG.features)
    assert sorted(c.kind.value for c in lone) == ["loose", "loose"]
    # two collinear pieces of one wall meeting end to end are no corner at all
    straight = find_corners([wall((0, 0), (1, 0)), wall((1, 0), (2, 0))], np.array((1.0, 1.0)), CFG.features)
    assert [c for c in straight if c.kind is not CornerKind.LOOSE] == []


# ------------------------------------------------------------------------- doors and the exit

def check_exit(local: LocalMap, centre, width: float, open_end: bool | None = True) -> None:
    doors = open_doors(local)
    assert len(doors) == 1, [(d.a, d.b, d.evidence, d.open_votes, d.closed_votes) for d in local.doors]
    door = doors[0]
    assert np.hypot(*(door.centre - centre)) <= 0.05, door.centre
    assert door.width == pytest.approx(width, abs=0.05)
    assert angle_deg(door.axis, OUT) <= 3.0, door.axis
    ex = local.exit
    assert ex is not None
    assert np.hypot(*(ex.entrance - centre)) <= 0.05, ex.entrance
    assert angle_deg(ex.axis, OUT) <= 3.0, ex.axis          # along the corridor, out of the room
    assert ex.width == pytest.approx(width, abs=0.05)
    if open_end is not None:
        assert ex.open_end is open_end


@LASERS
def test_a_gap_with_a_corridor_behind_it_is_an_open_door_and_the_exit(laser):
    # from the centre only the corridor's right wall shows through the gap: door and exit
    # are found, but the corridor is not seen on both sides yet
    local = perceive(GAP_ROOM, GAP_SPOTS[:1], laser)
    check_exit(local, GAP_CENTRE, 0.9, open_end=None)
    # from in front of the gap both corridor walls show: the exit is complete
    local = perceive(GAP_ROOM, GAP_SPOTS, laser)
    check_exit(local, GAP_CENTRE, 0.9, open_end=True)
    assert local.exit.length_seen > 2.0
    assert open_doors(local)[0].certain  # two convex jambs once both corridor walls are known


@LASERS
@pytest.mark.parametrize("room", sorted(FLUSH_ROOMS))
def test_a_corridor_flush_with_a_room_corner_is_found(laser, room):
    local = perceive(FLUSH_ROOMS[room], FLUSH_SPOTS[:1], laser)
    check_exit(local, FLUSH_CENTRE, 0.9, open_end=None)
    local = perceive(FLUSH_ROOMS[room], FLUSH_SPOTS, laser)
    check_exit(local, FLUSH_CENTRE, 0.9, open_end=True)


@LASERS
@pytest.mark.parametrize("depth", [0.05, 0.1, 0.15])
def test_a_gap_closed_by_a_wall_right_behind_it_is_no_open_door(laser, depth):
    # the gap of GAP_ROOM with a wall `depth` behind it, wider than the gap: a niche shallower
    # than see_through_depth
    assert depth < CFG.features.see_through_depth
    niche = chain((0.5, -2.0), (-2.5, -2.0), (-2.5, 2.0), (2.5, 2.0), (2.5, -2.0), (1.4, -2.0)) \
        + [[(0.4, -2.0 - depth), (1.5, -2.0 - depth)]]
    local = perceive(niche, GAP_SPOTS, laser)
    assert open_doors(local) == []
    assert local.exit is None
    # looked at straight through, the gap itself is not seen through
    door = Door(GAP_A.copy(), GAP_B.copy(), True, "convex+convex", OUT.copy())
    pose = Pose(0.95, -0.8, -math.pi / 2)
    scan = make_scan(niche, pose, np.random.default_rng(3), laser)
    vote = see_through(door, scan.angles(), scan.ranges.astype(float), pose, CFG.features)
    if depth < CFG.features.shut_tolerance:
        assert vote is False
    else:
        assert vote is not True


@LASERS
@pytest.mark.parametrize("spot", [(0.0, 0.0, 0.0), (1.2, 0.8, 2.0), (-1.5, -1.0, -2.5), (2.0, -1.5, 0.7),
                                  (-2.0, 1.5, 3.0)])
def test_nothing_is_found_in_a_closed_room(laser, spot):
    local = perceive(ROOM, [spot], laser, seed=int(10 * spot[0]) % 7)
    assert open_doors(local) == []
    assert local.exit is None


@LASERS
def test_see_through_has_no_opinion_on_an_opening_behind_the_robot(laser):
    door = Door(GAP_A.copy(), GAP_B.copy(), True, "convex+convex", OUT.copy())
    closed = ROOM  # the same opening with the wall intact

    def vote(segments, pose):
        scan = make_scan(segments, pose, np.random.default_rng(0), laser)
        return see_through(door, scan.angles(), scan.ranges.astype(float), pose, CFG.features)

    # in the blind sector: straight behind, and behind-left from the centre of the room
    for pose in (Pose(0.95, -0.8, math.pi / 2), Pose(0.0, 0.0, math.pi / 2)):
        assert vote(GAP_ROOM, pose) is None
        assert vote(closed, pose) is None
    # in view it votes, both ways
    assert vote(GAP_ROOM, Pose(0.95, -0.8, -math.pi / 2)) is True
    assert vote(closed, Pose(0.95, -0.8, -math.pi / 2)) is False
    assert vote(GAP_ROOM, Pose(0.0, 0.0, 0.0)) is True  # seen from the side, 65 degrees off the heading


@LASERS
@pytest.mark.parametrize("bad", [0.0, np.nan, -np.inf])
def test_see_through_ignores_invalid_beams(laser, bad):
    """Half the beams through the opening broken: the other half still see through it."""
    door = Door(GAP_A.copy(), GAP_B.copy(), True, "convex+convex", OUT.copy())
    pose = Pose(0.95, -0.8, -math.pi / 2)
    scan = make_scan(GAP_ROOM, pose, np.random.default_rng(0), laser)
    ranges = scan.ranges.astype(float)
    ranges[::2] = bad
    assert see_through(door, scan.angles(), ranges, pose, CFG.features) is True


# ------------------------------------------------------------------------- invalid beams

def pair_walls(clean, broken):
    """Each wall of `broken` with the wall of `clean` whose line it lies on."""
    pairs = []
    for w in broken:
        best = min(clean, key=lambda c: line_error(w.start, w.end, (c.start, c.end))[0]
                   + np.hypot(*((w.start + w.end) / 2 - (c.start + c.end) / 2)) * 0.01)
        pairs.append((best, w))
    return pairs


ONE_SCAN_POSES = [Pose(0.0, 0.0, 0.0), Pose(0.2, -0.3, 2.1), Pose(-1.2, 0.9, -0.7), Pose(1.5, 1.0, 3.0)]


def one_scan(segments, pose: Pose, laser: dict, seed: int):
    """fit_walls of one scan, clean and with 10% of its beams broken."""
    scan = make_scan(segments, pose, np.random.default_rng(seed), laser)
    broken = corrupt(scan, np.random.default_rng(100 + seed), 0.1)
    r = broken.ranges
    assert np.count_nonzero(np.isnan(r) | np.isinf(r) | (r == 0.0)) >= 0.1 * len(r) - 1
    return fit_walls(scan, CFG.scan), fit_walls(broken, CFG.scan)


@LASERS
@pytest.mark.parametrize("room", ["room", "gap-room"])
@pytest.mark.parametrize("k", range(len(ONE_SCAN_POSES)))
def test_invalid_beams_do_not_move_the_wall_lines_of_one_scan(laser, room, k):
    clean, broken = one_scan(ROOM if room == "room" else GAP_ROOM, ONE_SCAN_POSES[k], laser, k)
    assert broken
    pairs = pair_walls(clean, broken)
    for c, b in pairs:
        off, ang = line_error(b.start, b.end, (c.start, c.end))
        if sum(c2 is c for c2, _ in pairs) == 1:
            assert off <= 0.01 and ang <= 0.5, (c.start, c.end, b.start, b.end)
        else:
            # a piece of a wall the broken beams split (the xfail below): a short piece's
            # fit is noisier (measured: 1.0 cm, 1.1 degrees for a 0.75 m piece)
            assert off <= 0.015, (c.start, c.end, b.start, b.end)


@LASERS
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_invalid_beams_do_not_change_the_room_seen_turning(laser, seed):
    spot = [(0.0, 0.0)] if seed % 2 == 0 else [(1.0, 0.7)]
    clean = perceive(ROOM, spot, laser, seed=seed, a0=0.3)
    broken = perceive(ROOM, spot, laser, seed=seed, a0=0.3, invalid=0.1)
    assert len(broken.walls) == len(clean.walls) == 4
    for c, b in pair_walls(clean.walls, broken.walls):
        assert max(np.hypot(*(b.start - c.start)), np.hypot(*(b.end - c.end))) <= 0.01


@LASERS
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_invalid_beams_do_not_change_the_walls_door_and_exit_of_a_gap_room(laser, seed):
    clean = perceive(GAP_ROOM, GAP_SPOTS, laser, seed=seed, a0=0.3)
    broken = perceive(GAP_ROOM, GAP_SPOTS, laser, seed=seed, a0=0.3, invalid=0.1)
    assert len(broken.walls) == len(clean.walls)
    loose = [c.position for c in clean.corners if c.kind is CornerKind.LOOSE]
    for c, b in pair_walls(clean.walls, broken.walls):
        assert line_error(b.start, b.end, (c.start, c.end))[0] <= 0.01
        for pc, pb in ((c.start, b.start), (c.end, b.end)):
            # a corridor wall's far end is where the laser stopped reaching down the corridor
            # at grazing incidence; losing beams there shortens what was seen (by up to 0.55 m
            # here), the wall itself does not move
            if not near(loose, pc, 1e-9) or pc[1] > -3.0:
                assert np.hypot(*(pb - pc)) <= 0.01, (pc, pb)
    assert len(open_doors(broken)) == len(open_doors(clean)) == 1
    assert np.hypot(*(open_doors(broken)[0].centre - open_doors(clean)[0].centre)) <= 0.01
    assert np.hypot(*(broken.exit.entrance - clean.exit.entrance)) <= 0.01
    assert broken.exit.width == pytest.approx(clean.exit.width, abs=0.01)
    assert angle_deg(broken.exit.axis, clean.exit.axis) <= 0.5


@pytest.mark.xfail(strict=True, reason=(
    "In ONE scan, broken beams still change walls seen at grazing incidence: fit_walls now widens "
    "its gap allowance by the beams skipped and cuts only at 3+ no-return beams, but broken beams at "
    "a wall's grazing end shorten it by up to ~0.25 m (a few beam steps at that range) and a missing "
    "beam can tip split-and-merge into one more piece (3 walls -> 4 from (1.5, 1.0, 3.0 rad)). The "
    "merged local map heals both (the turning tests above)."))
@LASERS
def test_invalid_beams_do_not_shorten_or_split_walls_of_one_scan(laser):
    changed = []
    cases = [("room", ROOM, pose, k) for k, pose in enumerate(ONE_SCAN_POSES)]
    cases += [("gap-room", GAP_ROOM, Pose(0.2, -0.3, 0.7 * seed), seed) for seed in range(20)]
    for name, segments, pose, seed in cases:
        clean, broken = one_scan(segments, pose, laser, seed)
        if len(broken) != len(clean):
            changed.append((name, pose, f"{len(clean)} walls -> {len(broken)}"))
            continue
        for c, b in pair_walls(clean, broken):
            moved = max(np.hypot(*(b.start - c.start)), np.hypot(*(b.end - c.end)))
            if moved > 0.06:  # more than a beam or two lost at an end
                changed.append((name, pose, f"end moved {moved:.2f} m"))
    assert changed == []
