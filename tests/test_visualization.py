"""The visualization: constant even frames, colours where the world says, videos and PNGs on disk."""
from __future__ import annotations

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from emc.config import VizConfig
from emc.geometry import Pose
from emc.io import LaserData
from emc.visualization import Canvas, Recorder, _canvas, frame_size, render, save_png
from emc.global_map import parse_map
from emc.world_model import Twist, WorldModel

CONFIG = VizConfig(pixels_per_metre=80, margin_px=30, record_fps=20.0)
FOOTPRINT = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])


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
BOUNDS = GMAP.bounds()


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
    for k, v in changes.items():
        setattr(w, k, v)
    return w


def _truth(pose: Pose = Pose(2.0, 2.0, 0.0), **changes) -> SimpleNamespace:
    c, s = math.cos(pose.a), math.sin(pose.a)
    footprint = FOOTPRINT @ np.array([[c, s], [-s, c]]) + (pose.x, pose.y)
    t = SimpleNamespace(time=1.5, pose=pose, footprint=footprint, segments=GMAP.wall_segments().copy(),
                        people=np.array([[3.0, 1.0, 0.2]]),
                        scan_points=np.array([[4.0, 2.0], [4.0, 2.5]]), finish_line=None)
    for k, v in changes.items():
        setattr(t, k, v)
    return t


def _left_pixel(frame: np.ndarray, xy) -> np.ndarray:
    u, v = _canvas(BOUNDS, CONFIG).pixel(xy)
    return frame[v, u].astype(int)


def _right_pixel(frame: np.ndarray, xy) -> np.ndarray:
    canvas = _canvas(BOUNDS, CONFIG)
    u, v = canvas.pixel(xy)
    return frame[v, canvas.width + u].astype(int)


def _is(px: np.ndarray, channel: int) -> bool:
    """The BGR channel `channel` is bright and clearly above the other two."""
    others = [px[k] for k in range(3) if k != channel]
    return px[channel] > 150 and all(px[channel] - o > 80 for o in others)


def test_frame_size_is_constant_and_even():
    a = render(_world(), _truth(), BOUNDS, CONFIG)
    local = SimpleNamespace(walls=[SimpleNamespace(start=(0.0, 0.0), end=(1.0, 0.0))],
                            corners=[SimpleNamespace(position=(1.0, 0.0), kind="convex")])
    b = render(_world(map_pose=None, path=[Pose(1, 1), Pose(2, 3)], next_node=Pose(2, 3),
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


def test_local_map_is_drawn_through_the_zero_frame():
    # zero->map = map_pose ∘ pose⁻¹; with pose = identity the zero frame is the map_pose
    wall = SimpleNamespace(start=(0.5, -1.0), end=(0.5, 1.0))
    corner = SimpleNamespace(position=(-0.8, 0.0), kind="convex")
    world = _world(pose=Pose(), map_pose=Pose(2.0, 2.0, math.pi / 2),
                   local_map=SimpleNamespace(walls=[wall], corners=[corner]))
    frame = render(world, None, BOUNDS, CONFIG)
    # the wall x = 0.5 in the zero frame is y = 2.5 on the map, rotated a quarter turn
    assert _is(_left_pixel(frame, (2.3, 2.5)), 1)
    assert tuple(_left_pixel(frame, (2.0, 1.2))) == (250, 206, 135)   # convex: light blue


def test_truth_footprint_is_blue_in_the_right_panel():
    truth = _truth(Pose(1.2, 2.6, 0.7))
    frame = render(_world(), truth, BOUNDS, CONFIG)
    behind = (1.2 - 0.06 * math.cos(0.7), 2.6 - 0.06 * math.sin(0.7))   # the heading arrow starts at the centre
    assert _is(_right_pixel(frame, behind), 0)
    assert tuple(_right_pixel(frame, (3.0, 1.0))) != (255, 255, 255)    # the person is drawn
    # the left panel is drawn at the same scale, but the robot there is where it believes
    assert not _is(_left_pixel(frame, behind), 0)


def test_draw_world_model_alone_draws_the_map_as_render_does():
    # render draws the global map once into a cached template; a caller drawing by hand must get the same
    from emc.visualization import PURPLE, draw_world_model
    canvas = _canvas(BOUNDS, CONFIG)
    img = canvas.blank((0, 0, 0))
    world = _world(broken_links={(0, 1)})
    draw_world_model(img, canvas, world)
    assert tuple(img[canvas.pixel((2.0, 0.0))[::-1]]) == PURPLE              # a wall
    assert tuple(img[canvas.pixel((2.2, 3.5))[::-1]]) == (0, 255, 255)       # the cabinet front: yellow
    frame = render(world, None, BOUNDS, CONFIG)
    assert np.array_equal(frame[:, :canvas.width], img)


def test_canvas_maps_y_up():
    c = Canvas((0.0, 0.0, 4.0, 4.0), CONFIG)
    (u0, v0), (u1, v1) = c.pixel((0.0, 0.0)), c.pixel((4.0, 4.0))
    assert u1 - u0 == 320 and v0 - v1 == 320


def test_recorder_writes_a_readable_video(tmp_path):
    path = tmp_path / "run.mp4"
    size = frame_size(BOUNDS, CONFIG)
    with Recorder(path, size, CONFIG.record_fps) as rec:
        for k in range(5):
            rec.write(render(_world(time=k * 0.05), _truth(Pose(1.0 + 0.1 * k, 2.0, 0.0)), BOUNDS, CONFIG))
    assert path.stat().st_size > 0
    cap = cv2.VideoCapture(str(path))
    try:
        assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
        frames = []
        while True:
            ok, f = cap.read()
            if not ok:
                break
            frames.append(f)
    finally:
        cap.release()
    assert len(frames) == 5
    assert all((f.shape[1], f.shape[0]) == size for f in frames)


def test_recorder_rejects_a_wrong_frame_size(tmp_path):
    rec = Recorder(tmp_path / "x.mp4", (64, 48), 10.0)
    try:
        with pytest.raises(ValueError, match="does not match"):
            rec.write(np.zeros((48, 66, 3), np.uint8))
    finally:
        rec.close()


def test_recorder_on_a_missing_directory_names_the_path(tmp_path):
    path = tmp_path / "nowhere" / "run.mp4"
    with pytest.raises(ValueError, match="nowhere"):
        Recorder(path, (64, 48), 10.0)


def test_save_png_round_trips(tmp_path):
    frame = render(_world(), _truth(), BOUNDS, CONFIG)
    path = tmp_path / "frame.png"
    save_png(path, frame)
    back = cv2.imread(str(path))
    assert back is not None and np.array_equal(back, frame)
    with pytest.raises(ValueError, match="nowhere"):
        save_png(tmp_path / "nowhere" / "f.png", frame)
