"""The simulator's doors: shut doorways, request doors that slide open when asked, doors that
shut during the run (world-format.md, `closed_doors`, `request_doors`, `faults.close_door`).

A shut door is a static pymunk segment across its doorway, which the laser sees and the
robot collides with. A request door opens when the robot calls `send_open_door_request()`
while it stands in front of it (`in_front_of_doorway`: the course simulator's rule from 2017
on): it slides along its line towards the doorway's second point over `OPENING_TIME`, its
shut part shrinking from the first point, and then stays open. The segment is rebuilt at
every update, so both the laser and the collision check see the door where it is.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import pymunk

REQUEST_REACH = 1.0   # m: the robot's centre at most this far from the doorway's line, square to it
OPENING_TIME = 1.0    # s a request door takes to slide fully open
TIME_TOL = 1e-9       # s: time comparisons on sums of float sub-steps


def in_front_of_doorway(centre: np.ndarray, doorway: np.ndarray, reach: float = REQUEST_REACH) -> bool:
    """The point `centre` within `reach` of the doorway's line (measured square to it, on either
    side) and within half the doorway's width of its midpoint along it."""
    a, b = np.asarray(doorway, dtype=float)
    width = float(np.linalg.norm(b - a))
    along_unit = (b - a) / width
    rel = np.asarray(centre, dtype=float) - (a + b) / 2
    along = float(rel @ along_unit)
    across = float(rel[0] * along_unit[1] - rel[1] * along_unit[0])
    return abs(across) <= reach and abs(along) <= width / 2


def shut_part(doorway: np.ndarray, open_fraction: float) -> np.ndarray:
    """(2, 2): the part of the doorway a door slid `open_fraction` (0..1) of the way open still
    blocks: from the first point moved that share towards the second, to the second."""
    a, b = np.asarray(doorway, dtype=float)
    return np.array([a + open_fraction * (b - a), b])


class Doors:
    """Every doorway's door in a pymunk space: shut, opening (since a request), or open.

    `add_clear(shape)` adds a static shape to the space unless it would touch the robot (then
    it returns False and adds nothing): a door never shuts onto the robot.
    """

    def __init__(self, space: pymunk.Space, doorways: np.ndarray, request_doors: tuple[int, ...],
                 add_clear: Callable[[pymunk.Shape], bool]):
        self.space = space
        self.doorways = np.asarray(doorways, dtype=float).reshape(-1, 2, 2)
        self.request_doors = frozenset(request_doors)
        self._add_clear = add_clear
        self._shapes: dict[int, pymunk.Segment] = {}
        self._segments: dict[int, np.ndarray] = {}   # the part of each door that blocks now
        self._opening: dict[int, float] = {}          # door -> when it started opening
        self.version = 0                              # changes whenever a door moves

    def is_shut(self, door: int) -> bool:
        """The door blocks its whole doorway and is not opening."""
        return door in self._shapes and door not in self._opening

    def shut(self, door: int) -> bool:
        """Shut the whole doorway now, unless that would touch the robot (False: try again
        later). A door that is opening stops and shuts."""
        if self.is_shut(door):
            return True
        segment = self.doorways[door]
        shape = pymunk.Segment(self.space.static_body, tuple(segment[0]), tuple(segment[1]), 0.0)
        if not self._add_clear(shape):
            return False
        self._remove(door)
        self._opening.pop(door, None)
        self._shapes[door] = shape
        self._segments[door] = segment.copy()
        self.version += 1
        return True

    def request(self, t: float, centre: np.ndarray) -> list[int]:
        """An open-door request at time t from a robot centred at `centre`: every request door
        still shut with the robot in front of it starts opening. Returns those doors."""
        opened = [d for d in sorted(self.request_doors)
                  if self.is_shut(d) and in_front_of_doorway(centre, self.doorways[d])]
        for door in opened:
            self._opening[door] = t
        return opened

    def update(self, t: float) -> None:
        """Move every opening door to where it is at time t; a door fully open is removed."""
        for door, since in list(self._opening.items()):
            fraction = min(1.0, max(0.0, (t - since) / OPENING_TIME))
            if fraction == 0.0:
                continue
            self._remove(door)
            if t >= since + OPENING_TIME - TIME_TOL:
                del self._opening[door]
            else:
                part = shut_part(self.doorways[door], fraction)
                shape = pymunk.Segment(self.space.static_body, tuple(part[0]), tuple(part[1]), 0.0)
                self.space.add(shape)  # shrinking within its old place: it never reaches the robot
                self._shapes[door] = shape
                self._segments[door] = part
            self.version += 1

    def segments(self) -> np.ndarray:
        """(K, 2, 2): what blocks now of every door, in door order."""
        if not self._segments:
            return np.zeros((0, 2, 2))
        return np.stack([self._segments[d] for d in sorted(self._segments)])

    def blocking(self) -> list[int]:
        """The doors that block now, in door order: `segments()` row by row."""
        return sorted(self._segments)

    def _remove(self, door: int) -> None:
        shape = self._shapes.pop(door, None)
        if shape is not None:
            self.space.remove(shape)
            del self._segments[door]
