"""Random escape rooms (sim/rooms.py) and the escape bound (sim/bound.py).

The rooms are measured from their geometry alone (never from their _comment): the corridor
is found as the two walls the finish line's ends lie on.
"""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from sim.world import load_world, parse_world
from emc.segments import point_segment_distance
from sim.bound import (PICO_TOP_SPEED, escape_bound, min_distance_to_walls,
                       segment_segment_distance)
from sim.visibility import CAST_TOL, relaxed_clearance
from sim.rooms import describe, generate_room

SEEDS = range(50)
PICO_LASER = {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}
ESCAPE_2019 = Path(__file__).resolve().parent.parent / "maps" / "escape_2019.json"


@pytest.fixture(scope="module")
def rooms():
    """seed -> (dict, World, bound) for the 50 rooms, built once."""
    out = {}
    for seed in SEEDS:
        data = generate_room(seed)
        world = parse_world(copy.deepcopy(data), f"room-{seed}", "escape")
        out[seed] = (data, world, escape_bound(world))
    return out


def corridor(world):
    """The corridor measured from the walls: (index of its two walls, unit axis out of the room,
    mouth points (the wall ends nearer the room), far ends), the walls in finish-line order."""
    segs = world.map.wall_segments()
    walls = []
    for end in world.scenario.finish_line:
        on = np.flatnonzero(point_segment_distance(end, segs[:, 0], segs[:, 1]) < 1e-6)
        assert len(on) == 1, "each end of the finish line lies on exactly one wall"
        walls.append(int(on[0]))
    assert walls[0] != walls[1]
    start = np.array([world.scenario.start.x, world.scenario.start.y])
    mouths, fars = [], []
    for w in walls:
        a, b = segs[w]
        near, far = (a, b) if np.linalg.norm(a - start) < np.linalg.norm(b - start) else (b, a)
        mouths.append(near)
        fars.append(far)
    axis = (fars[0] - mouths[0]) / np.linalg.norm(fars[0] - mouths[0])
    return walls, axis, np.array(mouths), np.array(fars)


def angle_between(u, v):
    """Angle between two lines (directions up to sign), in [0, pi/2]."""
    c = abs(float(np.dot(u, v))) / (np.linalg.norm(u) * np.linalg.norm(v))
    return math.acos(min(1.0, c))


# ---------------------------------------------------------------------------------------------
# Rooms
# ---------------------------------------------------------------------------------------------

def test_every_room_loads_as_an_escape_world(rooms):
    for seed in SEEDS:
        data, world, _ = rooms[seed]
        assert world.challenge == "escape" and world.scenario.finish_line is not None
        assert set(data) == {"_comment", "points", "walls", "scenario"}
        assert set(data["scenario"]) == {"start", "finish_line"}
        json.dumps(data)   # a world file: plain JSON


def test_corridor_is_straight_perpendicular_and_within_the_width_rules(rooms):
    for seed in SEEDS:
        _, world, _ = rooms[seed]
        segs = world.map.wall_segments()
        walls, axis, mouths, fars = corridor(world)
        f1, f2 = world.scenario.finish_line
        for w in walls:  # both corridor walls run along the axis, the finish line across it
            assert angle_between(segs[w, 1] - segs[w, 0], axis) < 1e-5
        assert abs(angle_between(f2 - f1, axis) - math.pi / 2) < 1e-5
        width = abs(float(np.dot(mouths[1] - mouths[0], [-axis[1], axis[0]])))
        assert 0.55 - 1e-5 <= width <= 1.4 + 1e-5, seed
        assert abs(np.linalg.norm(f2 - f1) - width) < 1e-5   # the line spans it wall to wall


def test_finish_line_is_3_to_3_5_m_past_the_mouth_and_the_corridor_goes_on_1_to_2_m(rooms):
    for seed in SEEDS:
        _, world, _ = rooms[seed]
        _, axis, mouths, fars = corridor(world)
        f1 = world.scenario.finish_line[0]
        into = [float(np.dot(f1 - m, axis)) for m in mouths]
        assert min(into) >= 3.0 - 1e-5, seed                 # at least 3 m past either wall's start
        assert 3.0 - 1e-5 <= max(into) <= 3.5 + 0.25, seed   # the two starts differ by the walls' wander
        beyond = [float(np.dot(f - f1, axis)) for f in fars]
        assert beyond[0] == pytest.approx(beyond[1], abs=1e-5)
        assert 1.0 - 1e-5 <= beyond[0] <= 2.0 + 1e-5, seed


