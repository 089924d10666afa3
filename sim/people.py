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

    def _point_at(self, d: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and unit walking direction at distance d along the path (0..total)."""
        i = min(max(bisect.bisect_right(self._cum, d) - 1, 0), len(self._dirs) - 1)
        (x, y), (dx, dy) = self._starts[i], self._dirs[i]
        along = d - self._cum[i]
        return np.array((x + dx * along, y + dy * along)), np.array((dx, dy))

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the person is and which way they walk (zero vector for a person standing)."""
        if self.total == 0.0:
            return self.path[0].copy(), np.zeros(2)
        if self.s <= self.total:
            return self._point_at(self.s)
        position, direction = self._point_at(2.0 * self.total - self.s)
        return position, -direction

    def advance(self, distance: float) -> None:
        if self.total > 0.0:
            self.s = (self.s + distance) % (2.0 * self.total)
