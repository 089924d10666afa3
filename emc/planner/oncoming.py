"""Someone walking towards the robot along its way: where will they stop for the robot, is
there a lane past them there, and where could the robot stand aside to let them walk by?

A person pauses while the robot is close in front of them, and a robot that meets them
where there is no room beside them for its footprint can neither pass nor turn: both wait
(the 2019 hallway, a box beside the person's line). Met where there is room, the paused
person is passed on the side with room. So the planner (yield_mode.py) asks, while it
follows its route, about a person walking its way (`walking_towards`: walking for a while,
towards the robot, the way ahead crossing their line of walking in front of them): where
will they stop for it (`pauses_at`: once the two are `pause_reach` apart, the robot driving
on), and is there a straight lane beside them there that the robot's footprint fits
(`passing_lane`: the map's clearance and the other things tracked, boxes)? If not, it stands
aside, off their line (`side_spot`), or waits where it is until there would be one.

Pure functions on map-frame arrays and people.Track."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from emc.perceptor.people import Track


@dataclass(frozen=True)
class Room:
    """What a lane beside a person needs: `half_width` clear on the raster and from other
    tracked things, its centre `offsets` (m beyond the person's radius plus half_width) tried."""
    half_width: float
    offsets: tuple[float, ...]


def _walking_line(person: Track, now: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the person is at `now`, the unit direction they walk in, and its left normal."""
    p = np.array(person.at(now))
    u = np.array((person.vx, person.vy)) / max(person.speed, 1e-9)
    return p, u, np.array((-u[1], u[0]))


def _discs(others: list[Track], now: float) -> np.ndarray:
    """(K, 3): each other tracked thing at `now` as (x, y, radius)."""
    return np.array([(*o.at(now), o.radius) for o in others]).reshape(-1, 3)


def _clear(points: np.ndarray, clearance_at: Callable[[np.ndarray], np.ndarray], discs: np.ndarray,
           half_width: float) -> np.ndarray:
    """(M,): whether each point is `half_width` clear on the raster and of every disc."""
    ok = clearance_at(points) >= half_width
    if len(discs):
        gap = np.hypot(points[:, None, 0] - discs[None, :, 0], points[:, None, 1] - discs[None, :, 1]) \
            - discs[None, :, 2]
        ok &= gap.min(axis=1) >= half_width
    return ok


def way_points(here: np.ndarray, ahead: np.ndarray, step: float, length: float) -> np.ndarray:
    """Points every `step` along the polyline here -> ahead[0] -> ... for `length` m (M, 2)."""
    corners = np.vstack((np.asarray(here, dtype=float).reshape(1, 2), np.asarray(ahead, dtype=float).reshape(-1, 2)))
    legs = np.diff(corners, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    cumulative = np.concatenate(([0.0], np.cumsum(lengths)))
    s = np.arange(0.0, min(length, float(cumulative[-1])) + 1e-9, step)
    leg = np.clip(np.searchsorted(cumulative, s, side="right") - 1, 0, max(len(legs) - 1, 0))
    if not len(legs):
        return corners[:1]
    along = (s - cumulative[leg]) / np.maximum(lengths[leg], 1e-12)
    return corners[leg] + legs[leg] * along[:, None]


def walking_towards(people: list[Track], here: np.ndarray, way: np.ndarray, now: float, walk_time: float,
                    min_speed: float, crossing: float) -> Track | None:
    """The nearest person walking (for walk_time, faster than min_speed) towards the robot at
    `here`, whose line of walking in front of them the way (M, 2, from `here`) comes within
    `crossing` of, and whom the way takes the robot nearer to (one behind it as it drives
    away, turning at the end of their walk, is no one to wait for)."""
    best, best_distance = None, math.inf
    for person in people:
        if not person.walking(now, walk_time) or person.speed < min_speed:
            continue
        p, u, _ = _walking_line(person, now)
        if float((here - p) @ u) <= 0.0:
            continue                                  # the robot is behind them
        rel = way - p
        if int(np.argmin(np.hypot(rel[:, 0], rel[:, 1]))) == 0:
            continue                                  # the way leads away from them
        front = rel @ u > 0.0
        lateral = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
        if not np.any(front & (lateral < crossing)):
            continue
        distance = float(np.hypot(*(here - p)))
        if distance < best_distance:
            best, best_distance = person, distance
    return best


def pauses_at(person: Track, now: float, here: np.ndarray, robot_speed: float, pause_reach: float) -> float:
    """Where (m along their line of walking, from where they are now) the person stops for a
    robot that drives on towards them at `robot_speed` from `here`: once the two are
    `pause_reach` apart (a person pauses with the robot close in front of them)."""
    p = np.array(person.at(now))
    distance = float(np.hypot(*(here - p)))
    meet = max(distance - pause_reach, 0.0) / (robot_speed + person.speed)
    return person.speed * meet


def passing_lane(person: Track, now: float, station: float, clearance_at: Callable[[np.ndarray], np.ndarray],
                 others: list[Track], room: Room, length: float, step: float) -> tuple[np.ndarray, np.ndarray] | None:
    """A straight lane past the person standing at `station` of their line of walking (m from
    where they are now): on their left or right, room.half_width clear on the raster
    (`clearance_at`) and from every other tracked thing's disc, from `length` before them to
    as far past them (their radius added), sampled `step` apart; the farthest of room.offsets
    out that is clear (room to spare for the drive, which slows near what it passes), the left
    side first. Returned as the lane's point beside them and its end past them (the robot
    comes from where they walk to); None: no lane on either side."""
    p, u, n = _walking_line(person, now)
    reach = person.radius + length
    stations = station + np.arange(-reach, reach + 1e-9, step)
    foot = p + np.outer(stations, u)
    discs = _discs(others, now)
    for side in (1.0, -1.0):
        for offset in sorted(room.offsets, reverse=True):
            out = side * (person.radius + room.half_width + offset) * n
            lane = foot + out
            if _clear(lane, clearance_at, discs, room.half_width).all():
                return p + station * u + out, lane[0]
    return None


def side_spot(person: Track, now: float, here: np.ndarray, clearance_at: Callable[[np.ndarray], np.ndarray],
              others: list[Track], half_width: float, aside: float, reach: float, step: float) -> np.ndarray | None:
    """The nearest point square to the person's line of walking from `here`, within `reach`,
    at least `aside` from that line (they walk past it without pausing), with `half_width`
    clear on the raster and from every other tracked thing all the way there; None if none."""
    p, _, n = _walking_line(person, now)
    lateral = float((here - p) @ n)
    discs = _discs(others, now)
    best = None
    for side in (1.0, -1.0):
        # the first step from here that is `aside` off their line on this side, then on out to reach
        first = max(aside - side * lateral, 0.0)
        if first > reach:
            continue
        for shift in np.arange(first, reach + 1e-9, step):
            if best is not None and shift >= best[0]:
                break
            ends = here + side * np.outer(np.arange(0.0, shift + 1e-9, step / 2), n)   # the way there
            ends = np.vstack((ends, here + side * shift * n))
            clear = _clear(ends, clearance_at, discs, half_width)
            if clear[-1] and clear[1:].all():
                best = (shift, here + side * shift * n)
                break
    return None if best is None else best[1]
