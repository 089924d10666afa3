"""Course heightmaps imported as world files (`python -m emc.map import`), drawn (`show`), and
read by `load_any_world` as YAML with a sidecar."""
from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial import cKDTree

from emc.config import load_config
from emc.map.__main__ import main
from emc.map.heightmap import COURSE_RESOLUTION, read_heightmap, trace_outlines
from emc.map.show import MAX_IMAGE_PX, draw_world
from emc.map.world import import_heightmap
from emc.map.world import load_any_world
from emc.visualization import ORANGE, RED
from emc.global_map import WorldFileError
from sim.world import parse_world

REPO = Path(__file__).resolve().parent.parent
MAZE_YAML = REPO / "maps" / "course" / "maze_legacy.yaml"
RES = COURSE_RESOLUTION
ROWS, COLS = 200, 320                       # the synthetic map: 8 m x 5 m


def _px(metres: float) -> int:
    return int(round(metres / RES))


def _fill(img: np.ndarray, x0: float, y0: float, x1: float, y1: float, value: int) -> None:
    """A rectangle in image metres (x right, y DOWN from the top-left corner), on the pixel grid."""
    img[_px(y0):_px(y1), _px(x0):_px(x1)] = value


def two_rooms() -> np.ndarray:
    """Two rooms behind a 0.2 m outer wall with a white margin; a 0.9 m grey door in the wall
    between them; a 0.4 m black square 0.05 m off the left room's top wall; a table's four legs."""
    img = np.full((ROWS, COLS), 255, np.uint8)
    _fill(img, 0.5, 0.5, 7.5, 4.5, 0)
    _fill(img, 0.7, 0.7, 7.3, 4.3, 255)
    _fill(img, 4.0, 0.7, 4.2, 4.3, 0)            # the wall between the rooms
    _fill(img, 4.0, 2.0, 4.2, 2.9, 127)          # its door
    _fill(img, 1.5, 0.75, 1.9, 1.15, 0)          # the square
    for x, y in [(5.0, 2.0), (6.2, 2.0), (5.0, 2.8), (6.2, 2.8)]:
        _fill(img, x, y, x + 0.075, y + 0.075, 0)
    return img


def world_y(image_y: float) -> float:
    """The README's convention, pixel (col, row) at world ((col - 1) * res, (rows - row - 1) * res),
    for the pixel's lower-left corner: the edge image_y (metres down from the top) is at this y."""
    return ROWS * RES - image_y


def world_x(image_x: float) -> float:
    return image_x - RES


@pytest.fixture
def rooms_png(tmp_path: Path) -> Path:
    path = tmp_path / "rooms.png"
    cv2.imwrite(str(path), two_rooms())
    return path


def crack_samples(solid: np.ndarray, step: float = 0.25) -> np.ndarray:
    """World points every `step` px along every pixel edge between solid and non-solid pixels
    (the exact drawn edges), in the README's convention."""
    s = np.pad(solid, 1)
    # padded index i is image row (or column) i - 1, so a change between i and i + 1 is at edge i
    rows, cols = np.nonzero(s[1:, :] != s[:-1, :])            # horizontal edges at v = rows
    vc, uc = np.nonzero(s[:, 1:] != s[:, :-1])                # vertical edges at u = uc
    t = np.arange(0.0, 1.0, step)
    uv = [np.stack(np.broadcast_arrays(cols[:, None] - 1 + t, rows[:, None] * 1.0), -1).reshape(-1, 2),
          np.stack(np.broadcast_arrays(uc[:, None] * 1.0, vc[:, None] - 1 + t), -1).reshape(-1, 2)]
    uv = np.concatenate(uv)
    return np.column_stack(((uv[:, 0] - 1) * RES, (ROWS - uv[:, 1]) * RES))


def segment_samples(segments: np.ndarray, step: float = RES / 4) -> np.ndarray:
    out = []
    for a, b in np.asarray(segments, float).reshape(-1, 2, 2):
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
        out.append(a + np.linspace(0, 1, n + 1)[:, None] * (b - a))
    return np.concatenate(out)


