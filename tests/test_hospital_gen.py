"""Random hospitals (sim/hospital_gen.py and the modules beside it): deterministic, loadable,
course-like, solvable, and drawn as the course simulator's heightmaps.

The worlds are measured from their geometry (never from their _comment).
"""
from __future__ import annotations

import copy
import json
import math

import cv2
import numpy as np
import pytest
import yaml

from emc.segments import point_segment_distance as segment_distances
from sim.world import load_world
from sim.grid_outline import trace_outlines
from sim.heightmap import BLACK, GREY, WHITE, Grid, check_closed_outlines, door_gap, index_segments, render_heightmap
from sim.hospital_check import blocked_cells, solvability_problems, visit_square
from sim.hospital_gen import generate_hospital, main, write_world

SEEDS = range(50)
RES = 0.025


@pytest.fixture(scope="module")
def worlds():
    return {seed: generate_hospital(seed) for seed in SEEDS}


def xy(world, i):
    p = world["points"][i]
    return np.array([p["x"], p["y"]])


def segs(world, key):
    return index_segments(world, key)


def point_segment_distance(p, segments):
    """Distance from point p to each of the segments (S, 2, 2)."""
    return segment_distances(p, segments[:, 0], segments[:, 1])


def pixel(img, x, y, res=RES):
    """The heightmap pixel holding world (x, y), by course_maps/README.md's convention."""
    return img[img.shape[0] - 1 - int(math.floor(y / res)), int(math.floor(x / res)) + 1]


# ---------------------------------------------------------------------------------------------
# The outline tracer
# ---------------------------------------------------------------------------------------------

def test_outline_of_a_t_junction_has_no_internal_faces():
    solid = np.zeros((10, 10), dtype=bool)
    solid[2:4, 1:9] = True          # a bar
    solid[4:9, 4:6] = True          # a stem meeting it: a T
    loops = trace_outlines(solid)
    assert len(loops) == 1
    assert sorted(map(tuple, loops[0].tolist())) == sorted(
        [(1, 2), (9, 2), (9, 4), (6, 4), (6, 9), (4, 9), (4, 4), (1, 4)])
    ring = np.ones((5, 5), dtype=bool)
    ring[1:4, 1:4] = False
    assert [len(loop) for loop in trace_outlines(ring)] == [4, 4]   # outer outline and the hole


# ---------------------------------------------------------------------------------------------
# Generation
# ---------------------------------------------------------------------------------------------

def test_deterministic_and_seeds_differ(worlds):
    assert generate_hospital(7) == worlds[7]
    assert json.dumps(generate_hospital(3, furniture=0.5, people=1)) == json.dumps(
        generate_hospital(3, furniture=0.5, people=1))
    dumps = {json.dumps(worlds[s]) for s in SEEDS}
    assert len(dumps) == len(SEEDS)


def test_every_seed_loads_and_the_sizes_span_the_range(worlds, tmp_path):
    longs = []
    for seed in SEEDS:
        path = tmp_path / f"h{seed}.json"
        write_world(worlds[seed], path)
        world = load_world(path, "hospital")
        assert world.map.start_area is not None and len(world.map.cabinets) >= 3
        xmin, ymin, xmax, ymax = world.map.bounds()
        longs.append(max(xmax - xmin, ymax - ymin))
        pts = world.map.points
        assert np.allclose(pts / 0.05, np.round(pts / 0.05), atol=1e-6)   # all on the 0.05 m grid
    assert 10.0 <= min(longs) < 10.5 and 29.5 < max(longs) <= 30.0
    assert np.histogram(longs, bins=4, range=(10, 30))[0].min() >= 8     # spread, not bunched


