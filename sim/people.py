"""People who walk a path to its end and back, for ever, at a constant speed."""
from __future__ import annotations

import bisect

import numpy as np


class Walker:
    """Position along a polyline walked forth and back; `advance` moves it by a distance."""

    def __init__(self, path: np.ndarray):
        path = np.asarray(path, dtype=float).reshape(-1, 2)
        # repeated points would make zero-length legs with no direction
        keep = np.concatenate(([True], np.any(np.diff(path, axis=0) != 0.0, axis=1)))
        self.path = path[keep]
        seg = np.diff(self.path, axis=0)
        self.lengths = np.hypot(seg[:, 0], seg[:, 1]) if len(seg) else np.zeros(0)
        self.cumulative = np.concatenate(([0.0], np.cumsum(self.lengths)))
        self.total = float(self.cumulative[-1])
        self.s = 0.0  # distance walked, modulo a full round trip
        # plain floats for the per-step lookups: numpy's overhead dominates on 2-vectors
        self._starts = [tuple(p) for p in self.path[:-1].tolist()]
        self._dirs = [tuple(d) for d in (seg / self.lengths[:, None]).tolist()] if len(seg) else []
        self._cum = self.cumulative.tolist()
        self._start = tuple(self.path[0].tolist())

    def _point_at(self, d: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """Position and unit walking direction at distance d along the path (0..total)."""
        i = min(max(bisect.bisect_right(self._cum, d) - 1, 0), len(self._dirs) - 1)
        (x, y), (dx, dy) = self._starts[i], self._dirs[i]
        along = d - self._cum[i]
        return (x + dx * along, y + dy * along), (dx, dy)

    def where(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Where the person is and which way they walk (zero vector for a person standing), as
        plain floats for the simulator's every sub-step."""
        if self.total == 0.0:
            return self._start, (0.0, 0.0)
        if self.s <= self.total:
            return self._point_at(self.s)
        position, (dx, dy) = self._point_at(2.0 * self.total - self.s)
        return position, (-dx, -dy)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """`where` as arrays."""
        position, direction = self.where()
        return np.array(position), np.array(direction)

    def advance(self, distance: float) -> None:
        if self.total > 0.0:
            self.s = (self.s + distance) % (2.0 * self.total)
