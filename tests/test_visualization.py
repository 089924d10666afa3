"""The visualization: constant even frames, colours where the world says, a legend, a scale bar
and both trails, numbered cabinets in both panels, a local map that lines up when the fit is
good, frames capped in size; videos and PNGs on disk."""
from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from emc.config import load_config
from emc.geometry import Pose
from emc.global_map import parse_map
from emc.io import LaserData
from emc.video import Mp4vWriter, open_video
from emc.visualization import Canvas, Trails, compose, frame_size, render, render_model, save_png
from emc.viz.frame import layout
from emc.viz.model_panel import MODEL_LEGEND
from emc.viz.style import bgr
from emc.viz.truth_panel import TRUTH_LEGEND
from emc.world_model import Twist, WorldModel

CONFIG = load_config().viz
FOOTPRINT = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])
COLOUR_TOLERANCE = 40        # anti-aliased edges blend; a pixel "has" a colour within this per channel


def _map_dict() -> dict:
    """A 4 x 4 m room, one cabinet against the top wall (front facing down), a start area, two nodes."""
    xy = [(0, 0), (4, 0), (4, 4), (0, 4),                    # 0-3 room
          (1.5, 3.5), (2.5, 3.5), (2.5, 4), (1.5, 4),        # 4-7 cabinet, front first
          (0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)]    # 8-11 start area
    return {
        "points": [{"x": x, "y": y} for x, y in xy],
        "walls": [[0, 1], [1, 2], [2, 3], [3, 0]],
        "cabinets": [[[4, 5], [5, 6], [6, 7], [7, 4]]],
        "start_area": [[8, 9], [9, 10], [10, 11], [11, 8]],
        "nodes": [{"x": 1.0, "y": 1.0}, {"x": 2.0, "y": 3.0}],
        "nodelinks": [[0, 1]],
    }


GMAP = parse_map(_map_dict(), "<test>", "hospital")
BOUNDS = (-0.5, -0.5, 4.5, 4.5)


def _laser(n: int = 100) -> LaserData:
    """n beams over [-1, 1] rad, all hitting a wall 1 m ahead of the robot (x = 1 in the robot frame)."""
    inc = 2.0 / (n - 1)
    angles = -1.0 + inc * np.arange(n)
    return LaserData(range_min=0.01, range_max=10.0, angle_min=-1.0, angle_max=1.0, angle_increment=inc,
                     timestamp=1.0, ranges=(1.0 / np.cos(angles)).astype(np.float32))


def _world(**changes) -> WorldModel:
    w = WorldModel(time=1.5, laser=_laser(), global_map=GMAP, zero_pose=Pose(5.0, -3.0, 0.2),
                   pose=Pose(0.4, 0.1, 0.3), map_pose=Pose(2.0, 2.0, 0.0), fit_score=0.9,
                   command=Twist(0.3, 0.0, 0.1), phase="drive")
    w.map_from_zero = w.map_pose.compose(w.pose.inverse())
    for k, v in changes.items():
        setattr(w, k, v)
    return w


def _truth(pose: Pose = Pose(2.0, 2.0, 0.0), **changes) -> SimpleNamespace:
    """A TruthLike of the test room: its walls and cabinet, a person, no boxes, no shut doors."""
    t = SimpleNamespace(time=1.5, pose=pose, footprint=pose.transform_points(FOOTPRINT),
                        segments=GMAP.wall_segments().copy(), people=np.array([[3.0, 1.0, 0.2]]),
                        scan_points=np.array([[4.0, 2.0], [4.0, 2.5]]), finish_line=None,
                        walls=GMAP.wall_segments(), cabinets=(GMAP.cabinet_polygon(0),),
                        cabinet_fronts=GMAP.cabinet_front(0)[None], visit_squares=GMAP.cabinet_visit_square(0)[None],
                        start_area=GMAP.start_area, start_footprint=Pose(1.0, 1.0).transform_points(FOOTPRINT),
                        objects=(), shut_doors=np.zeros((0, 2, 2)), request_doors_shut=np.zeros(0, bool))
    for k, v in changes.items():
        setattr(t, k, v)
    return t


def _left_pixel(frame: np.ndarray, xy, bounds=BOUNDS, config=CONFIG) -> np.ndarray:
    u, v = layout(bounds, config).canvas.pixel(xy)
    return frame[v, u].astype(int)


