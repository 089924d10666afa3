"""Where the robot was a moment ago: the recent odometry poses, for scans that arrive late.

A scan is taken at its `timestamp` and read a latency later, while the robot drives on; a
sweeping laser takes each beam at its own instant. To put the beams where they were, the
perceptor asks this history for the robot's pose (zero frame) at any recent time: linear
between readings, the last one's motion carried on a little past the newest, and the
oldest kept for anything older.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from emc.geometry import Pose, wrap_angle


class OdometryHistory:
    def __init__(self, span: float, extrapolate: float):
        self.span = span                # s of poses kept behind the newest
        self.extrapolate = extrapolate  # s the newest motion is carried on past the newest pose
        self._samples: deque[tuple[float, float, float, float]] = deque()

    def add(self, t: float, pose: Pose) -> None:
        if self._samples and t <= self._samples[-1][0]:
            self._samples.pop()         # a repeated or older stamp: the newest reading wins
        self._samples.append((t, pose.x, pose.y, pose.a))
        while len(self._samples) > 2 and self._samples[1][0] < t - self.span:
            self._samples.popleft()

    def clear(self) -> None:
        self._samples.clear()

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

    def pose_at(self, t: float) -> Pose:
        x, y, a = self.poses_at(np.array([t]))[0]
        return Pose(float(x), float(y), float(a))


def deskewed_points(ranges: np.ndarray, angles: np.ndarray, beam_times: np.ndarray,
                    history: OdometryHistory, frame_time: float) -> np.ndarray:
    """Beams (valid ones only) as points in the robot frame at `frame_time`: each beam from
    the pose the robot had at its own time, so a turning or driving robot sees straight
    walls, and a late scan lines up with where the robot is now."""
    times = np.asarray(beam_times, dtype=float)
    if len(times) and np.all(times == times[0]):
        # a scan taken at one instant (no sweep), read late: one pose for every beam
        times = times[:1]
    both = history.poses_at(np.append(times, frame_time))    # one lookup for the beams and the frame
    poses, (fx, fy, fa) = both[:-1], both[-1]
    frame = Pose(float(fx), float(fy), float(fa))
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    bx, by = ranges * np.cos(angles), ranges * np.sin(angles)
    world = np.empty((len(ranges), 2))
    world[:, 0] = poses[:, 0] + c * bx - s * by
    world[:, 1] = poses[:, 1] + s * bx + c * by
    return frame.inverse().transform_points(world)
