"""How a run is judged, from ground truth (world-format.md, "How a run is judged")."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

VISIT_HEADING_TOLERANCE = 0.35  # rad, the contract's bound on facing a cabinet


def point_in_polygon(point: np.ndarray, polygon: np.ndarray) -> bool:
    """Even-odd rule; points on an edge count as inside."""
    x, y = float(point[0]), float(point[1])
    px, py = polygon[:, 0], polygon[:, 1]
    qx, qy = np.roll(px, -1), np.roll(py, -1)
    # on an edge?
    cross = (qx - px) * (y - py) - (qy - py) * (x - px)
    within = (np.minimum(px, qx) - 1e-12 <= x) & (x <= np.maximum(px, qx) + 1e-12) \
        & (np.minimum(py, qy) - 1e-12 <= y) & (y <= np.maximum(py, qy) + 1e-12)
    if np.any((np.abs(cross) < 1e-12) & within):
        return True
    straddles = (py > y) != (qy > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = px + (y - py) * (qx - px) / (qy - py)
    return bool(np.count_nonzero(straddles & (x < x_cross)) % 2)


def is_visit(x: float, y: float, a: float, square: np.ndarray, front: np.ndarray) -> bool:
    """The robot's centre in the cabinet's visit square, facing the front's midpoint."""
    if not point_in_polygon(np.array((x, y)), square):
        return False
    mid = front.mean(axis=0)
    bearing = math.atan2(mid[1] - y, mid[0] - x)
    return abs((bearing - a + math.pi) % (2 * math.pi) - math.pi) <= VISIT_HEADING_TOLERANCE


def side_of_line(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Sign of each point's side of the (infinite) line through the two points of `line`."""
    (x1, y1), (x2, y2) = line
    return np.sign((x2 - x1) * (points[:, 1] - y1) - (y2 - y1) * (points[:, 0] - x1))


def past_finish_line(footprint_world: np.ndarray, line: np.ndarray, start_xy: np.ndarray) -> bool:
    """The whole footprint on the far side of the finish line from the start."""
    start_side = side_of_line(np.asarray(start_xy, dtype=float).reshape(1, 2), line)[0]
    sides = side_of_line(footprint_world, line)
    return bool(start_side != 0 and np.all(sides == -start_side))


def visits_satisfy(requested: list[int], visited: list[int]) -> bool:
    """Requested cabinets visited in the requested order: the visits, with a repeated
    speak at the same cabinet counted once, are exactly the requested sequence."""
    collapsed = [c for i, c in enumerate(visited) if i == 0 or visited[i - 1] != c]
    return collapsed == list(requested)


@dataclass
class Standstill:
    """The longest stretch with the true speed under both thresholds."""
    speed: float
    turn: float
    current: float = 0.0
    longest: float = 0.0

    def update(self, linear_speed: float, angular_speed: float, dt: float) -> None:
        if linear_speed < self.speed and abs(angular_speed) < self.turn:
            self.current += dt
            self.longest = max(self.longest, self.current)
        else:
            self.current = 0.0


@dataclass
class LocalizationError:
    """Errors of the robot's map-frame pose estimate against the truth, tick by tick."""
    position: list[float] = field(default_factory=list)
    heading: list[float] = field(default_factory=list)
    time: list[float] = field(default_factory=list)   # simulated time of each

    def add(self, estimate: tuple[float, float, float], truth: tuple[float, float, float], time: float) -> None:
        self.position.append(math.hypot(estimate[0] - truth[0], estimate[1] - truth[1]))
        self.heading.append(abs((estimate[2] - truth[2] + math.pi) % (2 * math.pi) - math.pi))
        self.time.append(time)

    def trace(self, period: float) -> list[list[float]]:
        """[[t, position error], ...]: the error about every `period` seconds (the worst of
        each period, so that a short peak is not sampled away), for plots."""
        if not self.position:
            return []
        t, e = np.asarray(self.time), np.asarray(self.position)
        bins = np.floor((t - t[0]) / period).astype(int)
        starts = np.flatnonzero(np.r_[True, bins[1:] != bins[:-1]])
        worst = np.maximum.reduceat(e, starts)
        return [[round(float(a), 3), round(float(b), 5)] for a, b in zip(t[starts], worst)]

    def summary(self) -> dict:
        if not self.position:
            return {"ticks": 0, "mean_pos_err_m": None, "max_pos_err_m": None,
                    "mean_heading_err_rad": None, "max_heading_err_rad": None}
        return {"ticks": len(self.position),
                "mean_pos_err_m": float(np.mean(self.position)), "max_pos_err_m": float(np.max(self.position)),
                "mean_heading_err_rad": float(np.mean(self.heading)),
                "max_heading_err_rad": float(np.max(self.heading))}
