"""Replay: recorded PICO sensor data through the robot's perceptor, scan by scan.

The simulator can only show what it models. A recording shows what the real laser
gives (0.25 degree beams, a few mm of noise, mixed pixels at edges, self-hits), so the
perceptor is checked on real data here, and `scan_stats` measures the recording for
the simulator team.

`play` is the loop's part for a recording: it moves each scan (and the odometry that
came with it) into the world model with the loop's own `read_sensors`, and steps the
escape stack's perceptor in the mode the escape task maps the room in (MODE_EXECUTE;
the INIT phase before it only takes the zero pose, which EXECUTE also does on the
first reading). The perceptor talks to nobody but the world model; whoever draws or
measures reads the world model after each step. No planner, drive or task manager
runs: a recording cannot be steered.

A recording without odometry (the npz of a standing PICO) gets one reading at the
odometry origin at the first scan, as a robot standing still would report.
"""
from __future__ import annotations

from typing import Iterator

from emc.config import Config
from emc.io import LaserData, OdometryData
from emc.loop import read_sensors
from emc.perceptor.perceptor import Perceptor
from emc.replay.recording import Recording
from emc.stack import build_blocks
from emc.world_model import Mode, WorldModel

MAPPING_MODE = Mode.MODE_EXECUTE   # the escape task's perceptor mode while it scans and drives
ESCAPE = "escape"                  # the challenge without a global map: the perceptor builds its own


class RecordingFeed:
    """The two IO readers `emc.loop.read_sensors` calls, over a recording: one scan per
    tick, and the odometry only when it is a reading not returned before ("only new
    data", as emc::IO has it)."""

    def __init__(self, recording: Recording):
        self._frames = recording.frames
        self._k = -1
        self._returned: OdometryData | None = None
        first = recording.frames[0][0].timestamp
        self.start = first
        self._standing = None if recording.has_odometry else OdometryData(0.0, 0.0, 0.0, first)

    def advance(self) -> float:
        """Move on to the next scan; returns its time on the recording's clock (s since the first)."""
        self._k += 1
        return self._frames[self._k][0].timestamp - self.start

    def read_laser_data(self) -> LaserData | None:
        return self._frames[self._k][0]

    def read_odometry_data(self) -> OdometryData | None:
        odom = self._frames[self._k][1]
        if odom is None:
            odom = self._standing
        if odom is None or odom is self._returned:
            return None
        self._returned = odom
        return odom


def escape_perceptor(config: Config) -> Perceptor:
    """The perceptor block exactly as the escape stack builds it."""
    return next(b for b in build_blocks(ESCAPE, config) if isinstance(b, Perceptor))


def play(recording: Recording, config: Config) -> Iterator[WorldModel]:
    """Step the escape perceptor once per scan of the recording; yields the world model
    after each step (the same object every time: read it before the next)."""
    perceptor = escape_perceptor(config)
    world = WorldModel(perceptor_mode=MAPPING_MODE)
    feed = RecordingFeed(recording)
    for tick in range(len(recording.frames)):
        world.time = feed.advance()
        world.tick = tick
        read_sensors(feed, world)   # the loop's own step; it calls only the feed's two readers
        perceptor.step(world)
        yield world
