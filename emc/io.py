"""The course's PICO IO interface (`emc::IO`, `emc::LaserData`, ...) in Python.

Field names follow emc_system; method names are its C++ names in snake case. Readers
return the new reading, or None when nothing new arrived since the last call. Code
takes the beam count and angles from each scan, never from constants: the simulator
and the real robot differ.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class LaserData:
    range_min: float
    range_max: float
    angle_min: float
    angle_max: float
    angle_increment: float
    timestamp: float    # when the first beam (at angle_min) was taken
    ranges: np.ndarray  # float32; ranges[0] is at angle_min (the robot's right side)
    # seconds from one beam to the next (ROS LaserScan's time_increment; the course's LaserData
    # had none): a sweeping laser takes beam k at timestamp + k * time_increment. 0: all at once
    time_increment: float = 0.0

    def angles(self) -> np.ndarray:
        """The angle of every beam in the robot frame."""
        return self.angle_min + self.angle_increment * np.arange(len(self.ranges))

    def field_of_view(self) -> tuple[float, float]:
        """The angles of the first and the last beam (robot frame)."""
        return self.angle_min, self.angle_min + self.angle_increment * (len(self.ranges) - 1)


@dataclass(frozen=True)
class OdometryData:
    x: float
    y: float
    a: float
    timestamp: float


class Clock(Protocol):
    """The time an IO lives in: the simulator's, or the wall clock on a robot."""

    def now(self) -> float: ...

    def sleep_until(self, t: float) -> None: ...


class IO(Protocol):
    clock: Clock

    def read_laser_data(self) -> LaserData | None: ...

    def read_odometry_data(self) -> OdometryData | None: ...

    def send_base_reference(self, vx: float, vy: float, va: float) -> None: ...

    def speak(self, text: str) -> None: ...

    def send_open_door_request(self) -> None:
        """`sendOpendoorRequest`: ask for the door the robot stands in front of to open."""
        ...

    def ok(self) -> bool: ...


class Rate:
    """`emc::Rate`: `sleep()` returns at the next multiple of 1/hz on the IO's clock.

    On the simulator's clock one call advances the simulation by one tick, as fast as
    the CPU allows (or paced to the wall clock when the simulator runs in real time).
    A tick that overran its slot is not made up: the next deadline moves on.
    """

    def __init__(self, hz: float, clock: Clock):
        if not hz > 0:
            raise ValueError(f"rate must be positive, got {hz}")
        self.period = 1.0 / hz
        self.clock = clock
        self._next = clock.now() + self.period

    def sleep(self) -> None:
        now = self.clock.now()
        if self._next < now - 1e-9:  # overran: skip the slots already missed
            self._next += self.period * math.ceil((now - self._next) / self.period)
        self.clock.sleep_until(self._next)
        self._next += self.period
