"""The simulated sensors between the world and the IO: when a scan or an odometry reading is
taken, what it reads, and when the robot first gets it.

- **Scan instants** fall on physics sub-steps: a scan is taken at the first sub-step at or after
  each multiple of 1 / rate (so at 36 Hz on 10 ms sub-steps the spacing is 20 or 30 ms, 27.8 ms on
  average). Its `timestamp` is that instant, the moment of its first beam (angle_min), as the
  Hokuyo stamps step 0.
- **Sweep**: beam k is cast from the true pose at timestamp + k / (beams - 1) * sweep_time,
  interpolated linearly between sub-steps (exact: a sub-step moves the robot at one constant
  velocity), so the scan is cast once its last beam's instant has passed. People and doors are
  taken as they stand then (they move millimetres in a sweep). The scan's `time_increment` says
  so: sweep_time / (beams - 1) seconds from one beam to the next.
- **Latency**: a reading taken at t is first returned at the first sub-step at or after
  t + latency (a scan not before its sweep has ended: t + max(latency, sweep_time)). When two
  become ready between two reads, the IO returns the newer one, as emc_system did.
- **Noise**: uniform U(-noise, noise) (the ideal laser, the same draws as ever) or Gaussian
  N(0, noise); then **mixed pixels**: each edge beam (true range more than EDGE_JUMP from a
  finite neighbour's), with probability mixed_pixels, reads a range drawn uniformly between its
  own surface and that neighbour's; then REP-117's ±inf; then the `laser_invalid` fault.

Every random stream is the simulator's, one per purpose, so that a realism key switched on
never changes the draws of another.
"""
from __future__ import annotations

from collections import deque
from typing import Callable

import numpy as np

from emc.geometry import Pose
from emc.io import LaserData, OdometryData
from sim.laser import beam_directions, cast, cast_swept
from sim.odometry import Odometry
from sim.scenario import Faults, LaserSpec

EPS_T = 1e-9        # s: time comparisons on sums of float sub-steps
EDGE_JUMP = 0.1     # m between neighbouring beams' true ranges: an edge (the contract's figure)
INVALID_VALUES = np.array([np.nan, np.inf, -np.inf, 0.0])


class DelayLine:
    """Readings in flight, each readable from its own time on."""

    def __init__(self) -> None:
        self._items: deque = deque()

    def push(self, ready_at: float, item) -> None:
        self._items.append((ready_at, item))

    def pop_ready(self, now: float):
        """The newest reading ready at `now` (older ready ones are dropped), else None."""
        ready = None
        while self._items and self._items[0][0] <= now + EPS_T:
            ready = self._items.popleft()[1]
        return ready


class PoseHistory:
    """The robot's true pose (heading unwrapped) after every sub-step, for as long as a sweep lasts."""

    def __init__(self, keep: float):
        self.keep = keep
        self._rows: deque = deque()

    def add(self, t: float, x: float, y: float, a: float) -> None:
        self._rows.append((t, x, y, a))
        while len(self._rows) > 2 and self._rows[1][0] < t - self.keep:
            self._rows.popleft()

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rows = np.array(self._rows)
        return tuple(np.interp(times, rows[:, 0], rows[:, k]) for k in (1, 2, 3))


