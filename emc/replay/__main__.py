"""`python -m emc.replay RECORDING --out DIR`: recorded PICO scans through the perceptor.

Writes into DIR a video of every scan (DIR/<name>_replay.mp4, at the recording's own
scan rate, so it plays in real time) and a PNG of the last frame (DIR/<name>_last.png),
and prints a short summary. Exit status: 0 replayed, 2 bad input (nothing was run): a
missing file, an unknown suffix, an npz without the expected keys, a bag without the
laser topic, a bag given without rosbags installed.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from emc.config import Config, ConfigError, load_config
from emc.replay import play
from emc.replay.draw import ReplayFrames, view_bounds
from emc.replay.recording import LASER_TOPICS, ODOM_TOPICS, Recording, RecordingError, load
from emc.video import open_video
from emc.visualization import save_png
from emc.world_model import WorldModel

EXIT_OK, EXIT_BAD_INPUT = 0, 2
MIN_FPS, MAX_FPS = 1.0, 60.0   # video players cope with these; a recording's own rate is clamped into them


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m emc.replay", description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", help="a .npz of scans or a ROS 1 .bag")
    parser.add_argument("--out", default="out", help="output folder for the video and the last frame (default: out)")
    parser.add_argument("--laser-topic", help=f"the bag's LaserScan topic (default: the first of {', '.join(LASER_TOPICS)})")
    parser.add_argument("--odom-topic", help=f"the bag's Odometry topic (default: the first of {', '.join(ODOM_TOPICS)}; "
                                             "none: the robot stands still)")
    parser.add_argument("--config", help="TOML file overriding any subset of emc/config.toml")
    return parser


def video_fps(recording: Recording, config: Config) -> float:
    """The recording's scan rate, so that the video plays in real time."""
    if len(recording.frames) < 2 or recording.duration <= 0:
        return config.viz.record_fps
    return float(np.clip((len(recording.frames) - 1) / recording.duration, MIN_FPS, MAX_FPS))


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        config = load_config(args.config)
        recording = load(args.recording, args.laser_topic, args.odom_topic)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        stem = Path(args.recording).stem
        frames = ReplayFrames(view_bounds(recording), config.viz, config.merge, Path(args.recording).name)
        video_path, png_path = out / f"{stem}_replay.mp4", out / f"{stem}_last.png"
        recorder = open_video(video_path, frames.size, video_fps(recording, config))
    except (RecordingError, ConfigError, OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT

    scans = len(recording.frames)
    walls: list[int] = []
    waiting = 0
    started = time.perf_counter()
    last = WorldModel()
    frame = np.zeros((frames.size[1], frames.size[0], 3), np.uint8)
    with recorder:
        for k, world in enumerate(play(recording, config)):
            if world.zero_pose is None:
                waiting += 1          # a bag whose odometry starts later: the perceptor waits for it
            else:
                walls.append(len(world.current_scan))
            frame = frames.draw(world, k, scans)
            recorder.write(frame)
            last = world
    save_png(png_path, frame)
    wall_time = time.perf_counter() - started
    print_summary(recording, last, walls, waiting, wall_time, video_path, png_path, recorder.frames)
    return EXIT_OK


def print_summary(recording: Recording, world: WorldModel, walls: list[int], waiting: int, wall_time: float,
                  video: Path, png: Path, frames: int) -> None:
    scans = len(recording.frames)
    source = f"topics {recording.laser_topic}" + (f" + {recording.odom_topic}" if recording.odom_topic else "") \
        if recording.laser_topic else "npz"
    odom = "odometry" if recording.has_odometry else "no odometry: standing still at the origin"
    print(f"replay {recording.path.name} ({source}; {odom})")
    print(f"  {scans} scans over {recording.duration:.2f} s, replayed in {wall_time:.2f} s")
    if walls:
        w = np.array(walls)
        print(f"  walls per scan: median {np.median(w):g}, min {w.min()}, max {w.max()}")
    if waiting:
        print(f"  {waiting} scans before the first odometry reading were not mapped")
    local = world.local_map
    if local is not None:
        kinds = {k: sum(c.kind.value == k for c in local.corners) for k in ("concave", "convex", "loose")}
        print(f"  local map: {len(local.walls)} walls, corners " + ", ".join(f"{n} {k}" for k, n in kinds.items())
              + f"; {len(local.doors)} openings ({sum(d.is_open for d in local.doors)} seen through); "
              f"exit {'found' if local.exit is not None else 'none'}")
    print(f"  video {video} ({frames} frames), last frame {png}")


if __name__ == "__main__":
    sys.exit(main())