def test_rooms_doorways_and_cabinets(worlds):
    for seed in range(0, 50, 5):
        world = worlds[seed]
        grid = Grid.around(world, RES, 0.5)
        shut = blocked_cells(world, grid, open_doors=[])
        n_floors, labels = cv2.connectedComponents((~shut).astype(np.uint8), connectivity=4)
        border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
        sizes = np.bincount(labels.ravel())
        floors = [k for k in range(1, n_floors) if k not in border and sizes[k] * RES ** 2 > 2.0]
        assert 4 + 1 <= len(floors) <= 12 + 1, seed          # the rooms and the hallways

        doors = segs(world, "doors")
        width = np.hypot(*(doors[:, 1] - doors[:, 0]).T)
        assert np.all((width >= 0.6 - 1e-9) & (width <= 1.0 + 1e-9)), seed
        corners = {tuple(np.round(xy(world, i), 4)) for w in world["walls"] for i in w}
        for (a, b) in doors:     # in the middle of the wall, jamb to jamb: 0.1 m to each corner
            n = np.array([a[1] - b[1], b[0] - a[0]]) / np.hypot(*(b - a))
            for end in (a, b):
                for side in (1, -1):
                    assert tuple(np.round(end + side * 0.1 * n, 4)) in corners, seed

        sc = world["scenario"]
        assert sc["closed_doors"] and sc["request_doors"] and not set(sc["closed_doors"]) & set(sc["request_doors"])
        walls = segs(world, "walls")
        assert 3 <= len(world["cabinets"]) <= 8
        for k, cab in enumerate(world["cabinets"]):
            poly = np.array([xy(world, i) for i, _ in cab])
            sides = np.hypot(*(np.roll(poly, -1, 0) - poly).T)
            u, v = poly[1] - poly[0], poly[2] - poly[1]
            assert np.allclose(sides, 0.4) and np.isclose(abs(u[0] * v[1] - u[1] * v[0]), 0.16)   # a square
            # 0.05 m off a wall, the front (first segment) facing away from it
            gaps = [point_segment_distance(p, walls).min() for p in poly]
            assert np.isclose(min(gaps), 0.05), seed
            front_mid = poly[:2].mean(0)
            assert point_segment_distance(front_mid, walls).min() > 0.4
            square = grid.fill_each([visit_square(world, k)])
            assert square.any() and not (square & shut).any(), (seed, k)   # free floor

        order = world["_cabinet_order"]
        assert 3 <= len(order) <= 5 and all(a != b for a, b in zip(order, order[1:]))
        assert all(0 <= c < len(world["cabinets"]) for c in order)


