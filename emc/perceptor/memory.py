"""What the laser saw and can no longer see: obstacles remembered in the blind sector.

PICO's laser covers only part of the circle (±2 rad in the simulator's default, ±2.356 rad
on the real robot), so a person or a box the robot turns its back on vanishes from its
scan while it is still there. A remembered point is kept until the laser looks that way
again (then the scan itself says what is there), until it is farther from the robot than
is of any use, or until it is older than a cap (a person may have walked away meanwhile:
the cap bounds how long such a ghost can stand in the way).

Pure numpy on arrays in the robot's zero frame (odometry drifts millimetres over the
seconds a point is kept); the caller decides which points are worth remembering.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from emc.geometry import Pose
from emc.io import LaserData
from emc.perceptor.proximity import in_blind_sector


@dataclass
class Memory:
    points: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))  # (N, 2) zero frame
    times: np.ndarray = field(default_factory=lambda: np.empty(0))        # (N,) when each was seen


def with_hidden_side(points: np.ndarray, depth: float, step: float) -> np.ndarray:
    """The points (robot frame) and copies of them up to `depth` farther along their beams:
    the laser sees an object's near face only, and a person or a box goes on behind it
    (about a person's diameter). The drive needs that side once it is out of view."""
    if len(points) == 0 or depth <= 0.0:
        return points
    r = np.hypot(points[:, 0], points[:, 1])[:, None]
    unit = points / np.maximum(r, 1e-9)
    layers = [points] + [points + unit * d for d in np.arange(step, depth + 1e-9, step)]
    return np.concatenate(layers)


def remember(memory: Memory, pose: Pose, scan: LaserData, seen: np.ndarray, time: float,
             reach: float, max_age: float) -> Memory:
    """The memory after a new scan taken at `pose` (zero frame): the points it held that are
    now in the laser's blind sector, within `reach` of the robot and at most `max_age` old,
    plus this scan's `seen` points (robot frame) stamped with `time`."""
    kept = memory.points
    if len(kept):
        local = pose.inverse().transform_points(kept)
        keep = (in_blind_sector(local, scan) & (np.hypot(local[:, 0], local[:, 1]) <= reach)
                & (time - memory.times <= max_age))
        kept, times = kept[keep], memory.times[keep]
    else:
        times = memory.times
    fresh = pose.transform_points(seen) if len(seen) else np.empty((0, 2))
    return Memory(np.concatenate((kept, fresh)), np.concatenate((times, np.full(len(fresh), time))))


def recalled(memory: Memory, pose: Pose, scan: LaserData, radius: float) -> np.ndarray:
    """The remembered points (robot frame) within `radius` of the robot and in the laser's
    blind sector: the ones the current scan cannot show."""
    if len(memory.points) == 0:
        return np.empty((0, 2))
    local = pose.inverse().transform_points(memory.points)
    near = np.hypot(local[:, 0], local[:, 1]) <= radius
    return local[near & in_blind_sector(local, scan)]
