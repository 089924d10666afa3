"""People who walk a path to its end and back, for ever, at a constant speed."""
from __future__ import annotations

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

    def _point_at(self, d: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and unit walking direction at distance d along the path (0..total)."""
        i = int(np.clip(np.searchsorted(self.cumulative, d, side="right") - 1, 0, len(self.lengths) - 1))
        direction = (self.path[i + 1] - self.path[i]) / self.lengths[i]
        return self.path[i] + direction * (d - self.cumulative[i]), direction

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
