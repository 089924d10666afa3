"""What a recorded laser is like: its rate, its range noise, how many readings are no
reading at all, and how often an edge gives a "mixed pixel".

These are measured on recordings (the 243 static PICO scans of 2019-05-07, or any bag)
so that the simulator's laser can be compared with, and tuned to, the real one. Every
function takes plain arrays (ranges: (scans, beams)), so a list of simulated `LaserData`
goes through `ranges_of` and then the same functions: the same yardstick for both.

Definitions (the constants below name the thresholds):
- invalid reading: NaN, ±inf, below range_min or above range_max (0 is below range_min);
- edge: two neighbouring beams whose ranges differ by more than EDGE_JUMP;
- range noise: for a robot standing still, each beam's standard deviation over the scans
  (its valid readings only), for beams away from edges (an edge beam flips between two
  surfaces, which is not noise); reported as the median over those beams;
- mixed pixel: a beam between an edge's two surfaces, farther than `margin` from both:
  the laser's spot fell on both surfaces and it reported a blend, a point in mid-air.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from emc.io import LaserData

EDGE_JUMP = 0.1           # m between neighbouring beams: an edge (a wall 2 m off, 0.25 deg beams, changes
                          # by less than this a beam up to ~85 deg incidence)
MIN_VALID_SHARE = 0.5     # a beam valid in fewer than this share of the scans has no noise figure
MIN_READINGS = 2          # and a standard deviation needs at least two readings
MIXED_MARGIN = 0.03       # m: a beam this close to one of the edge's surfaces is on that surface (3x the
                          # simulator's ±1 cm noise; the real laser's is smaller, see `range_noise`)
P_LOW, P_HIGH = 5, 95     # the percentiles of the stamp spacing that are reported
MS, MM = 1000.0, 1000.0   # seconds -> milliseconds, metres -> millimetres


@dataclass(frozen=True)
class StampSpacing:
    """The time between consecutive scans."""
    intervals: int         # number of spacings (scans - 1)
    median_ms: float
    p5_ms: float
    p95_ms: float
    rate_hz: float         # scans per second over the whole recording: (scans - 1) / (last - first)


@dataclass(frozen=True)
class RangeNoise:
    """Per-beam range noise of a standing robot."""
    median_std_mm: float   # median over the beams used of each beam's standard deviation
    beams_used: int        # beams valid often enough and away from edges
    beams: int             # beams per scan
    scans: int


@dataclass(frozen=True)
class ReadingQuality:
    """How many readings are no reading, and how many are mixed pixels."""
    readings: int          # scans x beams
    invalid: int
    mixed: int

    @property
    def invalid_fraction(self) -> float:
        return self.invalid / self.readings if self.readings else 0.0

    @property
    def mixed_fraction(self) -> float:
        return self.mixed / self.readings if self.readings else 0.0


def ranges_of(scans: Sequence[LaserData]) -> tuple[np.ndarray, float, float]:
    """(scans, beams) float64 ranges and the range limits of a list of scans of one laser."""
    if not scans:
        raise ValueError("no scans")
    beams = {len(s.ranges) for s in scans}
    if len(beams) != 1:
        raise ValueError(f"the scans differ in beam count: {sorted(beams)}")
    ranges = np.stack([np.asarray(s.ranges, dtype=float) for s in scans])
    return ranges, float(scans[0].range_min), float(scans[0].range_max)


def valid_mask(ranges: np.ndarray, range_min: float, range_max: float) -> np.ndarray:
    """True where a reading is a usable range (finite, within [range_min, range_max])."""
    r = np.asarray(ranges, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.isfinite(r) & (r >= range_min) & (r <= range_max)


def stamp_spacing(stamps: np.ndarray) -> StampSpacing:
    """The spacing of the stamps (seconds, in time order)."""
    t = np.asarray(stamps, dtype=float)
    if len(t) < 2:
        raise ValueError("the spacing of stamps needs at least two of them")
    dt = np.diff(t) * MS
    span = float(t[-1] - t[0])
    rate = (len(t) - 1) / span if span > 0 else float("inf")
    return StampSpacing(len(dt), float(np.median(dt)), float(np.percentile(dt, P_LOW)),
                        float(np.percentile(dt, P_HIGH)), rate)


def edge_beams(profile: np.ndarray) -> np.ndarray:
    """True for each beam of one scan (or a per-beam median profile) whose range differs by
    more than EDGE_JUMP from a neighbour's, or whose neighbour has no range (NaN)."""
    p = np.asarray(profile, dtype=float)
    with np.errstate(invalid="ignore"):
        jump = ~(np.abs(np.diff(p)) <= EDGE_JUMP)   # NaN counts as a jump: nothing known there
    edge = np.zeros(len(p), dtype=bool)
    edge[:-1] |= jump
    edge[1:] |= jump
    return edge


