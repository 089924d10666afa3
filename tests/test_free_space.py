"""Thick and thin walls by reachability (the contract's "Thin and thick walls"): what loads,
what is refused (exit 2, naming the key and index), and the raster primitives beneath."""
from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from emc import hospital
from emc.free_space import free_region
from emc.global_map import WorldFileError
from sim.world import parse_world

SRC = "maps/thick.json"
WALL = 0.2


class Builder:
    """A world dict drawn from closed outlines (thick walls) and single faces."""

    def __init__(self):
        self.points: list[dict] = []
        self.walls: list[list[int]] = []

    def point(self, x: float, y: float) -> int:
        self.points.append({"x": x, "y": y})
        return len(self.points) - 1

    def outline(self, corners) -> list[list[int]]:
        idx = [self.point(x, y) for x, y in corners]
        segs = [[idx[k], idx[(k + 1) % len(idx)]] for k in range(len(idx))]
        return segs

    def block(self, x0, y0, x1, y1) -> None:
        self.walls += self.outline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


def two_rooms() -> dict:
    """Two 3 m x 3 m rooms side by side, every wall a 0.2 m thick block drawn as its
    outline, a 0.8 m doorway in the wall between them, a cabinet in the right room facing
    left, a start area in the left room."""
    b = Builder()
    b.block(0, 0, 6.4, WALL)                 # bottom
    b.block(0, 3.2, 6.4, 3.4)                # top
    b.block(0, WALL, WALL, 3.2)              # left
    b.block(6.2, WALL, 6.4, 3.2)             # right
    b.block(3.1, WALL, 3.3, 1.3)             # middle wall, below the doorway
    b.block(3.1, 2.1, 3.3, 3.2)              # middle wall, above it
    door = [b.point(3.2, 1.3), b.point(3.2, 2.1)]
    cab = b.outline([(5.4, 1.5), (5.4, 1.9), (5.8, 1.9), (5.8, 1.5)])   # front x = 5.4, facing -x
    start = b.outline([(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)])
    return {"points": b.points, "walls": b.walls, "cabinets": [cab], "doors": [door], "start_area": start}


def test_thick_walled_map_loads_where_ray_parity_fails():
    data = two_rooms()
    world = parse_world(copy.deepcopy(data), SRC, "hospital")
    # ray parity from the start area's centre: every axis ray crosses an even number of
    # faces (each thick wall twice), which the old check took for "outside the walls"
    segs = world.map.wall_segments()
    c = np.array([1.5, 1.5])
    right = np.count_nonzero(((segs[:, 0, 1] > c[1]) != (segs[:, 1, 1] > c[1])) & (segs[:, 0, 0] > c[0]))
    assert right % 2 == 0
    assert world.scenario.start.x == pytest.approx(1.5)


def test_a_leaking_thick_outline_is_refused():
    data = two_rooms()
    data["walls"] = data["walls"][4:]        # drop the bottom wall's four faces: the rooms open below
    with pytest.raises(WorldFileError, match=r"^maps/thick\.json: start_area: its free region is not enclosed"):
        parse_world(data, SRC, "hospital")


def test_a_doorway_counts_as_open_and_a_cabinet_behind_a_solid_wall_is_unreachable():
    data = two_rooms()
    parse_world(copy.deepcopy(data), SRC, "hospital")       # through the doorway: reachable
    b = Builder()
    b.points = data["points"]
    b.block(3.1, 1.3, 3.3, 2.1)              # fill the doorway with wall
    data["walls"] += b.walls
    with pytest.raises(WorldFileError, match=r"^maps/thick\.json: cabinets\[0\]: visit square not reachable "
                                             r"from start_area"):
        parse_world(data, SRC, "hospital")


def test_a_gap_narrower_than_the_disc_is_a_wall():
    """A doorway 0.15 m wide lets no disc of radius 0.1 m through."""
    data = two_rooms()
    data["points"][data["doors"][0][1]]["y"] = 1.45
    top = [k for k, p in enumerate(data["points"]) if p == {"x": 3.1, "y": 2.1} or p == {"x": 3.3, "y": 2.1}]
    for k in top:
        data["points"][k]["y"] = 1.45
    with pytest.raises(WorldFileError, match=r"cabinets\[0\]: visit square not reachable"):
        parse_world(data, SRC, "hospital")


def test_a_start_area_inside_a_thick_wall_is_refused():
    data = two_rooms()
    b = Builder()
    b.points = data["points"]
    data["start_area"] = b.outline([(3.15, 0.4), (3.25, 0.4), (3.25, 1.0), (3.15, 1.0)])
    with pytest.raises(WorldFileError, match=r"start_area: no place in it is 0.1 m clear of the walls"):
        parse_world(data, SRC, "hospital")


@pytest.mark.parametrize("start, expected", [
    ({"x": 3.2, "y": 0.7, "a": 0.0}, "overlaps a face"),              # in the middle wall
    ({"x": 1.5, "y": 0.25, "a": 0.0}, "overlaps a face"),             # its back in the bottom wall
    ({"x": 4.5, "y": 1.5, "a": 0.0}, "outside the start area's free region"),  # free, but not the start area's
])
def test_a_bad_scenario_start_is_refused(start, expected):
    data = two_rooms()
    data["scenario"] = {"start": start}
    if "free region" in expected:
        # the right room cut off from the left (doorway walled up, cabinet moved left): the
        # start is on free floor that the start area cannot reach
        b = Builder()
        b.points = data["points"]
        b.block(3.1, 1.3, 3.3, 2.1)
        data["walls"] += b.walls
        data["doors"] = []
        for k in sorted({i for seg in data["cabinets"][0] for i in seg}):
            data["points"][k]["x"] -= 4.0
    with pytest.raises(WorldFileError, match=rf"scenario\.start: .*{expected}"):
        parse_world(data, SRC, "hospital")


def test_a_start_on_a_shut_door_or_a_person_is_refused():
    data = two_rooms()
    data["scenario"] = {"start": {"x": 3.2, "y": 1.7, "a": 0.0}, "closed_doors": [0]}
    with pytest.raises(WorldFileError, match=r"scenario\.start: the robot's footprint there overlaps a face"):
        parse_world(copy.deepcopy(data), SRC, "hospital")
    data["scenario"] = {"start": {"x": 1.5, "y": 1.5, "a": 0.0}, "people": [{"path": [[1.5, 1.85]]}]}
    with pytest.raises(WorldFileError, match=r"scenario\.people\[0\] where they start"):
        parse_world(data, SRC, "hospital")


def test_refusals_exit_2_from_the_command_line(tmp_path, capsys):
    data = two_rooms()
    data["walls"] = data["walls"][4:]
    path = tmp_path / "leak.json"
    path.write_text(json.dumps(data))
    assert hospital.main(["0", "--world", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "start_area: its free region is not enclosed" in err, err
    assert not (tmp_path / "out").exists()


def test_free_region_of_a_thin_ring_and_of_its_outside():
    ring = np.array([[[0, 0], [4, 0]], [[4, 0], [4, 3]], [[4, 3], [0, 3]], [[0, 3], [0, 0]]], float)
    inside = free_region(ring, np.array([[1, 1], [2, 1], [2, 2], [1, 2]], float), 0.1, 0.025)
    assert not inside.leaks
    assert inside.contains(np.array([[0.15, 0.15], [3.85, 2.85]])).all()
    assert not inside.contains(np.array([[0.05, 1.0], [4.2, 1.0]])).any()
    outside = free_region(ring, np.array([[5, 1], [6, 1], [6, 2], [5, 2]], float), 0.1, 0.025)
    assert outside.leaks
