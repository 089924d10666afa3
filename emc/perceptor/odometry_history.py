"""Where the robot was a moment ago: the recent odometry poses, for scans that arrive late.

A scan is taken at its `timestamp` and read a latency later, while the robot drives on; a
sweeping laser takes each beam at its own instant. To put the beams where they were, the
perceptor asks this history for the robot's pose (zero frame) at any recent time: linear
between readings, the last one's motion carried on a little past the newest, and the
oldest kept for anything older.
"""
from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque

import numpy as np

from emc.geometry import Pose, wrap_angle


class OdometryHistory:
    def __init__(self, span: float, extrapolate: float):
        self.span = span                # s of poses kept behind the newest
        self.extrapolate = extrapolate  # s the newest motion is carried on past the newest pose
        self._samples: deque[tuple[float, float, float, float]] = deque()
        self._columns: tuple[list[float], ...] | None = None  # `_unwrapped()` until the next add

    def add(self, t: float, pose: Pose) -> None:
        if self._samples and t <= self._samples[-1][0]:
            self._samples.pop()         # a repeated or older stamp: the newest reading wins
        self._samples.append((t, pose.x, pose.y, pose.a))
        while len(self._samples) > 2 and self._samples[1][0] < t - self.span:
            self._samples.popleft()
        self._columns = None

    def clear(self) -> None:
        self._samples.clear()
        self._columns = None

    @property
    def newest_time(self) -> float | None:
        return self._samples[-1][0] if self._samples else None

    def poses_at(self, times: np.ndarray) -> np.ndarray:
        """(N, 3) x, y, a at each time (s); needs at least one sample."""
        s = np.array(self._samples, dtype=float)
        t = np.asarray(times, dtype=float)
        if len(s) == 1:
            return np.repeat(s[:1, 1:], len(t), axis=0)
        heading = s[0, 3] + np.concatenate(([0.0], np.cumsum(wrap_angle(np.diff(s[:, 3])))))  # unwrapped
        limit = s[-1, 0] + self.extrapolate
        clipped = np.clip(t, s[0, 0], limit)
        out = np.empty((len(t), 3))
        for k, column in enumerate((s[:, 1], s[:, 2], heading)):
            inside = np.interp(clipped, s[:, 0], column)
            rate = (column[-1] - column[-2]) / max(s[-1, 0] - s[-2, 0], 1e-9)
            out[:, k] = np.where(clipped > s[-1, 0], column[-1] + rate * (clipped - s[-1, 0]), inside)
        out[:, 2] = wrap_angle(out[:, 2])
        return out

    def xya_at(self, t: float) -> tuple[float, float, float]:
        """x, y, a at one time (s), as `poses_at` gives them, in scalar arithmetic: a scan
        taken at one instant asks for two poses, and numpy's per-call cost on arrays of one
        is more than the work (the same operations in the same order: the same bits)."""
        s = self._samples
        if len(s) == 1:
            return s[0][1], s[0][2], s[0][3]
        stamps, xs, ys, heading = self._unwrapped()
        newest = stamps[-1]
        clipped = min(max(t, stamps[0]), newest + self.extrapolate)
        last = bisect_right(stamps, clipped) - 1     # stamps[last] <= clipped < stamps[last + 1]
        out = []
        for column in (xs, ys, heading):
            if clipped > newest:
                rate = (column[-1] - column[-2]) / max(newest - stamps[-2], 1e-9)
                out.append(column[-1] + rate * (clipped - newest))
            else:
                out.append(_interpolated(clipped, stamps, column, last))
        return out[0], out[1], wrap_angle(out[2])

    def _unwrapped(self) -> tuple[list[float], list[float], list[float], list[float]]:
        """Stamps, x, y and the unwrapped heading of the samples, as `poses_at` makes them
        (a tick asks for several poses between two readings: made once)."""
        if self._columns is None:
            s = self._samples
            turns = [wrap_angle(s[k][3] - s[k - 1][3]) for k in range(1, len(s))]
            unwrapped = turns[:1]                       # np.cumsum: the running sum from the first turn
            for turn in turns[1:]:
                unwrapped.append(unwrapped[-1] + turn)
            self._columns = ([sample[0] for sample in s], [sample[1] for sample in s], [sample[2] for sample in s],
                             [s[0][3] + 0.0] + [s[0][3] + u for u in unwrapped])
        return self._columns

    def pose_at(self, t: float) -> Pose:
        x, y, a = self.xya_at(t)
        return Pose(float(x), float(y), float(a))


def _interpolated(x: float, xp: list[float], fp: list[float], j: int) -> float:
    """np.interp at one x within [xp[0], xp[-1]], given xp[j] <= x < xp[j + 1] (or x ==
    xp[-1]): numpy's own formula and its order of operations."""
    if math.isnan(x):
        return x
    if j == len(xp) - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    value = slope * (x - xp[j]) + fp[j]
    if math.isnan(value):                    # numpy tries the other end of the interval
        value = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(value) and fp[j] == fp[j + 1]:
            value = fp[j]
    return value


def deskewed_points(ranges: np.ndarray, angles: np.ndarray | None, beam_times: np.ndarray,
                    history: OdometryHistory, frame_time: float,
                    directions: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Beams (valid ones only) as points in the robot frame at `frame_time`: each beam from
    the pose the robot had at its own time, so a turning or driving robot sees straight
    walls, and a late scan lines up with where the robot is now. `directions`: the cosine
    and sine of the angles, if the caller has them (the angles are not needed then)."""
    times = np.asarray(beam_times, dtype=float)
    if len(times) and np.all(times == times[0]):
        # a scan taken at one instant (no sweep), read late: one pose for every beam
        times = times[:1]
        both = np.array([history.xya_at(float(times[0])), history.xya_at(frame_time)])
    else:
        both = history.poses_at(np.append(times, frame_time))    # one lookup for the beams and the frame
    poses, (fx, fy, fa) = both[:-1], both[-1]
    frame = Pose(float(fx), float(fy), float(fa))
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    cos, sin = (np.cos(angles), np.sin(angles)) if directions is None else directions
    bx, by = ranges * cos, ranges * sin
    world = np.empty((len(ranges), 2))
    world[:, 0] = poses[:, 0] + c * bx - s * by
    world[:, 1] = poses[:, 1] + s * bx + c * by
    return frame.inverse().transform_points(world)
