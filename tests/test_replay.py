"""Replay: recordings (the real PICO scans of 2019-05-07, and ROS 1 bags written here with
rosbags' own writer) through the escape perceptor; bad input; the laser statistics.

The real scans are the repository's copy (maps/reference/); the bag tests skip when rosbags
(the `replay` extra) is not installed.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from emc.config import load_config
from emc.replay import play, scan_stats
from emc.replay.__main__ import EXIT_BAD_INPUT, EXIT_OK, main
from emc.replay.recording import INSTALL_HINT, load

REAL_SCANS = Path(__file__).resolve().parents[1] / "maps" / "reference" / "pico_real_scans_2019-05-07.npz"
CONFIG = load_config()
# the real PICO's beam geometry (shared/reference/PICO.md)
BEAMS, ANGLE_MIN, ANGLE_MAX = 1081, -2.356194496154785, 2.356194496154785
INC = (ANGLE_MAX - ANGLE_MIN) / (BEAMS - 1)
RANGE_MIN, RANGE_MAX = 0.023, 60.0
ROOM_HALF = (2.0, 1.5)   # a 4 x 3 m room around the robot's start; from near its centre the laser
                         # (±135 deg) sees three walls: the one behind is in its blind sector
ODOM_START = (5.0, -3.0, 0.3)   # PICO's odometry is not zero at start-up
STEP = 0.02              # m the robot drives forward per scan in the bag
NOISE = 0.005            # m, Gaussian: about the real laser's



def room_ranges(x: float, y: float, a: float, rng: np.random.Generator) -> np.ndarray:
    """Ranges of the real beam geometry from (x, y, a) in the room centred on the origin."""
    theta = a + ANGLE_MIN + INC * np.arange(BEAMS)
    c, s = np.cos(theta), np.sin(theta)
    hx, hy = ROOM_HALF
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (hx - x) / c, (-hx - x) / c)
        ty = np.where(s > 0, (hy - y) / s, (-hy - y) / s)
    return (np.minimum(np.abs(tx), np.abs(ty)) + rng.normal(0.0, NOISE, BEAMS)).astype(np.float32)


# ----------------------------------------------------------------------------------- npz
@pytest.fixture(scope="module")
def real_replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    assert main([str(REAL_SCANS), "--out", str(out)]) == EXIT_OK
    return out


def test_the_real_scans_replay_into_a_png_and_a_video(real_replay):
    png = real_replay / f"{REAL_SCANS.stem}_last.png"
    image = cv2.imread(str(png))
    assert image is not None and image.size > 0 and image.std() > 0   # drawn, not blank
    cap = cv2.VideoCapture(str(real_replay / f"{REAL_SCANS.stem}_replay.mp4"))
    assert cap.isOpened()
    frames = 0
    while cap.read()[0]:
        frames += 1
    cap.release()
    assert frames > 1


def test_the_same_walls_come_out_scan_after_scan_on_the_real_scans():
    """Measured on these scans: 6-9 walls per scan, median 7, 242 of 243 within ±1; the
    six walls of the room in view are merged into walls seen in every scan."""
    recording = load(REAL_SCANS)
    counts = []
    for world in play(recording, CONFIG):
        counts.append(len(world.current_scan))
    counts = np.array(counts)
    median = np.median(counts)
    assert median >= 5
    assert np.mean(np.abs(counts - median) <= 1) >= 0.95
    steady = [w for w in world.local_map.walls if w.seen >= 0.95 * len(counts)]
    assert len(steady) >= 5
    assert len(world.local_map.walls) <= len(steady) + 2   # no pile of fragments beside them


def test_broken_readings_are_tolerated(tmp_path):
    rng = np.random.default_rng(1)
    ranges = np.stack([room_ranges(0.0, 0.0, 0.0, rng) for _ in range(6)])
    ranges[:, ::7] = np.nan
    ranges[:, 3::11] = np.inf
    ranges[:, 5::13] = 0.0
    ranges[2] = np.nan                       # a whole scan of nothing
    path = tmp_path / "broken.npz"
    np.savez(path, ranges=ranges, stamps=0.03 * np.arange(6), angle_min=ANGLE_MIN, angle_max=ANGLE_MAX,
             angle_increment=INC, range_min=RANGE_MIN, range_max=RANGE_MAX)
    assert main([str(path), "--out", str(tmp_path / "out")]) == EXIT_OK
    walls = [len(w.current_scan) for w in play(load(path), CONFIG)]
    assert walls[2] == 0 and walls[1] == walls[3] == 3   # the room's walls in view, broken beams or not


# ----------------------------------------------------------------------------------- bags
def write_bag(path: Path, scans: int, laser_topic: str | None = "/scan", odom_topic: str | None = "/odom") -> None:
    """A real ROS 1 bag: the robot drives STEP forward per scan (10 Hz) from ODOM_START."""
    pytest.importorskip("rosbags")
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    rng = np.random.default_rng(0)
    ox, oy, oa = ODOM_START

    def header(seq: int, t: float):
        return T["std_msgs/msg/Header"](seq=seq, stamp=T["builtin_interfaces/msg/Time"](
            sec=int(t), nanosec=int(round((t - int(t)) * 1e9))), frame_id="base_link")

    with Writer(path) as writer:
        laser = writer.add_connection(laser_topic, "sensor_msgs/msg/LaserScan", typestore=ts) if laser_topic else None
        odom = writer.add_connection(odom_topic, "nav_msgs/msg/Odometry", typestore=ts) if odom_topic else None
        for k in range(scans):
            t = 100.0 + 0.1 * k
            d = STEP * k
            if odom is not None:
                pose = T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=ox + d * math.cos(oa), y=oy + d * math.sin(oa), z=0.0),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(oa / 2), w=math.cos(oa / 2)))
                zero3 = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
                msg = T["nav_msgs/msg/Odometry"](
                    header=header(k, t - 0.01), child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
                    twist=T["geometry_msgs/msg/TwistWithCovariance"](
                        twist=T["geometry_msgs/msg/Twist"](linear=zero3, angular=zero3), covariance=np.zeros(36)))
                writer.write(odom, int((t - 0.01) * 1e9), ts.serialize_ros1(msg, "nav_msgs/msg/Odometry"))
            if laser is not None:
                msg = T["sensor_msgs/msg/LaserScan"](
                    header=header(k, t), angle_min=ANGLE_MIN, angle_max=ANGLE_MAX, angle_increment=INC,
                    time_increment=0.0, scan_time=0.025, range_min=RANGE_MIN, range_max=RANGE_MAX,
                    ranges=room_ranges(d, 0.0, 0.0, rng), intensities=np.zeros(0, dtype=np.float32))
                writer.write(laser, int(t * 1e9), ts.serialize_ros1(msg, "sensor_msgs/msg/LaserScan"))


def test_a_bag_replays_with_its_odometry(tmp_path, capsys):
    bag = tmp_path / "drive.bag"
    write_bag(bag, 8)
    out = tmp_path / "out"
    assert main([str(bag), "--out", str(out)]) == EXIT_OK
    assert "topics /scan + /odom" in capsys.readouterr().out
    assert (out / "drive_last.png").stat().st_size > 0
    world = None
    for world in play(load(bag), CONFIG):
        pass
    assert world.pose.x == pytest.approx(STEP * 7, abs=1e-6) and abs(world.pose.y) < 1e-6
    # the room in the zero frame: the wall ahead stays at x = 2 m while the robot drives at it
    ahead = [w for w in world.local_map.walls if abs(w.start[0] - w.end[0]) < 0.05 and w.start[0] > 1.0]
    assert len(ahead) == 1 and abs(ahead[0].start[0] - ROOM_HALF[0]) < 0.02
    assert len(world.local_map.walls) == 3   # the wall behind (x = -2 m) is in the laser's blind sector


def test_the_course_topic_names_are_found_and_others_can_be_named(tmp_path):
    course = tmp_path / "course.bag"
    write_bag(course, 3, "/pico/laser", "/pico/odom")
    recording = load(course)
    assert (recording.laser_topic, recording.odom_topic, recording.has_odometry) == ("/pico/laser", "/pico/odom", True)
    assert [f[1] is not None for f in recording.frames] == [True] * 3
    other = tmp_path / "other.bag"
    write_bag(other, 3, "/front_scan", None)
    assert main([str(other), "--out", str(tmp_path / "a")]) == EXIT_BAD_INPUT
    assert main([str(other), "--laser-topic", "/front_scan", "--out", str(tmp_path / "b")]) == EXIT_OK
    assert not load(other, "/front_scan").has_odometry


def test_a_bag_without_the_laser_topic_is_bad_input(tmp_path, capsys):
    bag = tmp_path / "odom_only.bag"
    write_bag(bag, 3, None, "/odom")
    assert main([str(bag), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "/scan" in err and "/odom" in err
    assert not (tmp_path / "out").exists()    # nothing ran
    write_bag(tmp_path / "two.bag", 2)
    assert main([str(tmp_path / "two.bag"), "--odom-topic", "/pico/odom", "--out", str(tmp_path / "x")]) == EXIT_BAD_INPUT


def test_a_bag_without_rosbags_asks_for_the_extra(tmp_path, monkeypatch, capsys):
    bag = tmp_path / "any.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n")
    for name in ("rosbags", "rosbags.highlevel", "rosbags.typesys"):
        monkeypatch.setitem(sys.modules, name, None)   # import of it raises ImportError
    assert main([str(bag), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
    assert INSTALL_HINT in capsys.readouterr().err


# ----------------------------------------------------------------------------------- bad input
def test_bad_input_exits_2_with_one_line(tmp_path, capsys):
    wrong = tmp_path / "scans.csv"
    wrong.write_text("1,2,3\n")
    partial = tmp_path / "partial.npz"
    np.savez(partial, ranges=np.ones((2, 5)), stamps=np.arange(2.0))
    not_npz = tmp_path / "junk.npz"
    not_npz.write_bytes(b"not a zip")
    cases = {tmp_path / "missing.npz": "no such file", wrong: "unknown recording type",
             partial: "missing key(s) angle_min", not_npz: "not a readable npz"}
    for path, words in cases.items():
        assert main([str(path), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and words in err, err
    assert not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------------- scan_stats
def test_scan_stats_recovers_known_gaussian_noise_and_counts_invalid_readings():
    rng = np.random.default_rng(2)
    sigma, scans = 0.004, 243
    profile = np.full(BEAMS, 2.0)
    profile[400:500] = 1.0                           # a box: two edges, whose beams are left out
    ranges = profile + rng.normal(0.0, sigma, (scans, BEAMS))
    bad = rng.random(ranges.shape) < 0.01
    ranges[bad] = np.nan
    ranges[0, :3] = (np.inf, 0.0, 61.0)             # no return, a zero, beyond range_max
    noise = scan_stats.range_noise(ranges, RANGE_MIN, RANGE_MAX)
    assert noise.median_std_mm == pytest.approx(sigma * 1000, rel=0.2)
    assert noise.beams_used <= BEAMS - 4
    quality = scan_stats.reading_quality(ranges, RANGE_MIN, RANGE_MAX)
    assert quality.invalid == int(bad.sum()) + 3 - int(bad[0, :3].sum())
    spacing = scan_stats.stamp_spacing(0.025 * np.arange(11))
    assert spacing.median_ms == pytest.approx(25.0) and spacing.rate_hz == pytest.approx(40.0)


def test_a_mixed_pixel_is_found_between_the_surfaces_of_an_edge_and_a_steep_wall_is_none():
    r = np.full(40, 2.0)
    r[20:] = 1.0                                     # an edge between beams 19 and 20
    r[20] = 1.5                                      # beam 20 blends both surfaces
    r[30:] = 1.0 + 0.04 * np.arange(10)              # a wall seen at a steep angle: 4 cm a beam
    mask = scan_stats.mixed_pixel_mask(r[None, :], RANGE_MIN, RANGE_MAX)
    assert np.flatnonzero(mask[0]).tolist() == [20]