def _right_pixel(frame: np.ndarray, xy, bounds=BOUNDS, config=CONFIG) -> np.ndarray:
    lay = layout(bounds, config)
    u, v = lay.canvas.pixel(xy)
    return frame[v + lay.truth_origin[1], u + lay.truth_origin[0]].astype(int)


def _is(px: np.ndarray, channel: int) -> bool:
    """The BGR channel `channel` is bright and clearly above the other two."""
    others = [px[k] for k in range(3) if k != channel]
    return px[channel] > 150 and all(px[channel] - o > 80 for o in others)


def _near(frame: np.ndarray, uv: tuple[int, int], colour, radius: int = 1) -> bool:
    """Some pixel within `radius` of (u, v) has `colour` (within the tolerance)."""
    u, v = uv
    patch = frame[max(v - radius, 0):v + radius + 1, max(u - radius, 0):u + radius + 1].astype(int)
    return bool((np.abs(patch - np.array(colour)).max(axis=2) <= COLOUR_TOLERANCE).any())


def _frame_px(bounds, config, xy, panel: str) -> tuple[int, int]:
    lay = layout(bounds, config)
    u, v = lay.canvas.pixel(xy)
    du, dv = lay.truth_origin if panel == "truth" else (0, 0)
    return u + du, v + dv


# ------------------------------------------------------------------------- frames

def test_frame_size_is_constant_and_even():
    a = render(_world(), _truth(), BOUNDS, CONFIG)
    local = SimpleNamespace(walls=[SimpleNamespace(start=(0.0, 0.0), end=(1.0, 0.0))],
                            corners=[SimpleNamespace(position=(1.0, 0.0), kind="convex")])
    b = render(_world(map_pose=None, map_from_zero=None, path=[Pose(1, 1), Pose(2, 3)], next_node=Pose(2, 3),
                      destination=Pose(2, 3), local_map=local, proximity=np.array([[0.3, 0.0]]),
                      broken_links={(0, 1)}, laser=None),
               None, BOUNDS, CONFIG)
    assert a.shape == b.shape
    assert a.dtype == np.uint8 and a.shape[2] == 3
    assert a.shape[0] % 2 == 0 and a.shape[1] % 2 == 0
    assert (a.shape[1], a.shape[0]) == frame_size(BOUNDS, CONFIG)
    assert not np.array_equal(a, b)


def test_scan_points_are_red_in_the_left_panel():
    world = _world()
    frame = render(world, _truth(), BOUNDS, CONFIG)
    robot = world.map_pose
    for beam in (10, 50, 90):
        a = world.laser.angles()[beam]
        r = float(world.laser.ranges[beam])
        hit = robot.transform_points(np.array([[r * math.cos(a), r * math.sin(a)]]))[0]
        assert _is(_left_pixel(frame, hit), 2), (beam, hit, _left_pixel(frame, hit))


def test_invalid_beams_are_not_drawn():
    laser = _laser()
    ranges = laser.ranges.copy()
    # the beams around straight ahead (would be drawn near (3, 2) on the map), each invalid its own way
    ranges[40:61] = np.inf
    ranges[45], ranges[50], ranges[55] = np.nan, 0.0, laser.range_max
    laser = LaserData(**{**laser.__dict__, "ranges": ranges})
    frame = render(_world(laser=laser), None, BOUNDS, CONFIG)
    assert not _is(_left_pixel(frame, (3.0, 2.0)), 2)


def test_truth_footprint_is_blue_in_the_right_panel():
    truth = _truth(Pose(1.2, 2.6, 0.7))
    frame = render(_world(), truth, BOUNDS, CONFIG)
    behind = (1.2 - 0.06 * math.cos(0.7), 2.6 - 0.06 * math.sin(0.7))   # the heading arrow starts at the centre
    assert _is(_right_pixel(frame, behind), 0)
    assert tuple(_right_pixel(frame, (3.0, 1.0))) == bgr(CONFIG.truth_person)   # the person is drawn
    # the left panel is drawn at the same scale, but the robot there is where it believes
    assert not _is(_left_pixel(frame, behind), 0)


def test_draw_world_model_alone_draws_the_map_as_render_does():
    # render draws the global map once into a cached background; a caller drawing by hand gets the same map
    from emc.visualization import draw_world_model
    canvas = layout(BOUNDS, CONFIG).canvas
    img = canvas.blank(bgr(CONFIG.model_background))
    world = _world(broken_links={(0, 1)})
    draw_world_model(img, canvas, world)
    assert tuple(img[canvas.pixel((2.0, 0.0))[::-1]]) == bgr(CONFIG.model_map_wall)
    assert tuple(img[canvas.pixel((2.2, 3.5))[::-1]]) == bgr(CONFIG.model_cabinet_front)
    frame = render(world, None, BOUNDS, CONFIG)
    rows = slice(canvas.header_px, canvas.footer_top)
    assert np.array_equal(frame[rows, :canvas.width], img[rows])


