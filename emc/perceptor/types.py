"""What the perceptor makes of the laser: walls, corners, doors, the exit, the local map.

Plain dataclasses so that every algorithm module can be tested alone. Coordinates are
metres; `Wall`s from `scan.fit_walls` are in the robot frame, those of the `LocalMap`
in the zero frame (the odometry frame of the first reading).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np


@dataclass
class Wall:
    start: np.ndarray          # (2,) float
    end: np.ndarray            # (2,) float
    n_points: int              # laser points behind it (summed over scans once merged)
    seen: int = 1              # scans that confirmed it (local map only)
    last_seen: float = 0.0     # time of the last confirmation (local map only)

    @property
    def length(self) -> float:
        return float(np.hypot(*(self.end - self.start)))

    @property
    def direction(self) -> np.ndarray:
        d = self.end - self.start
        return d / max(float(np.hypot(*d)), 1e-12)

    @property
    def angle(self) -> float:
        d = self.end - self.start
        return float(np.arctan2(d[1], d[0]))


class CornerKind(Enum):
    CONVEX = "convex"      # the walls meet in a corner pointing at the robot (a door jamb)
    CONCAVE = "concave"    # the robot sees it from inside (a room corner)
    LOOSE = "loose"        # a wall end connected to nothing


@dataclass
class Corner:
    position: np.ndarray       # (2,) float
    kind: CornerKind
    walls: tuple[int, ...]     # indices into LocalMap.walls of the wall(s) ending here
    ends: tuple[int, ...]      # which end of each wall: 0 start, 1 end


@dataclass
class Door:
    """An opening the robot may drive through: between two points, crossing the wall line.

    Doors are tracked over time: each scan that looks through the opening votes it open
    (the beams go on well past it) or closed (they stop at it)."""
    a: np.ndarray              # (2,) one side of the opening
    b: np.ndarray              # (2,) the other side
    certain: bool              # two convex corners (a door) or weaker evidence (a possible door)
    evidence: str              # e.g. "convex+convex", "convex+loose", "loose+loose", "loose+wall"
    axis: np.ndarray | None = None  # (2,) unit normal pointing out of the room (away from where the robot saw it from)
    open_votes: int = 0
    closed_votes: int = 0
    last_seen: float = 0.0

    @property
    def is_open(self) -> bool:
        """Seen through more often than seen shut, and at least twice."""
        return self.open_votes >= 2 and self.open_votes > 2 * self.closed_votes

    @property
    def centre(self) -> np.ndarray:
        return (self.a + self.b) / 2.0

    @property
    def width(self) -> float:
        return float(np.hypot(*(self.b - self.a)))


@dataclass
class Exit:
    """A corridor: its entrance, its axis (unit vector pointing out of the room), its width,
    and how far along the axis its walls were seen to reach (past that, it is open)."""
    entrance: np.ndarray       # (2,) the middle of the corridor's mouth
    axis: np.ndarray           # (2,) unit vector, out of the room
    width: float
    length_seen: float         # m along the axis from the entrance to the farthest wall end seen
    open_end: bool             # the corridor's walls end in loose ends (it leads out)


@dataclass
class LocalMap:
    walls: list[Wall] = field(default_factory=list)
    corners: list[Corner] = field(default_factory=list)
    doors: list[Door] = field(default_factory=list)
    exit: Exit | None = None