def range_noise(ranges: np.ndarray, range_min: float, range_max: float) -> RangeNoise:
    """The per-beam noise of scans taken standing still (see the module's definitions)."""
    r = np.asarray(ranges, dtype=float)
    if r.ndim != 2 or r.shape[0] < MIN_READINGS:
        raise ValueError(f"range noise needs (scans >= {MIN_READINGS}, beams) ranges, got {r.shape}")
    ok = valid_mask(r, range_min, range_max)
    readings = np.where(ok, r, np.nan)
    count = ok.sum(axis=0)
    usable = (count >= max(MIN_READINGS, MIN_VALID_SHARE * r.shape[0]))
    with warnings.catch_warnings():
        # a beam with no valid reading has no median and no spread: NaN says so, and it goes unused
        warnings.simplefilter("ignore", RuntimeWarning)
        profile = np.nanmedian(readings, axis=0)
        std = np.nanstd(readings, axis=0, ddof=1)
    usable &= ~edge_beams(profile)
    median = float(np.median(std[usable]) * MM) if usable.any() else float("nan")
    return RangeNoise(median, int(usable.sum()), r.shape[1], r.shape[0])


def mixed_pixel_mask(ranges: np.ndarray, range_min: float, range_max: float,
                     margin: float = MIXED_MARGIN) -> np.ndarray:
    """True for each reading (scans, beams) between the two surfaces of an edge.

    Beam i is checked when its neighbours i-1 and i+1 differ by more than EDGE_JUMP. Each
    neighbour's surface is carried on to beam i in a straight line from the beam beyond it
    (i-2, i+2) when that one lies on the same surface, so that a wall seen at a steep angle,
    whose range changes by centimetres a beam, is not taken for a blend."""
    r = np.atleast_2d(np.asarray(ranges, dtype=float))
    ok = valid_mask(r, range_min, range_max)
    v = np.where(ok, r, np.nan)
    mixed = np.zeros(r.shape, dtype=bool)
    if r.shape[1] < 5:
        return mixed
    left2, left, mid, right, right2 = (v[:, k:r.shape[1] - 4 + k] for k in range(5))
    with np.errstate(invalid="ignore"):
        edge = np.abs(right - left) > EDGE_JUMP
        left_s = np.where(np.abs(left - left2) <= EDGE_JUMP, 2.0 * left - left2, left)
        right_s = np.where(np.abs(right - right2) <= EDGE_JUMP, 2.0 * right - right2, right)
        near, far = np.fmin(left_s, right_s), np.fmax(left_s, right_s)
        between = (mid > near + margin) & (mid < far - margin)
    mixed[:, 2:-2] = edge & between
    return mixed


def reading_quality(ranges: np.ndarray, range_min: float, range_max: float,
                    margin: float = MIXED_MARGIN) -> ReadingQuality:
    """Counts of invalid readings and of mixed pixels over all readings."""
    r = np.atleast_2d(np.asarray(ranges, dtype=float))
    invalid = int((~valid_mask(r, range_min, range_max)).sum())
    mixed = int(mixed_pixel_mask(r, range_min, range_max, margin).sum())
    return ReadingQuality(int(r.size), invalid, mixed)