def edge_mix(true: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Mixed pixels: a copy of the true ranges in which each edge beam, with probability
    `fraction`, reads a blend of its own surface and its neighbour's across the jump (the
    larger jump when both neighbours are across one). Only finite neighbours make an edge."""
    with np.errstate(invalid="ignore"):     # inf - inf between two beams with no return
        jump = np.abs(np.diff(true))
    jump = np.where(np.isfinite(jump), jump, 0.0)
    left = np.concatenate(([0.0], jump))      # |r[k] - r[k-1]|
    right = np.concatenate((jump, [0.0]))     # |r[k+1] - r[k]|
    edge = np.flatnonzero(np.maximum(left, right) > EDGE_JUMP)
    mixed = true.copy()
    if len(edge) == 0:
        return mixed
    chosen = edge[rng.random(len(edge)) < fraction]
    other = np.where(left[chosen] >= right[chosen], chosen - 1, chosen + 1)
    blend = rng.random(len(chosen))
    mixed[chosen] = true[chosen] + blend * (true[other] - true[chosen])
    return mixed


class ScanHits:
    """Where a scan's valid beams ended, in the world frame: the ground truth's laser points,
    made only when asked (they are drawn, not read every scan)."""

    def __init__(self, xs, ys, seen: np.ndarray, cos_beam: np.ndarray, sin_beam: np.ndarray, valid: np.ndarray):
        self._parts = (xs, ys, seen, cos_beam, sin_beam, valid)   # beam origins, valid ranges, all beams' directions

    def points(self) -> np.ndarray:
        """(V, 2) world points of the valid beams."""
        xs, ys, seen, cos_beam, sin_beam, valid = self._parts
        world = np.empty((len(seen), 2))
        world[:, 0] = xs + seen * cos_beam[valid]
        world[:, 1] = ys + seen * sin_beam[valid]
        return world


class Laser:
    """When scans are taken and when they are read; what each beam sees is `cast`'s."""

    def __init__(self, spec: LaserSpec, rate_hz: float, faults: Faults, physics_dt: float,
                 noise_rng: np.random.Generator, fault_rng: np.random.Generator, mixed_rng: np.random.Generator):
        self.spec = spec
        self.period = 1.0 / rate_hz
        self.increment = (spec.angle_max - spec.angle_min) / (spec.beams - 1)
        self.faults = faults
        self.noise_rng, self.fault_rng, self.mixed_rng = noise_rng, fault_rng, mixed_rng
        self.history = PoseHistory(spec.sweep_time + 2.0 * physics_dt) if spec.sweep_time > 0 else None
        self._next = 0.0
        self._sweeping: deque[float] = deque()  # instants of scans whose sweep is not over yet
        self._in_flight = DelayLine()

    def record_pose(self, t: float, x: float, y: float, a: float) -> None:
        if self.history is not None:
            self.history.add(t, x, y, a)

    def update(self, time: float, pose: Callable[[], Pose], segments: Callable[[], np.ndarray],
               people: Callable[[], np.ndarray]):
        """Take, cast and deliver what is due at `time`; the (LaserData, world points) newly
        readable, or None."""
        spec = self.spec
        if time >= self._next - EPS_T:
            self._next += self.period
            if not any(t0 <= time < t1 for t0, t1 in self.faults.laser_dropout):
                self._sweeping.append(time)
        while self._sweeping and time >= self._sweeping[0] + spec.sweep_time - EPS_T:
            t0 = self._sweeping.popleft()
            scan = self._scan(t0, pose, segments(), people())
            self._in_flight.push(t0 + max(spec.latency, spec.sweep_time), scan)
        return self._in_flight.pop_ready(time)

    def _scan(self, t0: float, pose: Callable[[], Pose], segments: np.ndarray, people: np.ndarray):
        spec = self.spec
        if self.history is None:
            p = pose()
            xs, ys = p.x, p.y
            directions = beam_directions(p.a, spec.angle_min, self.increment, spec.beams)
            true = cast((p.x, p.y), p.a, spec.angle_min, self.increment, spec.beams, segments, people, directions)
        else:
            xs, ys, heading = self.history.at(t0 + np.linspace(0.0, spec.sweep_time, spec.beams))
            directions = beam_directions(heading, spec.angle_min, self.increment, spec.beams)
            true = cast_swept(np.column_stack((xs, ys)), heading, spec.angle_min, self.increment, segments, people,
                              directions)
        cos_beam, sin_beam = directions   # each beam's world direction, cast's own
        if spec.mixed_pixels > 0:
            true = edge_mix(true, spec.mixed_pixels, self.mixed_rng)
        if spec.noise_model == "gaussian":
            ranges = true + self.noise_rng.normal(0.0, spec.noise, spec.beams)
        else:
            ranges = true + self.noise_rng.uniform(-spec.noise, spec.noise, spec.beams)
        ranges[true > spec.range_max] = np.inf          # REP-117: no return
        ranges[ranges < spec.range_min] = -np.inf        # REP-117: closer than the laser can see
        valid = np.isfinite(ranges)
        seen = ranges[valid]
        if self.history is not None:   # each beam from where the laser was at its instant
            xs, ys = xs[valid], ys[valid]
        world = ScanHits(xs, ys, seen, cos_beam, sin_beam, valid)
        fraction = self.faults.laser_invalid
        if fraction > 0:
            count = int(round(fraction * spec.beams))
            broken = self.fault_rng.choice(spec.beams, size=count, replace=False)
            ranges[broken] = self.fault_rng.choice(INVALID_VALUES, size=count)
        # a sweeping laser says when each beam was taken (ROS's time_increment); the ideal one leaves it out
        sweep = {"time_increment": spec.sweep_time / (spec.beams - 1)} if spec.sweep_time > 0 else {}
        data = LaserData(spec.range_min, spec.range_max, spec.angle_min, spec.angle_max,
                         self.increment, t0, ranges.astype(np.float32), **sweep)
        return data, world


class OdometrySensor:
    """Odometry readings at a fixed rate, each first readable `latency` after its pose."""

    def __init__(self, odometry: Odometry, rate_hz: float, latency: float):
        self.odometry = odometry
        self.period = 1.0 / rate_hz
        self.latency = latency
        self._next = 0.0
        self._in_flight = DelayLine()

    def update(self, time: float) -> OdometryData | None:
        if time >= self._next - EPS_T:
            self._in_flight.push(time + self.latency, OdometryData(*self.odometry.reading(), timestamp=time))
            self._next += self.period
        return self._in_flight.pop_ready(time)