def test_corridor_is_open_at_its_far_end(rooms):
    # nothing stands between the finish line and the corridor's far end, nor across the end
    for seed in SEEDS:
        _, world, _ = rooms[seed]
        segs = world.map.wall_segments()
        walls, axis, _, fars = corridor(world)
        f1, f2 = world.scenario.finish_line
        mid, far_mid = (f1 + f2) / 2, fars.mean(axis=0)
        others = np.delete(segs, walls, axis=0)
        gap = segment_segment_distance(mid, far_mid + 5 * axis, others[:, 0], others[:, 1])
        assert gap.min() > 0.2, seed


def test_room_size_within_the_rules(rooms):
    # In the corridor's frame the room is W x D (one of them along the exit side), give or take
    # the walls' wander (12 cm a side) and the corner overshoots (12 cm).
    for seed in SEEDS:
        _, world, _ = rooms[seed]
        segs = world.map.wall_segments()
        walls, axis, _, _ = corridor(world)
        room = np.delete(segs, walls, axis=0).reshape(-1, 2)
        frame = np.stack([axis, [-axis[1], axis[0]]])
        extent = np.sort(np.ptp(room @ frame.T, axis=0))
        assert 3.0 - 0.25 <= extent[0] <= 5.5 + 0.5, seed
        assert 3.0 - 0.25 <= extent[1] <= 6.0 + 0.5, seed


def test_panels_are_within_2_degrees_of_the_room_frame(rooms):
    for seed in SEEDS:
        _, world, _ = rooms[seed]
        segs = world.map.wall_segments()
        walls, axis, _, _ = corridor(world)
        for k in set(range(len(segs))) - set(walls):
            a = angle_between(segs[k, 1] - segs[k, 0], axis)
            assert min(a, math.pi / 2 - a) <= math.radians(2.0) + 1e-5, (seed, k)


def test_walls_meet_within_1_cm_or_overshoot_by_at_most_12_cm(rooms):
    counts = {"kinked": 0, "cracked": 0, "stubs": 0}
    for seed in SEEDS:
        _, world, _ = rooms[seed]
        segs = world.map.wall_segments()
        _, _, _, fars = corridor(world)
        stubs = 0
        for k, seg in enumerate(segs):
            for end in seg:
                if np.min(np.linalg.norm(fars - end, axis=1)) < 1e-9:
                    continue  # the corridor's open end
                gap = min_distance_to_walls(end, np.delete(segs, k, axis=0))[0]
                assert gap <= 0.12 + 1e-6, (seed, k)
                if gap > 0.01 + 1e-6:
                    stubs += 1
                elif gap > 1e-6:
                    counts["cracked"] += 1
                else:
                    counts["kinked"] += 1
        assert stubs <= 4, seed          # at most one overshoot per corner
        counts["stubs"] += stubs
    assert min(counts.values()) > 0      # all three kinds occur


