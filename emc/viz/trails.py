"""What the picture needs of the past: where the robot really drove, where it believed it was,
and the fit (the zero frame on the map) over time.

`run_trial` calls `Trails.record` every tick; it only compares and appends (no drawing), and
only when the robot has moved `trail_step_m` or the fit has changed `fit_step_m` /
`fit_step_rad`, into numpy buffers that double when full, so a long run stays cheap.

Why the fit over time: the local map is merged in the zero frame, the frame of odometry that
drifts. A wall seen a minute ago sits in the zero frame where that minute's odometry put it,
and the fit of that minute (not today's) takes it onto the map. Drawn with today's fit, old
walls look skewed although the robot is localised to a millimetre; drawn with the fit of
when each was last seen, a good fit looks good.
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import VizConfig
from emc.geometry import Pose
from emc.world_model import WorldModel

INITIAL_ROWS = 256


class _Rows:
    """A growing (n, k) float array: appends are amortised O(1)."""

    def __init__(self, columns: int):
        self._data = np.empty((INITIAL_ROWS, columns))
        self.n = 0
        self.last: tuple[float, ...] | None = None

    def append(self, *values: float) -> None:
        if self.n == len(self._data):
            self._data = np.concatenate((self._data, np.empty_like(self._data)))
        self._data[self.n] = values
        self.n += 1
        self.last = values                    # plain floats: every tick compares with it

    @property
    def rows(self) -> np.ndarray:
        return self._data[: self.n]


class Trail:
    """Timed positions (t, x, y), a new one once the robot is `step` metres from the last."""

    def __init__(self, step: float):
        self.step = float(step)
        self._rows = _Rows(3)

    def add(self, t: float, x: float, y: float) -> None:
        last = self._rows.last
        if last is None or math.hypot(x - last[1], y - last[2]) >= self.step:
            self._rows.append(t, x, y)

    @property
    def times(self) -> np.ndarray:
        return self._rows.rows[:, 0]

    @property
    def points(self) -> np.ndarray:
        """(n, 2) x, y."""
        return self._rows.rows[:, 1:]

    def __len__(self) -> int:
        return self._rows.n


class FitHistory:
    """The zero frame's pose on the map (`world.map_from_zero`) over time: (t, x, y, a) rows,
    a new one when it moved `step_m` or turned `step_rad` since the last."""

    def __init__(self, step_m: float, step_rad: float):
        self.step_m, self.step_rad = float(step_m), float(step_rad)
        self._rows = _Rows(4)

    def add(self, t: float, fit: Pose) -> None:
        last = self._rows.last
        if (last is None or math.hypot(fit.x - last[1], fit.y - last[2]) >= self.step_m
                or abs(math.remainder(fit.a - last[3], 2 * math.pi)) >= self.step_rad):
            self._rows.append(t, fit.x, fit.y, fit.a)

    def __len__(self) -> int:
        return self._rows.n

    def at(self, times: np.ndarray) -> np.ndarray:
        """(n, 3) x, y, a: the fit in force at each time (the last kept at or before it; the
        first for times before any). Call only when there is at least one."""
        rows = self._rows.rows
        k = np.searchsorted(rows[:, 0], np.asarray(times, dtype=float), side="right") - 1
        return rows[np.clip(k, 0, len(rows) - 1), 1:]


class Trails:
    """The true trail, the believed trail (zero frame) and the fit history of one run."""

    def __init__(self, config: VizConfig):
        self.true = Trail(config.trail_step_m)
        self.believed = Trail(config.trail_step_m)     # world.pose: the zero frame, odometry
        self.fits = FitHistory(config.fit_step_m, config.fit_step_rad)

    def record(self, world: WorldModel, true_pose: Pose | None) -> None:
        """This tick's poses; cheap enough for every tick."""
        t = world.time
        if true_pose is not None:
            self.true.add(t, true_pose.x, true_pose.y)
        if world.zero_pose is not None:                # odometry has arrived: world.pose means something
            self.believed.add(t, world.pose.x, world.pose.y)
        if world.map_from_zero is not None:
            self.fits.add(t, world.map_from_zero)

    def zero_to_map(self, times: np.ndarray, now: Pose) -> np.ndarray:
        """(n, 3): the zero frame's pose on the map at each time; `now` when there is no fit yet."""
        if len(self.fits):
            return self.fits.at(times)
        return np.tile(np.array(now.as_tuple(), dtype=float), (len(np.atleast_1d(times)), 1))

    def estimated(self, now: Pose) -> np.ndarray:
        """(n, 2): where the robot believed it was, on the map (each point with its time's fit)."""
        return transform_each(self.zero_to_map(self.believed.times, now), self.believed.points)


def transform_each(poses: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Point i (n, 2), given in frame poses[i] (n, 3: x, y, a), in the parent frame."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    return np.column_stack((poses[:, 0] + c * pts[:, 0] - s * pts[:, 1], poses[:, 1] + s * pts[:, 0] + c * pts[:, 1]))