def test_canvas_maps_y_up():
    c = Canvas((0.0, 0.0, 4.0, 4.0), CONFIG)
    (u0, v0), (u1, v1) = c.pixel((0.0, 0.0)), c.pixel((4.0, 4.0))
    assert u1 - u0 == 320 and v0 - v1 == 320


def test_the_snapshot_panel_is_the_frames_world_model_panel():
    world = _world()
    panel, _ = render_model(world, BOUNDS, CONFIG)
    frame = render(world, _truth(), BOUNDS, CONFIG)
    assert np.array_equal(frame[:panel.shape[0], :panel.shape[1]], panel)


# ------------------------------------------------------------------------- trails

def _dense(path: np.ndarray, step: float = 0.01) -> np.ndarray:
    return np.concatenate([np.linspace(a, b, max(2, int(np.linalg.norm(b - a) / step)))
                           for a, b in zip(path[:-1], path[1:])])


def _drive(trails: Trails, dense: np.ndarray, fit: Pose, t0: float = 0.0) -> float:
    """Record a tick per point of `dense` (map frame): the estimate right, the zero frame at `fit`."""
    t = t0
    for x, y in dense:
        in_zero = fit.inverse().compose(Pose(x, y))
        trails.record(WorldModel(time=t, zero_pose=Pose(), pose=in_zero, map_from_zero=fit,
                                 map_pose=Pose(x, y)), Pose(x, y))
        t += 0.05
    return t


L_PATH = np.array([[0.5, 2.5], [3.0, 2.5], [3.0, 0.5]])
OFF_PATH = [(0.8, 1.2), (1.5, 3.2), (2.2, 1.8), (3.6, 1.5)]   # 0.5 m or more from L_PATH, clear of other marks


def test_the_true_trail_follows_the_true_path_in_the_truth_panel():
    trails, dense = Trails(CONFIG), _dense(L_PATH)
    _drive(trails, dense, Pose())
    truth = _truth(Pose(3.0, 0.5, -math.pi / 2), people=np.zeros((0, 3)))   # nobody standing on the trail
    frame = render(_world(), truth, BOUNDS, CONFIG, trails=trails)
    colour = bgr(CONFIG.truth_trail)
    for xy in dense[10:-30:15]:                    # along the path, clear of the robot at its end
        assert _near(frame, _frame_px(BOUNDS, CONFIG, xy, "truth"), colour), xy
    for xy in OFF_PATH:
        assert not _near(frame, _frame_px(BOUNDS, CONFIG, xy, "truth"), colour, radius=3), xy
    assert len(trails.true) < len(dense) / 1.5     # subsampled: a point per trail_step_m (2 cm), not per tick


def test_the_estimated_trail_is_drawn_on_the_map_with_each_moments_fit():
    # odometry drifts, so the zero frame moves on the map, and the believed trail is kept in the
    # zero frame: the first leg is driven under one fit, the second under another
    fit_a, fit_b = Pose(1.0, -0.5, 0.3), Pose(1.2, -0.4, 0.35)
    first, second = _dense(L_PATH[:2]), _dense(L_PATH[1:])
    trails = Trails(CONFIG)
    _drive(trails, second, fit_b, _drive(trails, first, fit_a))
    world = _world(map_from_zero=fit_b, pose=fit_b.inverse().compose(Pose(3.0, 0.5)), map_pose=Pose(3.0, 0.5),
                   laser=None)
    frame = render(world, None, BOUNDS, CONFIG, trails=trails)
    colour = bgr(CONFIG.model_trail)
    for xy in np.concatenate((first[10:-10:15], second[10:-30:15])):
        assert _near(frame, _frame_px(BOUNDS, CONFIG, xy, "model"), colour), xy
    # where today's fit alone would have put the first leg: nothing there
    for xy in fit_b.compose(fit_a.inverse()).transform_points(first[10:-10:15]):
        assert not _near(frame, _frame_px(BOUNDS, CONFIG, xy, "model"), colour), xy