def test_start_objects_and_people_keep_clear(worlds):
    for seed in range(0, 50, 3):
        world = worlds[seed]
        sc = world["scenario"]
        grid = Grid.around(world, RES, 0.5)
        blocked = blocked_cells(world, grid, open_doors=[])     # request doors shut at the start
        area = np.array([xy(world, i) for i, _ in world["start_area"]])
        assert np.allclose(np.ptp(area, axis=0), 1.0)
        assert not (grid.fill_each([area]) & blocked).any(), seed
        st = sc["start"]
        c, s = math.cos(st["a"]), math.sin(st["a"])
        foot = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]]) @ np.array([[c, s], [-s, c]])
        foot += (st["x"], st["y"])
        assert np.all((foot > area.min(0)) & (foot < area.max(0))), seed

        doors = segs(world, "doors")
        free = cv2.distanceTransform((~blocked_cells(world, grid, range(len(doors)))).astype(np.uint8),
                                     cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * RES
        approach = [np.array([a - 1.0 * n, b - 1.0 * n, b + 1.0 * n, a + 1.0 * n])
                    for a, b in doors for n in [np.array([a[1] - b[1], b[0] - a[0]]) / np.hypot(*(b - a))]]
        assert not (grid.fill_each(approach) & (free == 0)).any(), seed   # nothing in a doorway's approach

        assert 0 <= len(sc["people"]) <= 2
        squares = [visit_square(world, k) for k in range(len(world["cabinets"]))]
        for person in sc["people"]:
            assert 0.3 <= person["speed"] <= 0.5 and person["radius"] == 0.2
            path = np.array(person["path"])
            a, b = path
            for p in a + np.linspace(0, 1, 50)[:, None] * (b - a):
                iy, ix = grid.cell(p)
                assert free[iy, ix] >= 0.2 + 0.1 - RES, seed       # the person clears everything
            length = np.hypot(*(b - a))
            assert not any(t < length for t in _ray_hits(path, doors)), seed   # through no doorway
            for square in squares + [area]:
                edges = np.stack([square, np.roll(square, -1, 0)], 1)
                gap = min(point_segment_distance(square, path[None]).min(),
                          min(point_segment_distance(end, edges).min() for end in path))
                assert gap >= (1.0 if square is area else 0.2), seed


def test_objects_stand_against_hallway_walls_leaving_room_beside(worlds):
    count = 0
    for seed in SEEDS:
        world = worlds[seed]
        walls = segs(world, "walls")
        for obj in world["scenario"]["objects"]:
            count += 1
            poly = np.array(obj["polygon"])
            extent = np.ptp(poly, axis=0)
            assert 0.3 - 1e-6 <= extent.min() and extent.max() <= 0.6 * math.sqrt(2), seed
            centre = poly.mean(0)
            gaps = []        # free floor from the object to the first wall, each way along the axes
            for d in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                ray = np.array([centre, centre + np.array(d)])
                gaps.append(_ray_hits(ray, walls).min() - ((poly - centre) @ np.array(d)).max())
            near = int(np.argmin(gaps))
            assert gaps[near] <= 0.1 + 1e-6, seed                 # against a hallway wall ...
            assert gaps[near ^ 1] >= 0.9 - 1e-6, seed             # ... leaving 0.9 m beside it
    assert count >= 20


def _ray_hits(ray, walls):
    """Distances along a ray (from ray[0] to ray[1], unit speed) where it crosses wall faces."""
    p, r = ray[0], (ray[1] - ray[0]) / np.hypot(*(ray[1] - ray[0]))
    q, s = walls[:, 0], walls[:, 1] - walls[:, 0]
    den = r[0] * s[:, 1] - r[1] * s[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((q[:, 0] - p[0]) * s[:, 1] - (q[:, 1] - p[1]) * s[:, 0]) / den
        u = ((q[:, 0] - p[0]) * r[1] - (q[:, 1] - p[1]) * r[0]) / den
    ok = (den != 0) & (t > 0) & (u >= 0) & (u <= 1)
    return t[ok]


def test_solvable_and_the_check_fails_when_a_closed_door_cuts_off_a_cabinet(worlds):
    for seed in range(0, 50, 7):
        assert solvability_problems(worlds[seed]) == [], seed
        # the loader's own rule (a 0.1 m disc, every doorway open); a disc that small also fits
        # into corners behind plants, which are no floor for PICO: only leaks and visits count
        loose = solvability_problems(worlds[seed], radius=0.1, open_doors=range(len(worlds[seed]["doors"])))
        assert [p for p in loose if "cut off" not in p] == [], seed
    for seed in SEEDS:    # a cabinet whose room the start is not in: shut every doorway of that room
        world = copy.deepcopy(worlds[seed])
        grid = Grid.around(world, RES, 0.5)
        _, rooms = cv2.connectedComponents((~blocked_cells(world, grid, [])).astype(np.uint8), connectivity=4)
        st = world["scenario"]["start"]
        home = rooms[grid.cell((st["x"], st["y"]))]
        for k in range(len(world["cabinets"])):
            room = rooms[grid.cell(visit_square(world, k).mean(0))]
            if room == home:
                continue
            doors = segs(world, "doors")
            into = [d for d in range(len(doors)) if (grid.fill_each([door_gap(doors[d], 0.3)])
                                                     & (rooms == room)).any()]
            sc = world["scenario"]
            sc["closed_doors"] = sorted(set(sc["closed_doors"]) | set(into))
            sc["request_doors"] = [d for d in sc["request_doors"] if d not in into]
            problems = solvability_problems(world)
            assert f"cabinets[{k}]: visit square not reachable from the start by a disc of 0.25 m" in problems
            assert any("cut off from the start" in p for p in problems)
            return
    pytest.fail("no generated world has a cabinet outside the start's room")


def test_face_counts_are_course_like():
    long_maps = [len(generate_hospital(s, width=27, height=14)["walls"]) for s in range(6)]
    square_maps = [len(generate_hospital(s, width=14, height=14)["walls"]) for s in range(6)]
    assert all(500 <= n <= 800 for n in long_maps), long_maps
    assert all(300 <= n <= 500 for n in square_maps), square_maps
    bare = len(generate_hospital(0, width=10, height=10, furniture=0)["walls"])
    dense = len(generate_hospital(0, width=30, height=30, furniture=2)["walls"])
    assert bare < 150 and dense > 2000            # `furniture` drives the count


def test_bad_arguments_are_refused():
    for kwargs in ({"width": 5.0}, {"height": float("nan")}, {"rooms": 1}, {"furniture": -1},
                   {"people": 9}, {"rooms": 30, "width": 8, "height": 8}):
        with pytest.raises(ValueError):
            generate_hospital(1, **kwargs)
    with pytest.raises(ValueError, match="seed"):
        generate_hospital(-1)


# ---------------------------------------------------------------------------------------------
# Heightmaps
# ---------------------------------------------------------------------------------------------

def test_heightmap_pixels_follow_the_course_convention(worlds):
    world = worlds[11]
    img, meta = render_heightmap(world)
    assert img.dtype == np.uint8 and set(np.unique(img)) == {BLACK, GREY, WHITE}
    pts = np.array([[p["x"], p["y"]] for p in world["points"]])
    lo, hi = pts.min(0), pts.max(0)
    assert pixel(img, lo[0] + 0.1, (lo[1] + hi[1]) / 2) == BLACK          # inside the outer wall
    assert pixel(img, lo[0] - 0.05, lo[1] - 0.05) == WHITE               # the margin
    assert img.shape[1] * RES > hi[0] + 0.4 and img.shape[0] * RES > hi[1] + 0.4
    doors = segs(world, "doors")
    sc = world["scenario"]
    for d in sc["request_doors"]:
        for t in (0.1, 0.5, 0.9):
            across = door_gap(doors[d], 0.18)      # the whole wall thickness is grey
            for p in (across[0] * (1 - t) + across[1] * t, across[3] * (1 - t) + across[2] * t):
                assert pixel(img, *p) == GREY
    for d in sc["closed_doors"]:
        assert pixel(img, *doors[d].mean(0)) == BLACK
    open_doors = set(range(len(doors))) - set(sc["request_doors"]) - set(sc["closed_doors"])
    for d in open_doors:
        assert pixel(img, *doors[d].mean(0)) == WHITE
    assert pixel(img, sc["start"]["x"], sc["start"]["y"]) == WHITE
    for k, cab in enumerate(world["cabinets"]):
        assert pixel(img, *np.array([xy(world, i) for i, _ in cab]).mean(0)) == BLACK
        assert pixel(img, *visit_square(world, k).mean(0)) == WHITE
    # map_server places the lower-left pixel's corner at `origin`: the same pixel positions
    assert meta["origin"] == [-RES, 0.0, 0.0] and meta["resolution"] == RES
    assert (meta["negate"], meta["occupied_thresh"], meta["free_thresh"]) == (0, 0.65, 0.196)


def test_heightmap_is_exact_on_the_grid():
    """Axis-aligned walls on the 0.05 m grid fill whole pixels: rendered at half the pixel
    size, every coarse pixel is four fine pixels of its own value."""
    world = generate_hospital(4, furniture=0)                 # no plants: every face axis-aligned
    coarse, _ = render_heightmap(world)
    fine, _ = render_heightmap(world, resolution=RES / 2)
    up_coarse, up_fine = coarse[::-1], fine[::-1]             # rows from the bottom (y = 0) up
    rows = min(up_coarse.shape[0], up_fine.shape[0] // 2)
    cols = min(up_coarse.shape[1] - 1, (up_fine.shape[1] - 1) // 2)
    # coarse column c (c >= 1) covers x in [(c - 1) r, c r]: fine columns 2c - 1 and 2c
    blocks = up_fine[: 2 * rows, 1: 1 + 2 * cols].reshape(rows, 2, cols, 2)
    expected = up_coarse[:rows, 1: 1 + cols]
    assert (expected == BLACK).sum() > 1000
    for a in (0, 1):
        for b in (0, 1):
            assert np.array_equal(blocks[:, a, :, b], expected)


def test_write_world_with_heightmap_and_its_yaml(worlds, tmp_path):
    world = worlds[2]
    write_world(world, tmp_path / "w.json", tmp_path / "w.png")
    assert json.loads((tmp_path / "w.json").read_text()) == world
    img, meta = render_heightmap(world, image="w.png")
    assert np.array_equal(cv2.imread(str(tmp_path / "w.png"), cv2.IMREAD_UNCHANGED), img)
    assert yaml.safe_load((tmp_path / "w.yaml").read_text()) == meta


def test_the_heightmap_importer_reads_back_the_same_pixels(worlds, tmp_path):
    """emc.map reads a course heightmap by map_server's rules: through the YAML it must see the
    black pixels solid, the grey ones doors, and the image where the README puts it."""
    heightmap = pytest.importorskip("emc.map.heightmap")
    world = worlds[8]
    write_world(world, tmp_path / "w.json", tmp_path / "w.png")
    read = heightmap.read_heightmap(tmp_path / "w.yaml")
    img, _ = render_heightmap(world)
    assert np.array_equal(read.solid, img == BLACK) and np.array_equal(read.door, img == GREY)
    st = world["scenario"]["start"]
    col, row = read.frame.pixel_of(np.array([st["x"], st["y"]]))
    assert (col, row) == (int(math.floor(st["x"] / RES)) + 1, img.shape[0] - 1 - int(math.floor(st["y"] / RES)))


def test_heightmap_refuses_open_walls_and_negative_coordinates():
    open_walls = {"points": [{"x": 1, "y": 1}, {"x": 2, "y": 1}, {"x": 2, "y": 2}], "walls": [[0, 1], [1, 2]]}
    with pytest.raises(ValueError, match=r"walls\[0\]"):
        check_closed_outlines(open_walls)
    shifted = {"points": [{"x": -1, "y": 1}, {"x": 2, "y": 1}, {"x": 2, "y": 2}], "walls": [[0, 1], [1, 2], [2, 0]]}
    with pytest.raises(ValueError, match=r"points\[0\]"):
        render_heightmap(shifted)


# ---------------------------------------------------------------------------------------------
# The command line
# ---------------------------------------------------------------------------------------------

def test_cli_writes_a_world_and_refuses_bad_arguments(tmp_path, capsys):
    out, png = tmp_path / "h.json", tmp_path / "h.png"
    assert main(["5", "--out", str(out), "--heightmap", str(png), "--furniture", "0.5"]) == 0
    assert json.loads(out.read_text()) == generate_hospital(5, furniture=0.5)
    assert png.exists() and (tmp_path / "h.yaml").exists()
    capsys.readouterr()
    bad = [["x"], ["5", "--rooms", "30", "--width", "8", "--height", "8"], ["5", "--furniture", "nan"],
           ["5", "--heightmap", str(tmp_path / "h.jpg")], ["5", "--out", str(tmp_path / "no" / "h.json")],
           ["5", "--width", "abc"], ["--", "-2"]]
    for argv in bad:
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
        err = capsys.readouterr().err
        assert code == 2, argv
        assert err.startswith("error: ") and err.count("\n") == 1, (argv, err)
    assert not (tmp_path / "no").exists()
