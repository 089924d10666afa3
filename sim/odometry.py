"""Wheel odometry of a three-omni-wheel base with wheel-radius mismatch.

As in the course's simulator from 2020: each wheel's radius is off by a factor
1 + U(-drift, drift), so the twist the encoders report differs slightly from the true
one, and the integrated pose drifts away from the truth in a way that depends on how
the robot drives. The reading includes a power-on offset: PICO reports the distance
since it was switched on, never zero at the start of a run.

Two realism keys add to it (both off in the ideal profile, which then integrates exactly as
before): `noise`, white noise on each wheel's measured speed every physics step, of standard
deviation noise x |that wheel's speed| (so none when standing still, a random walk that grows
with the distance driven); and `redraw_s`, a fresh mismatch within ±drift every that many
seconds, as the course simulator did every 6 s.
"""
from __future__ import annotations

import math

import numpy as np

WHEEL_ANGLES = np.array([0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0])
WHEEL_BASE_RADIUS = 0.2  # m from the centre to each wheel; only the ratio matters


def wheel_matrix(angles: np.ndarray = WHEEL_ANGLES, radius: float = WHEEL_BASE_RADIUS) -> np.ndarray:
    """J: body twist (vx, vy, va) to the ground speed of each wheel's rolling direction."""
    return np.column_stack((-np.sin(angles), np.cos(angles), np.full(len(angles), radius)))


def measured_twist_matrix(scale: np.ndarray) -> np.ndarray:
    """M such that M @ true_twist is the twist the encoders report, given each wheel's
    true-radius / assumed-radius factor. With all factors 1 it is exactly the identity."""
    if np.all(scale == 1.0):
        return np.eye(3)
    jac = wheel_matrix()
    return np.linalg.solve(jac, np.diag(scale) @ jac)


class Odometry:
    """Integrates the reported twist the same way the physics integrates the true one."""

    def __init__(self, wheel_scale: np.ndarray, offset: tuple[float, float, float], noise: float = 0.0,
                 noise_rng: np.random.Generator | None = None, drift: float = 0.0, redraw_s: float = 0.0,
                 redraw_rng: np.random.Generator | None = None):
        self.set_scale(wheel_scale)
        self.offset = offset
        self.x = self.y = self.a = 0.0  # pose relative to the power-on offset
        self.noise, self.noise_rng = noise, noise_rng
        self.drift, self.redraw_s, self.redraw_rng = drift, redraw_s, redraw_rng
        self._jac = wheel_matrix()
        self._jac_inv = np.linalg.inv(self._jac)
        self._elapsed = 0.0
        self._next_redraw = redraw_s

    def set_scale(self, wheel_scale: np.ndarray) -> None:
        """Each wheel's true-radius / assumed-radius factor from now on."""
        self.scale = np.asarray(wheel_scale, dtype=float)
        self.matrix = measured_twist_matrix(self.scale)

    def integrate(self, vx: float, vy: float, va: float, dt: float) -> None:
        """One step of the true robot-frame twist (vx, vy, va) over dt."""
        twist = np.array((vx, vy, va))
        measured = self.matrix @ twist
        if self.noise > 0:
            wheel = self._jac @ twist
            measured = measured + self._jac_inv @ (self.noise * np.abs(wheel) * self.noise_rng.standard_normal(3))
        mvx, mvy, mva = measured.tolist()   # plain floats for the sums below (the same numbers)
        c, s = math.cos(self.a), math.sin(self.a)
        self.x += (c * mvx - s * mvy) * dt
        self.y += (s * mvx + c * mvy) * dt
        self.a += mva * dt
        if self.redraw_s > 0:
            self._elapsed += dt
            while self._elapsed >= self._next_redraw - 1e-9:
                self._next_redraw += self.redraw_s
                if self.drift > 0:
                    self.set_scale(1.0 + self.redraw_rng.uniform(-self.drift, self.drift, 3))

    def jump(self, dx: float, dy: float, da: float) -> None:
        """An injected fault: the reading (x, y, a) jumps by (dx, dy, da) while the robot
        stays where it is. The integrated pose lives in the offset's frame: rotate into it."""
        c, s = math.cos(self.offset[2]), math.sin(self.offset[2])
        self.x += c * dx + s * dy
        self.y += -s * dx + c * dy
        self.a += da

    def reading(self) -> tuple[float, float, float]:
        """offset ⊕ integrated pose, heading wrapped to [-pi, pi)."""
        ox, oy, oa = self.offset
        c, s = math.cos(oa), math.sin(oa)
        a = (oa + self.a + math.pi) % (2 * math.pi) - math.pi
        return ox + c * self.x - s * self.y, oy + s * self.x + c * self.y, a