def test_trails_keep_a_point_per_step_and_a_fit_per_change():
    trails = Trails(CONFIG)
    for k in range(1000):                          # 1 mm a tick: a point every 2 cm
        w = WorldModel(time=k * 0.05, zero_pose=Pose(), pose=Pose(k * 0.001, 0.0), map_from_zero=Pose(1.0, 2.0))
        trails.record(w, Pose(k * 0.001, 0.0))
    assert 45 <= len(trails.true) <= 51 and len(trails.believed) == len(trails.true)
    assert len(trails.fits) == 1                   # the fit never changed
    last = trails.estimated(Pose())[-1]          # on the map: the fit's (1, 2) plus the last odometry point
    assert abs(last[0] - (1.0 + 0.999)) <= CONFIG.trail_step_m and last[1] == pytest.approx(2.0)


# ------------------------------------------------------------------------- the local map

def _local_map_of(walls: np.ndarray, zero_on_map: Pose, last_seen: float) -> SimpleNamespace:
    """The map's walls as a local map would hold them: in the zero frame, whose pose on the map is `zero_on_map`."""
    inv = zero_on_map.inverse()
    return SimpleNamespace(walls=[SimpleNamespace(start=inv.transform_points(w[:1])[0], end=inv.transform_points(w[1:])[0],
                                                  last_seen=last_seen) for w in walls], corners=[], doors=[])


def _on_walls(frame: np.ndarray, colour, panel: str = "model") -> float:
    """The share of points along the map's walls whose pixel has `colour`."""
    pts = np.concatenate([np.linspace(a, b, 40)[2:-2] for a, b in GMAP.wall_segments()])
    return float(np.mean([_near(frame, _frame_px(BOUNDS, CONFIG, p, panel), colour, radius=0) for p in pts]))


def test_the_local_map_lines_up_with_the_map_when_the_fit_is_perfect():
    fit = Pose(0.7, -1.3, 0.4)
    world = _world(local_map=_local_map_of(GMAP.wall_segments(), fit, 1.5), map_from_zero=fit,
                   pose=fit.inverse().compose(Pose(2.0, 2.0)), map_pose=Pose(2.0, 2.0), laser=None)
    frame = render(world, None, BOUNDS, CONFIG)
    assert _on_walls(frame, bgr(CONFIG.model_local_wall)) > 0.95      # green over every purple wall


def test_old_walls_are_drawn_with_the_fit_of_when_they_were_seen():
    # seen at t=1 when the zero frame sat at `then`; odometry has drifted since, the fit now is `now`
    then, now = Pose(0.7, -1.3, 0.4), Pose(0.9, -1.2, 0.45)
    trails = Trails(CONFIG)
    for t, fit in ((0.5, then), (1.0, then), (20.0, now)):
        trails.record(WorldModel(time=t, zero_pose=Pose(), map_from_zero=fit), None)
    world = _world(time=20.0, local_map=_local_map_of(GMAP.wall_segments(), then, 1.0), map_from_zero=now,
                   pose=now.inverse().compose(Pose(2.0, 2.0)), map_pose=Pose(2.0, 2.0), laser=None)
    with_history = render(world, None, BOUNDS, CONFIG, trails=trails)
    old = bgr(CONFIG.model_old_wall)                                  # not seen for 19 s: drawn dim
    assert _on_walls(with_history, old) > 0.95
    assert _on_walls(render(world, None, BOUNDS, CONFIG), old) < 0.3  # today's fit: skewed off the walls


# ------------------------------------------------------------------------- the ground truth's kinds

def test_boxes_people_and_shut_doors_each_look_their_own_way():
    box = np.array([[0.5, 2.0], [1.1, 2.0], [1.1, 2.6], [0.5, 2.6]])
    shut, request = np.array([[3.4, 0.0], [3.4, 1.0]]), np.array([[0.0, 3.0], [1.0, 3.0]])
    truth = _truth(objects=(box,), shut_doors=np.array([shut, request]),
                   request_doors_shut=np.array([False, True]))
    frame = render(_world(), truth, BOUNDS, CONFIG)
    at = lambda xy: tuple(_right_pixel(frame, xy))                      # noqa: E731
    assert at((0.8, 2.1)) == bgr(CONFIG.truth_box)                     # the box's fill, off its cross
    assert at((1.7, 3.85)) == bgr(CONFIG.truth_cabinet)                # a cabinet is filled otherwise
    assert bgr(CONFIG.truth_box) != bgr(CONFIG.truth_cabinet)
    assert _near(frame, _frame_px(BOUNDS, CONFIG, (0.8, 2.3), "truth"), bgr(CONFIG.truth_box_edge))  # its centre
    assert at((3.4, 0.5)) == bgr(CONFIG.truth_door_shut)               # a bar, not a wall's black line
    assert at((3.4, 0.5)) != bgr(CONFIG.truth_wall)
    door = [at((x, 3.0)) for x in np.linspace(0.02, 0.98, 60)]
    assert bgr(CONFIG.truth_door_request) in door                      # dashed: dashes ...
    assert any(px != bgr(CONFIG.truth_door_request) for px in door)   # ... and gaps
    assert at((3.0, 1.0)) == bgr(CONFIG.truth_person)