def symmetric_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The larger of the two directed Hausdorff distances between point sets."""
    return max(float(cKDTree(b).query(a)[0].max()), float(cKDTree(a).query(b)[0].max()))


def cli(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        rc = main(argv)
    except SystemExit as e:                   # argparse's own errors
        rc = e.code
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


def _segments(world: dict, key: str) -> np.ndarray:
    pts = np.array([[p["x"], p["y"]] for p in world["points"]])
    return pts[np.array(world[key], dtype=int).reshape(-1, 2)]


# ---------------------------------------------------------------------------------------------
# Walls, doors, cabinets, start
# ---------------------------------------------------------------------------------------------

def test_walls_trace_the_drawn_edges_within_a_pixel(rooms_png):
    imported = import_heightmap(rooms_png, "squares")
    world = imported.world
    walls = _segments(world, "walls")
    cabinet = np.concatenate([_segments({"points": world["points"], "c": c}, "c") for c in world["cabinets"]])
    drawn = crack_samples(two_rooms() == 0)
    d = symmetric_distance(segment_samples(np.concatenate([walls, cabinet])), drawn)
    assert d <= RES, f"traced walls {d / RES:.2f} px from the drawn edges"
    assert not imported.border_closed                         # the building is closed: no border wall
    # the four table legs are walls: four closed outlines of four faces, 0.075 m across
    legs = [w for w in walls.reshape(-1, 2, 2) if 4.9 < w[:, 0].min() and w[:, 0].max() < 6.4
            and world_y(2.9) < w[:, 1].min() and w[:, 1].max() < world_y(1.9)]
    assert len(legs) == 16
    assert parse_world(world, "<rooms>", "hospital").map.walls.shape == (len(walls), 2)


def test_grey_region_becomes_one_request_door_across_the_gap(rooms_png):
    world = import_heightmap(rooms_png, "squares").world
    doors = _segments(world, "doors")
    assert doors.shape == (1, 2, 2) and world["scenario"]["request_doors"] == [0]
    (x0, y0), (x1, y1) = sorted(doors[0].tolist(), key=lambda p: p[1])
    middle_of_wall = world_x(4.1)
    assert abs(x0 - middle_of_wall) < RES and abs(x1 - middle_of_wall) < RES
    assert abs(y0 - world_y(2.9)) < RES and abs(y1 - world_y(2.0)) < RES   # jamb to jamb
    walls = segment_samples(_segments(world, "walls"), RES / 16)
    assert cKDTree(walls).query(doors[0])[0].max() < 0.002      # its ends touch the traced walls
    # the grey region is no wall: nothing is traced across the gap
    gap = np.array([[middle_of_wall, world_y(2.45)]])
    assert cKDTree(walls).query(gap)[0][0] > 0.4


def test_square_block_becomes_a_cabinet_facing_the_open_room(rooms_png):
    imported = import_heightmap(rooms_png, "squares")
    assert len(imported.cabinets) == 1                         # not the table legs
    cab = imported.cabinets[0]
    drawn = np.array([[world_x(1.5), world_y(1.15)], [world_x(1.9), world_y(0.75)]])
    assert np.allclose(cab.polygon.min(axis=0), drawn[0], atol=RES / 4)
    assert np.allclose(cab.polygon.max(axis=0), drawn[1], atol=RES / 4)
    assert abs(cab.heading - (-math.pi / 2)) < 1e-6            # down, away from the wall 0.05 m above it
    world = parse_world(imported.world, "<rooms>", "hospital")
    front = world.map.cabinet_front(0)
    assert np.allclose(front[:, 1], world_y(1.15), atol=RES / 4)
    square = world.map.cabinet_visit_square(0)
    assert square[:, 1].min() < world_y(1.15) - 0.35           # the visit square lies below, in the room
    # the block is the cabinet now, not a wall
    walls = segment_samples(world.map.wall_segments(), RES)
    assert cKDTree(walls).query(cab.centre)[0] > 0.2


def test_given_cabinet_takes_the_block_there_or_a_drawn_square(rooms_png):
    on_block = import_heightmap(rooms_png, [(1.7, world_y(0.95), -1.4)]).cabinets[0]
    squares = import_heightmap(rooms_png, "squares").cabinets[0]
    assert on_block.outline is not None and np.allclose(on_block.polygon, squares.polygon)
    drawn = import_heightmap(rooms_png, [(5.6, 1.2, math.pi / 2)]).cabinets[0]
    assert drawn.outline is None
    assert np.allclose(drawn.polygon[:2].mean(axis=0), (5.6, 1.4))      # the front, first, faces +y
    assert np.allclose(np.ptp(drawn.polygon, axis=0), 0.4)


def test_start_area_given_is_shrunk_clear_of_walls_and_default_is_the_most_open_spot(rooms_png):
    near_wall = import_heightmap(rooms_png, "squares", start=(1.1, 2.5))   # 0.43 m from the left wall
    side = np.ptp(near_wall.start_area, axis=0)
    assert np.allclose(side, side[0]) and 0.2 <= side[0] < 1.0
    assert near_wall.start_area[:, 0].min() >= world_x(0.7) + 0.25 - RES
    default = import_heightmap(rooms_png, "squares")
    assert np.allclose(np.ptp(default.start_area, axis=0), 1.0)
    centre = default.start_area.mean(axis=0)
    # the left room is 3.3 m x 3.6 m: its most open spot is near its middle, far from everything
    assert world_x(0.7) + 1.2 < centre[0] < world_x(4.0) - 1.2
    assert world_y(4.3) + 1.2 < centre[1] < world_y(0.7) - 1.2
    s = default.world["scenario"]["start"]
    assert (s["x"], s["y"], s["a"]) == pytest.approx((*centre, 0.0), abs=1e-4)


# ---------------------------------------------------------------------------------------------
# The pixel convention and map_server's YAML
# ---------------------------------------------------------------------------------------------

BLOCK_ROWS, BLOCK_COLS = (20, 29), (30, 39)        # a black block, inclusive pixel ranges


def _block_image(rows: int = 60, cols: int = 80) -> np.ndarray:
    img = np.full((rows, cols), 255, np.uint8)
    img[BLOCK_ROWS[0]:BLOCK_ROWS[1] + 1, BLOCK_COLS[0]:BLOCK_COLS[1] + 1] = 0
    return img


def _block_outline(path: Path) -> np.ndarray:
    hm = read_heightmap(path)
    outlines = [o for o in trace_outlines(hm.solid, close_border=False) if o.outer]
    assert len(outlines) == 1
    return hm.frame.to_world(outlines[0].uv)


def test_a_black_pixel_lands_where_the_readme_puts_it(tmp_path):
    path = tmp_path / "block.pgm"
    cv2.imwrite(str(path), _block_image())
    outline = _block_outline(path)
    col, row = BLOCK_COLS[0], BLOCK_ROWS[1]           # the block's bottom-left pixel
    readme = ((col - 1) * RES, (60 - row - 1) * RES)  # pixel (col, row) at ((col - 1) res, (rows - row - 1) res)
    assert np.allclose(outline.min(axis=0), readme, atol=RES / 4)
    top_right = (BLOCK_COLS[1] * RES, (60 - BLOCK_ROWS[0]) * RES)   # the far edges of the last pixels
    assert np.allclose(outline.max(axis=0), top_right, atol=RES / 4)


@pytest.mark.parametrize("negate", [0, 1])
def test_yaml_origin_and_yaw_place_the_map_as_map_server_does(tmp_path, negate):
    img = _block_image()
    cv2.imwrite(str(tmp_path / "b.png"), 255 - img if negate else img)
    res, ox, oy = 0.05, 1.0, 2.0
    (tmp_path / "b.yaml").write_text(f"image: b.png\nresolution: {res}\norigin: [{ox}, {oy}, 1.5707963267948966]\n"
                                     f"negate: {negate}\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    outline = _block_outline(tmp_path / "b.yaml")
    # the block in the map's own frame (origin at the image's lower-left corner), then turned 90 deg
    lx = np.array([BLOCK_COLS[0], BLOCK_COLS[1] + 1]) * res
    ly = np.array([60 - BLOCK_ROWS[1] - 1, 60 - BLOCK_ROWS[0]]) * res
    assert np.allclose(outline.min(axis=0), (ox - ly[1], oy + lx[0]), atol=res / 4)
    assert np.allclose(outline.max(axis=0), (ox - ly[0], oy + lx[1]), atol=res / 4)


def test_yaml_thresholds_classify_grey(tmp_path):
    img = np.full((20, 20), 127, np.uint8)
    cv2.imwrite(str(tmp_path / "g.png"), img)
    for free_thresh, door in ((0.1, True), (0.6, False)):     # p = 128/255 = 0.502
        (tmp_path / "g.yaml").write_text(f"image: g.png\nresolution: 0.025\norigin: [0, 0, 0]\n"
                                         f"occupied_thresh: 0.9\nfree_thresh: {free_thresh}\n")
        hm = read_heightmap(tmp_path / "g.yaml")
        assert hm.door.all() == door and not hm.solid.any()


# ---------------------------------------------------------------------------------------------
# The CLI, the course's maze, show
# ---------------------------------------------------------------------------------------------

def test_import_writes_a_world_that_loads(rooms_png, tmp_path, capsys):
    out = tmp_path / "rooms.json"
    rc, printed, _ = cli(["import", str(rooms_png), "--out", str(out), "--cabinets", "squares"], capsys)
    assert rc == 0 and "cabinet 0: centre (1.675, 4.050), front facing -1.571 rad" in printed
    world = load_any_world(out, "hospital")
    assert len(world.map.cabinets) == 1 and world.scenario.request_doors == (0,)
    assert world.map.start_area is not None


def test_course_maze_imports_and_shows(tmp_path, capsys):
    out = tmp_path / "maze.json"
    rc, printed, _ = cli(["import", str(MAZE_YAML), "--out", str(out), "--cabinet", "3,-4,0",
                          "--start", "4.5,-4"], capsys)
    assert rc == 0, printed
    assert "border closes the map" in printed               # the maze's floor runs to the image's edge
    world = load_any_world(out, "hospital")
    assert world.scenario.start.x == pytest.approx(4.5) and world.scenario.start.y == pytest.approx(-4.0)
    # map_server's yaw -90 deg: the 336 x 339 px image lies at x in [0, 8.475], y in [-8.4, 0]
    assert np.allclose(world.map.bounds(), (0.0, -8.4, 8.475, 0.0), atol=RES)
    png = tmp_path / "maze.png"
    rc, _, _ = cli(["show", str(out), "--out", str(png)], capsys)
    img = cv2.imread(str(png))
    assert rc == 0 and img is not None and img.shape[1] <= MAX_IMAGE_PX


def test_show_caps_the_width_of_a_big_map(tmp_path, capsys):
    corridor = [(0, 0), (60, 0), (60, 2), (0, 2), (30, 1.6), (30.4, 1.6), (30.4, 2.0), (30, 2.0)]
    world = {"points": [{"x": x, "y": y} for x, y in corridor], "walls": [[0, 1], [1, 2], [2, 3], [3, 0]],
             "cabinets": [[[4, 5], [5, 6], [6, 7], [7, 4]]], "scenario": {"start": {"x": 2, "y": 1, "a": 0}}}
    (tmp_path / "long.json").write_text(json.dumps(world))
    rc, _, err = cli(["show", str(tmp_path / "long.json"), "--out", str(tmp_path / "long.png")], capsys)
    img = cv2.imread(str(tmp_path / "long.png"))
    assert rc == 0, err
    assert MAX_IMAGE_PX * 0.9 < img.shape[1] <= MAX_IMAGE_PX      # scaled down to the cap, not below it


def _bad_yaml(tmp_path: Path) -> str:
    (tmp_path / "bad.yaml").write_text("image: rooms.png\nresolution: 0.025\norigin: [0, 0, 0]\nthreshold: 3\n")
    return str(tmp_path / "bad.yaml")


@pytest.mark.parametrize("args, named", [
    (lambda d, png: ["import", str(d / "none.png")], "none.png: no such file"),
    (lambda d, png: ["import", str(d / "text.png")], "not an image"),
    (lambda d, png: ["import", png, "--cabinet", "1,2"], "--cabinet '1,2': expected X,Y,HEADING"),
    (lambda d, png: ["import", png, "--cabinet", "1,2,nan"], "--cabinet '1,2,nan'"),
    (lambda d, png: ["import", png, "--cabinet", f"{world_x(0.6)},2.5,0"], "is in a wall"),
    (lambda d, png: ["import", png, "--cabinet", f"{world_x(0.8)},2.5,0"], "overlaps a wall"),
    (lambda d, png: ["import", png, "--cabinets", "squares", "--start", "0.6,2.5"], "--start 0.6,2.5: in a wall"),
    (lambda d, png: ["import", png, "--cabinets", "squares", "--start", "0.8,2.5"], "clear of walls"),
    (lambda d, png: ["import", str(MAZE_YAML), "--cabinets", "squares"], "no free-standing"),
    (lambda d, png: ["import", _bad_yaml(d)], "threshold: unknown key"),
    (lambda d, png: ["import", png, "--cabinets", "round"], "argument --cabinets"),
])
def test_bad_input_exits_2_naming_it(args, named, rooms_png, tmp_path, capsys):
    (tmp_path / "text.png").write_text("not a picture")
    out = tmp_path / "w.json"
    rc, _, err = cli(args(tmp_path, str(rooms_png)) + ["--out", str(out)], capsys)
    assert rc == 2 and named in err and err.startswith("error:") and err.count("\n") == 1, err
    assert not out.exists()


def test_show_bad_input_exits_2(tmp_path, capsys):
    rc, _, err = cli(["show", str(tmp_path / "none.json")], capsys)
    assert rc == 2 and "no such file" in err and err.count("\n") == 1
    rc, _, err = cli(["show", str(REPO / "maps" / "hospital_2019.json"), "--out", str(tmp_path / "no" / "x.png")],
                     capsys)
    assert rc == 2 and "does not exist" in err


# ---------------------------------------------------------------------------------------------
# YAML worlds with their sidecar, through load_any_world
# ---------------------------------------------------------------------------------------------

def _yaml_world(tmp_path: Path, sidecar: dict | None) -> Path:
    cv2.imwrite(str(tmp_path / "rooms.png"), two_rooms())
    path = tmp_path / "rooms.yaml"
    path.write_text(f"image: rooms.png\nresolution: {RES}\norigin: [{-RES}, 0.0, 0.0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    if sidecar is not None:
        (tmp_path / "rooms.world.json").write_text(json.dumps(sidecar))
    return path


def test_yaml_world_with_its_sidecar_loads(tmp_path):
    person = {"path": [[5.0, 1.0], [6.5, 1.0]], "speed": 0.3}
    path = _yaml_world(tmp_path, {"cabinets": [[5.6, 1.2, math.pi / 2]], "start": [2.4, 2.5],
                                  "scenario": {"closed_doors": [0], "people": [person]}})
    world = load_any_world(path, "hospital")
    assert world.path == str(path)
    assert world.scenario.closed_doors == (0,) and world.scenario.request_doors == ()
    assert (world.scenario.start.x, world.scenario.start.y) == pytest.approx((2.4, 2.5))
    assert len(world.scenario.people) == 1
    assert np.allclose(world.map.cabinet_front(0).mean(axis=0), (5.6, 1.4), atol=1e-4)
    # same walls as the bare image in the README's convention
    png_walls = _segments(import_heightmap(tmp_path / "rooms.png", [(5.6, 1.2, math.pi / 2)]).world, "walls")
    assert symmetric_distance(segment_samples(world.map.wall_segments()), segment_samples(png_walls)) < 1e-3


def test_yaml_world_without_or_with_a_bad_sidecar_is_refused(tmp_path):
    path = _yaml_world(tmp_path, None)
    with pytest.raises(WorldFileError, match="rooms.world.json"):
        load_any_world(path, "hospital")
    _yaml_world(tmp_path, {"cabinet": "squares"})
    with pytest.raises(WorldFileError, match=r"rooms.world.json: cabinet: unknown key"):
        load_any_world(path, "hospital")
    _yaml_world(tmp_path, {"cabinets": [[1.0, 2.0]]})
    with pytest.raises(WorldFileError, match=r"cabinets\[0\]: expected \[x, y, heading\]"):
        load_any_world(path, "hospital")


def test_course_maze_loads_as_a_world_and_show_draws_door_kinds_apart(tmp_path):
    maze = load_any_world(MAZE_YAML, "hospital")                  # the repository's sidecar
    assert len(maze.map.cabinets) == 1
    config = load_config()
    for closed, colour in (([0], RED), ([], ORANGE)):
        path = _yaml_world(tmp_path, {"cabinets": "squares", "scenario": {"closed_doors": closed}})
        world = load_any_world(path, "hospital")
        img = draw_world(world, None, config)
        door_px = np.all(img == np.array(colour, np.uint8), axis=-1)
        assert door_px.sum() > 20, f"door drawn in {colour}"


# ---------------------------------------------------------------------------------------------
# A generated hospital, through its own heightmap and back
# ---------------------------------------------------------------------------------------------

def _cabinet_headings(polygons: list[np.ndarray]) -> np.ndarray:
    centres = np.array([p.mean(axis=0) for p in polygons])
    fronts = np.array([p[:2].mean(axis=0) for p in polygons]) - centres
    return centres, np.arctan2(fronts[:, 1], fronts[:, 0])


@pytest.mark.parametrize("seed", [0, 3, 17])
def test_generated_hospital_heightmap_imports_to_its_own_walls_and_request_doors(tmp_path, seed):
    from sim.hospital_gen import generate_hospital, write_heightmap

    world = generate_hospital(seed)
    # a closed door is drawn black across the whole gap, where the JSON has two jamb faces and a
    # door segment; open doorways and request doors keep the gap, so compare with none closed
    world["scenario"]["closed_doors"] = []
    write_heightmap(world, tmp_path / "h.png")
    imported = import_heightmap(tmp_path / "h.yaml", "squares")
    ours = imported.world
    parse_world(ours, "<imported>", "hospital")

    def solid_faces(w: dict) -> np.ndarray:      # cabinets too: a square box may pass for one
        return np.concatenate([_segments(w, "walls")] + [_segments({"points": w["points"], "c": c}, "c")
                                                         for c in w["cabinets"]])

    theirs_pts, ours_pts = segment_samples(solid_faces(world)), segment_samples(solid_faces(ours))
    d = np.concatenate([cKDTree(ours_pts).query(theirs_pts)[0], cKDTree(theirs_pts).query(ours_pts)[0]])
    assert np.percentile(d, 99) <= RES, f"99% of the faces within {np.percentile(d, 99) / RES:.2f} px"
    assert d.max() <= 2.5 * RES, f"worst {d.max() / RES:.2f} px (free-form plants, rasterised)"

    requested = _segments(world, "doors")[world["scenario"]["request_doors"]]
    assert len(imported.doors) == len(requested) and ours["scenario"]["request_doors"] == list(range(len(requested)))
    for door in requested:
        near = imported.doors[np.argmin(np.linalg.norm(imported.doors.mean(axis=1) - door.mean(axis=0), axis=1))]
        err = min(np.abs(near - door).max(), np.abs(near[::-1] - door).max())
        assert err <= RES, f"request door ends {err / RES:.2f} px off"

    points = np.array([[p["x"], p["y"]] for p in world["points"]])
    their_centres, their_headings = _cabinet_headings([points[np.array(c)[:, 0]] for c in world["cabinets"]])
    our_centres, our_headings = _cabinet_headings([c.polygon for c in imported.cabinets])
    for centre, heading in zip(their_centres, their_headings):     # each cabinet found, facing its room
        k = int(np.argmin(np.linalg.norm(our_centres - centre, axis=1)))
        assert np.linalg.norm(our_centres[k] - centre) < RES
        assert abs(math.remainder(our_headings[k] - heading, 2 * math.pi)) < 1e-6


def test_a_missing_yaml_world_is_named_as_missing(tmp_path):
    with pytest.raises(WorldFileError, match=r"nothere\.yaml: no such file"):
        load_any_world(tmp_path / "nothere.yaml", "hospital")