def test_rooms_are_turned_every_way(rooms):
    # the corridor's direction, which is the room frame's, spreads over the whole circle
    headings = [math.atan2(*corridor(rooms[s][1])[1][::-1]) for s in SEEDS]
    quadrants = {int((h % (2 * math.pi)) // (math.pi / 2)) for h in headings}
    assert quadrants == {0, 1, 2, 3}
    axis_aligned = [h for h in headings if min(h % (math.pi / 2), -h % (math.pi / 2)) < math.radians(1)]
    assert len(axis_aligned) < 5


def test_some_corridors_are_flush_with_a_corner(rooms):
    # flush: one corridor wall starts at the end of a room side's panel that runs along the
    # corridor (within 2 degrees), i.e. it continues that side
    flush = 0
    for seed in SEEDS:
        _, world, _ = rooms[seed]
        segs = world.map.wall_segments()
        walls, axis, mouths, _ = corridor(world)
        for mouth in mouths:
            for k, seg in enumerate(segs):
                if k in walls or np.min(np.linalg.norm(seg - mouth, axis=1)) > 1e-9:
                    continue
                flush += angle_between(seg[1] - seg[0], axis) <= math.radians(2.0) + 1e-5
    assert 5 <= flush <= 25   # about a quarter of 50


def test_start_is_half_a_metre_clear_and_inside_the_room(rooms):
    for seed in SEEDS:
        _, world, bound = rooms[seed]
        start = np.array([world.scenario.start.x, world.scenario.start.y])
        assert min_distance_to_walls(start, world.map.wall_segments())[0] >= 0.5, seed
        _, axis, mouths, _ = corridor(world)
        assert float(np.dot(start - mouths[0], axis)) < 0, seed       # not in the corridor
        assert -math.pi <= world.scenario.start.a < math.pi
        assert math.isfinite(bound["bound_s"]), seed                  # and it can get out


def test_same_seed_same_room_different_seed_different_room():
    assert generate_room(7) == generate_room(7)
    dumps = {json.dumps(generate_room(s), sort_keys=True) for s in SEEDS}
    assert len(dumps) == len(SEEDS)


def test_laser_is_passed_through_and_changes_nothing_else():
    plain, pico = generate_room(3), generate_room(3, laser=PICO_LASER)
    assert "laser" not in plain["scenario"]
    assert pico["scenario"]["laser"] == PICO_LASER
    assert pico["scenario"]["laser"] is not PICO_LASER   # a copy: the caller's dict stays theirs
    del pico["scenario"]["laser"]
    assert pico == plain
    spec = parse_world(generate_room(3, laser=PICO_LASER), "room-3", "escape").scenario.laser
    assert (spec.beams, spec.angle_min, spec.angle_max) == (1081, -2.356, 2.356)


def test_describe_mentions_the_room_and_works_on_any_escape_world():
    text = describe(generate_room(1, laser=PICO_LASER))
    assert "seed 1" in text and "corridor" in text.lower() and "1081 beams" in text
    text = describe(json.loads(ESCAPE_2019.read_text()))
    assert "8 walls" in text and "finish line 1.00 m long" in text


# ---------------------------------------------------------------------------------------------
# The bound
# ---------------------------------------------------------------------------------------------

def corridor_world(start, heading):
    """A 4 m x 4 m room with a 1 m corridor out of its top wall (x 1.5 to 2.5), 5 m long,
    finish line at y = 7.5."""
    pts = [(0, 0), (4, 0), (4, 4), (2.5, 4), (1.5, 4), (0, 4), (1.5, 9), (2.5, 9)]
    data = {"points": [{"x": float(x), "y": float(y)} for x, y in pts],
            "walls": [[0, 1], [1, 2], [2, 3], [4, 5], [5, 0], [4, 6], [3, 7]],
            "scenario": {"start": {"x": start[0], "y": start[1], "a": heading},
                         "finish_line": [[1.5, 7.5], [2.5, 7.5]]}}
    return parse_world(data, "<corridor>", "escape")


def test_pico_top_speed_is_both_axes_at_their_cap():
    assert PICO_TOP_SPEED == pytest.approx(0.5 * math.sqrt(2.0)) == pytest.approx(0.7071, abs=1e-4)


def test_bound_of_a_straight_shot_is_distance_over_top_speed():
    b = escape_bound(corridor_world((2.0, 1.0), math.pi / 2))
    # straight up the corridor's axis to 0.1 m past the line, at 0.5 m/s on each axis
    assert b["path_length_m"] == pytest.approx(7.6 - 1.0, abs=1e-9)
    assert b["turn_rad"] == pytest.approx(0.0, abs=1e-12)
    assert b["bound_s"] == pytest.approx(6.6 / (0.5 * math.sqrt(2.0)), abs=1e-6)
    assert set(b) == {"path_length_m", "turn_rad", "bound_s", "path"}
    assert b["path"] == [pytest.approx([2.0, 1.0]), pytest.approx([2.0, 7.6])]


@pytest.mark.parametrize("heading,turn", [(0.0, math.pi / 2), (-math.pi / 2, math.pi)])
def test_the_turn_onto_the_first_leg_is_reported_but_costs_no_time(heading, turn):
    # a holonomic base turns while it drives: facing away from the corridor changes nothing
    b = escape_bound(corridor_world((2.0, 1.0), heading))
    assert b["turn_rad"] == pytest.approx(turn, abs=1e-9)
    assert b["bound_s"] == pytest.approx(6.6 / PICO_TOP_SPEED, abs=1e-6)


def test_bound_around_a_corner_is_never_longer_than_the_shortest_path_clear_of_it():
    # From (0.5, 3) the robot must round the corridor's left corner (1.5, 4) at 0.1 m: tangent,
    # arc, then straight up x = 1.6. The graph bends on polygons inscribed in that circle, so
    # its path is a hair shorter than the exact one (a lower bound), never longer.
    b = escape_bound(corridor_world((0.5, 3.0), 0.0))
    r, d = 0.1, math.sqrt(2.0)
    tangent = math.sqrt(d * d - r * r)
    arc = r * (math.radians(135) - math.acos(r / d))
    exact = tangent + arc + (7.6 - 4.0)
    assert exact - 0.01 <= b["path_length_m"] <= exact
    assert len(b["path"]) > 2


@pytest.mark.parametrize("which", ["escape_2019", "rooms"])
def test_bound_path_keeps_clearance_and_ends_past_the_line(which, rooms):
    worlds = [load_world(ESCAPE_2019, "escape")] if which == "escape_2019" else \
        [rooms[s][1] for s in SEEDS]
    for world in worlds:
        b = escape_bound(world) if which == "escape_2019" else rooms[int(world.path[5:])][2]
        path = np.array(b["path"])
        segs = world.map.wall_segments()
        assert path[0] == pytest.approx([world.scenario.start.x, world.scenario.start.y])
        d = segment_segment_distance(path[:-1, None], path[1:, None], segs[None, :, 0], segs[None, :, 1])
        assert d.min() >= relaxed_clearance(0.1) - CAST_TOL, world.path
        # the end is 0.1 m past the finish line, on the far side from the start
        f1, f2 = world.scenario.finish_line
        n = np.array([-(f2 - f1)[1], (f2 - f1)[0]]) / np.linalg.norm(f2 - f1)
        side = lambda p: float(np.dot(p - f1, n))  # noqa: E731
        assert side(path[-1]) * side(path[0]) < 0
        assert abs(side(path[-1])) == pytest.approx(0.1, abs=1e-9)
        assert b["path_length_m"] == pytest.approx(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        assert b["bound_s"] == pytest.approx(b["path_length_m"] / PICO_TOP_SPEED)
        # never shorter than straight through walls to the line
        assert b["path_length_m"] >= abs(side(path[0])) + 0.1 - 1e-9


def test_bound_does_not_depend_on_how_the_world_is_turned():
    data = generate_room(11)
    turned = copy.deepcopy(data)
    c, s = math.cos(0.7), math.sin(0.7)
    for p in turned["points"]:
        p["x"], p["y"] = c * p["x"] - s * p["y"], s * p["x"] + c * p["y"]
    st = turned["scenario"]["start"]
    st["x"], st["y"], st["a"] = c * st["x"] - s * st["y"], s * st["x"] + c * st["y"], st["a"] + 0.7
    turned["scenario"]["finish_line"] = [[c * x - s * y, s * x + c * y] for x, y in data["scenario"]["finish_line"]]
    a = escape_bound(parse_world(data, "a", "escape"))
    b = escape_bound(parse_world(turned, "b", "escape"))
    assert b["path_length_m"] == pytest.approx(a["path_length_m"], abs=1e-6)
    assert b["turn_rad"] == pytest.approx(a["turn_rad"], abs=1e-6)


def test_escape_2019_bound():
    # start (1.5, 2.2) heading 0.4, round the gap's left corner (3, 0) on the ring inscribed in
    # its 0.1 m circle, then down x = 3 + 0.1 cos(pi / 8), the ring's inradius
    b = escape_bound(load_world(ESCAPE_2019, "escape"))
    assert 5.8 < b["path_length_m"] < 5.85
    assert b["path"][-1] == pytest.approx([3.0 + 0.1 * math.cos(math.pi / 8), -3.1])
    assert b["bound_s"] == pytest.approx(b["path_length_m"] / PICO_TOP_SPEED)
    assert 8.2 < b["bound_s"] < 8.27