# ------------------------------------------------------------------------- legend, scale, numbers, size

def _generated_frame(width: float, height: float):
    from emc.app import visualization_bounds
    from sim.hospital_gen import generate_hospital
    from sim.simulator import Simulator
    from sim.world import parse_world
    data = generate_hospital(3, width=width, height=height)
    world = parse_world(data, "<generated>", "hospital")
    gmap = parse_map(world.robot_view, "<generated>", "hospital")
    bounds = visualization_bounds(world)
    truth = Simulator(world, 0).truth()
    model = WorldModel(time=0.0, global_map=gmap)
    frame, marks = compose(model, truth, bounds, CONFIG, anchor=world.scenario.start)
    return world, bounds, frame, marks


@pytest.fixture(scope="module")
def generated_30m():
    return _generated_frame(30, 15)


def test_a_30_m_map_gives_a_frame_at_most_2000_px_with_readable_text(generated_30m):
    world, bounds, frame, _ = generated_30m
    assert frame.shape[1] <= 2000 and frame.shape[0] <= 2000, frame.shape
    lay = layout(bounds, CONFIG)
    assert lay.stacked                                  # 30 x 15 m: one above the other shows it larger
    assert lay.canvas.ppm >= 40
    assert lay.canvas.style.text.height >= CONFIG.min_text_px
    assert frame.shape[:2][::-1] == frame_size(bounds, CONFIG)


def test_every_legend_entry_is_drawn_in_its_colour(generated_30m):
    _, bounds, frame, marks = generated_30m
    lay = layout(bounds, CONFIG)
    for kind, entries, colours in (("legend", MODEL_LEGEND, None), ("truth_legend", TRUTH_LEGEND, None)):
        drawn = [m for m in marks if m.kind == kind]
        assert [m.text for m in drawn] == [e.label for e in entries]
        for mark, entry in zip(drawn, entries):
            assert mark.px[1] > lay.canvas.footer_top      # in the legend band, below the map
            u, v = mark.px
            half = int(mark.size) // 2 + 2
            swatch = frame[v - half:v + half + 1, u - half:u + half + 1].astype(int)
            for name in entry.colours:
                colour = np.array(bgr(getattr(CONFIG, name)))
                assert (np.abs(swatch - colour).max(axis=2) <= COLOUR_TOLERANCE).any(), (entry.label, name)


def test_the_scale_bar_is_a_round_length_at_the_frames_scale(generated_30m):
    _, bounds, frame, marks = generated_30m
    lay = layout(bounds, CONFIG)
    bars = [m for m in marks if m.kind in ("scale_bar", "truth_scale_bar")]
    assert len(bars) == 2
    for bar in bars:
        assert bar.text == "5 m"                             # a fifth of 30 m, rounded down to 1/2/5
        assert bar.size == round(5.0 * lay.canvas.ppm)
        u, v = bar.px
        row = frame[v, u:u + int(bar.size)].astype(int)
        assert (np.abs(row - np.array(bar.colour)).max(axis=1) <= COLOUR_TOLERANCE).all()
    axes = [m.text for m in marks if m.kind in ("axis", "truth_axis")]
    assert axes == ["x", "y", "x", "y"]


def test_cabinets_are_numbered_in_both_panels(generated_30m):
    world, bounds, frame, marks = generated_30m
    n = len(world.map.cabinets)
    for panel, kind, colour in (("model", "cabinet", CONFIG.model_cabinet_front),
                                ("truth", "truth_cabinet", CONFIG.truth_text)):
        numbers = [m for m in marks if m.kind == kind]
        assert [m.text for m in numbers] == [str(i) for i in range(n)]
        for i, mark in enumerate(numbers):
            centre = _frame_px(bounds, CONFIG, world.map.cabinet_polygon(i).mean(axis=0), panel)
            assert abs(mark.px[0] - centre[0]) <= 1 and abs(mark.px[1] - centre[1]) <= 1
            assert _near(frame, mark.px, bgr(colour), radius=4), (panel, i)   # the number's strokes


