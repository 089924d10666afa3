"""Poses and the few rigid-body operations every block needs (REP-103: x forward, y left)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


# PICO's footprint in its own frame: x in [-0.1, 0.1], y in [-0.2, 0.2] (the contract's default)
FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y = 0.1, 0.2


def wrap_angle(a: float | np.ndarray) -> float | np.ndarray:
    """The angle in [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose:
    x: float = 0.0
    y: float = 0.0
    a: float = 0.0

    def compose(self, other: "Pose") -> "Pose":
        """self ⊕ other: `other`, given in this pose's frame, in the parent frame."""
        c, s = math.cos(self.a), math.sin(self.a)
        return Pose(self.x + c * other.x - s * other.y, self.y + s * other.x + c * other.y,
                    wrap_angle(self.a + other.a))

    def inverse(self) -> "Pose":
        c, s = math.cos(self.a), math.sin(self.a)
        return Pose(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_angle(-self.a))

    def relative_to(self, origin: "Pose") -> "Pose":
        """This pose seen from `origin` (origin⁻¹ ⊕ self)."""
        return origin.inverse().compose(self)

    def transform_points(self, points: np.ndarray) -> np.ndarray:
        """Points (N, 2) given in this pose's frame, in the parent frame."""
        c, s = math.cos(self.a), math.sin(self.a)
        pts = np.asarray(points, dtype=float)
        px, py = pts[:, 0], pts[:, 1]
        out = np.empty((len(pts), 2))   # filled by column: np.column_stack costs more than the arithmetic
        out[:, 0] = self.x + c * px - s * py
        out[:, 1] = self.y + s * px + c * py
        return out

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.a)