def test_the_layout_follows_the_maps_aspect():
    wide = layout((0.0, 0.0, 40.0, 8.0), CONFIG)
    tall = layout((0.0, 0.0, 8.0, 40.0), CONFIG)
    small = layout((0.0, 0.0, 6.0, 5.0), CONFIG)
    assert wide.stacked and not tall.stacked and not small.stacked
    for lay in (wide, tall, small):
        w, h = lay.frame_size
        assert w <= CONFIG.max_width_px and h <= CONFIG.max_height_px
    assert small.canvas.ppm == CONFIG.pixels_per_metre      # a small map keeps the configured scale
    capped = dataclasses.replace(CONFIG, max_width_px=800)
    assert layout((0.0, 0.0, 6.0, 5.0), capped).frame_size[0] <= 800


# ------------------------------------------------------------------------- files

@pytest.mark.parametrize("writer", ["h264", "mp4v"])
def test_a_video_of_the_frames_reads_back_frame_for_frame(tmp_path, writer):
    path = tmp_path / "run.mp4"
    size = frame_size(BOUNDS, CONFIG)
    if writer == "h264":
        pytest.importorskip("av")
        video = open_video(path, size, CONFIG.record_fps)
    else:   # the fallback without PyAV
        video = Mp4vWriter(path, size, CONFIG.record_fps)
    with video as rec:
        for k in range(5):
            rec.write(render(_world(time=k * 0.05), _truth(Pose(1.0 + 0.1 * k, 2.0, 0.0)), BOUNDS, CONFIG))
    cap = cv2.VideoCapture(str(path))
    try:
        frames = []
        while True:
            ok, f = cap.read()
            if not ok:
                break
            frames.append(f)
    finally:
        cap.release()
    assert len(frames) == 5
    even = (size[0] - size[0] % 2, size[1] - size[1] % 2) if writer == "h264" else size   # yuv420p
    assert all((f.shape[1], f.shape[0]) == even for f in frames)


def test_a_video_rejects_a_wrong_frame_size(tmp_path):
    with open_video(tmp_path / "x.mp4", (64, 48), 10.0) as rec:
        with pytest.raises(ValueError, match="does not match"):
            rec.write(np.zeros((48, 66, 3), np.uint8))


def test_a_video_on_a_missing_directory_names_the_path(tmp_path):
    path = tmp_path / "nowhere" / "run.mp4"
    with pytest.raises(ValueError, match="nowhere"):
        open_video(path, (64, 48), 10.0)


def test_save_png_round_trips(tmp_path):
    frame = render(_world(), _truth(), BOUNDS, CONFIG)
    path = tmp_path / "frame.png"
    save_png(path, frame)
    back = cv2.imread(str(path))
    assert back is not None and np.array_equal(back, frame)
    with pytest.raises(ValueError, match="nowhere"):
        save_png(tmp_path / "nowhere" / "f.png", frame)


def test_what_the_perceptor_tracks_is_drawn_moving_with_an_arrow_and_standing_as_a_ring():
    from emc.perceptor.people import Track
    from emc.visualization import draw_world_model
    canvas = layout(BOUNDS, CONFIG).canvas
    walker = Track(0, 1.0, 1.0, 0.0, 0.8, 0.2, 1.5, True, 0.5)        # moving north at 0.8 m/s
    box = Track(1, 3.0, 1.0, 0.0, 0.0, 0.2, 1.5, False, None)
    img = canvas.blank(bgr(CONFIG.model_background))
    draw_world_model(img, canvas, _world(people=[walker, box]))

    def has(xy, colour):
        u, v = canvas.pixel(xy)
        patch = img[v - 2:v + 3, u - 2:u + 3].astype(int)
        return bool((np.abs(patch - np.array(bgr(colour))).max(axis=2) <= COLOUR_TOLERANCE).any())

    assert has((1.2, 1.0), CONFIG.model_walking) and has((3.2, 1.0), CONFIG.model_tracked)   # their discs
    assert has((1.0, 1.6), CONFIG.model_walking)          # the arrow to where the walker is in 1 s (y 1.8)
    assert not has((3.0, 1.6), CONFIG.model_tracked)      # the box has none
