"""What the path planner asks of the way ahead while it follows a route, as pure functions:
which points of the route to try heading for (`points_along`) and how far along them the robot
can drive straight (`straight_reach`), is it standing in front of a shut doorway that the route
crosses next (`door_in_front`), does the way cross any of some segments (`way_crosses`), and
how should it head on each leg (`diagonal_headings`, `cruise_heading`)."""
from __future__ import annotations

import math

import numpy as np

from emc.geometry import wrap_angle
from emc.planner.free_roadmap import ClearanceMap, link_samples, raster_links_clear
from emc.planner.roadmap import min_segment_distance
from emc.segments import segment_distance

DIAGONAL = math.pi / 4  # travel at 45° to the heading: with per-axis caps, 0.71 m/s instead of 0.5


def straight_reach(cmap: ClearanceMap, here: np.ndarray, ahead: np.ndarray, clearance: float,
                   seen: np.ndarray) -> int:
    """How many of the next route nodes `ahead` (K, 2), in order, the robot at `here` can drive
    to straight, each keeping `clearance` on the raster (near that node only its own, as for a
    link) and from every segment seen blocking the way (`seen`, (S, 2, 2)); counting stops at
    the first that cannot be reached, so no shortcut goes round a corner that a nearer node was
    there to turn. 0: head for the next node as planned."""
    if len(ahead) == 0:
        return 0
    n = len(ahead)
    starts = np.repeat(np.asarray(here, dtype=float).reshape(1, 2), n, axis=0)
    own_here = np.full(n, min(clearance, float(cmap.at(starts[:1])[0])))
    own_end = np.minimum(cmap.at(ahead), clearance)
    need = np.full(n, clearance)
    length, samples = link_samples(starts, ahead, cmap.grid.resolution)
    # the links in order, the first one alone, then twice as many each time, until one is not
    # clear: mostly the first is not (the robot is heading for the next node already), and
    # each link's answer is the one all of them together would give (its own sample count)
    done, size = 0, 1
    while done < n:
        links = slice(done, min(n, done + size))
        clear = raster_links_clear(cmap, starts[links], ahead[links], need[links], clearance, own_here[links],
                                   own_end[links], (length[links], samples[links]))
        first = int(np.argmin(clear)) if not clear.all() else len(clear)   # the first the raster blocks
        if len(seen) and first:        # ... or one before it that passes too close to what was seen
            seen_clear = min_segment_distance(starts[done:done + first], ahead[done:done + first], seen) > clearance
            if not seen_clear.all():
                return done + int(np.argmin(seen_clear))
        if first < len(clear):
            return done + first
        done, size = links.stop, 2 * size
    return n


def points_along(start: np.ndarray, ahead: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The points of the polyline start -> ahead[0] -> ahead[1] ... in order: every `step`
    strictly inside each leg (evenly spread), then the leg's end. Returns the points (M, 2),
    for each the index into `ahead` of the end of its leg, and whether it is that end."""
    points, legs, is_end = [], [], []
    ends = np.asarray(ahead, dtype=float).reshape(-1, 2)
    starts = np.vstack((np.asarray(start, dtype=float).reshape(1, 2), ends[:-1]))
    # every leg's vector and how many points fit inside it at once (each as the leg alone gave it)
    vectors = ends - starts
    inner = (np.hypot(vectors[:, 0], vectors[:, 1]) // step).astype(int).tolist()
    for j, (a, ab, b, n) in enumerate(zip(starts, vectors, ends, inner)):
        if n > 0:
            points.append(a + ab * (np.arange(1, n + 1) / (n + 1))[:, None])
            legs += [j] * n
            is_end += [False] * n
        points.append(b[None])
        legs.append(j)
        is_end.append(True)
    if not points:
        return np.zeros((0, 2)), np.zeros(0, dtype=int), np.zeros(0, dtype=bool)
    return np.vstack(points), np.array(legs, dtype=int), np.array(is_end, dtype=bool)


def way_crosses(way: np.ndarray, segments: np.ndarray) -> bool:
    """Whether the polyline `way` (K, 2) crosses (or touches) any of the segments (S, 2, 2)."""
    way = np.asarray(way, dtype=float).reshape(-1, 2)
    if len(way) < 2 or len(segments) == 0:
        return False
    return any(segment_distance(way[:-1], way[1:], p0, p1).min() <= 0.0 for p0, p1 in segments)


def door_in_front(here: np.ndarray, ahead: np.ndarray, doors: np.ndarray, candidates: list[int],
                  reach: float, margin: float = 0.0) -> int | None:
    """The first of the candidate doorways (indices into `doors`, (D, 2, 2)) that the way from
    `here` through the points `ahead` (K, 2) crosses, with `here` in front of it: within `reach`
    of its line, measured square to it, and within half its width less `margin` along it from
    its middle (the world opens a door asked from within half its width: the margin keeps a
    request made at the edge, with a few centimetres of localisation error, from missing)."""
    if not candidates or len(ahead) == 0:
        return None
    legs = np.vstack([np.asarray(here, dtype=float).reshape(1, 2), ahead])
    for d in candidates:
        p0, p1 = doors[d]
        width = float(np.hypot(*(p1 - p0)))
        along_unit = (p1 - p0) / width
        rel = here - (p0 + p1) / 2
        across = abs(float(rel[0] * along_unit[1] - rel[1] * along_unit[0]))
        along = abs(float(rel @ along_unit))
        if across > reach or along > max(width / 2 - margin, 0.0):
            continue           # not in front of it: the crossing need not be looked at
        if segment_distance(legs[:-1], legs[1:], p0, p1).min() <= 0.0:
            return d
    return None


def diagonal_headings(travel: np.ndarray, start: float, end: float | None, offset: float) -> np.ndarray:
    """A heading for each leg of a path travelled in directions `travel` (K,) such that the
    robot drives each leg on one of its diagonals (heading = travel -/+ offset), turning as
    little as possible in all: from `start`, leg to leg, and to `end` (the heading wanted at the
    last node, None: free). A per-axis capped holonomic base is fastest on its diagonals, and
    with the right one of the two before a corner it takes a 90 degree corner without turning
    at all (from 45 degrees to its left to 45 degrees to its right). Exact: dynamic programming
    over the two choices per leg."""
    travel = np.asarray(travel, dtype=float).reshape(-1)
    if len(travel) == 0:
        return travel
    # plain floats: the path is published every tick, and numpy on pairs costs more than the sums
    # (Python's float % is numpy's remainder: floor-mod, the same numbers)
    options = [(t - offset, t + offset) for t in travel.tolist()]
    two_pi = 2 * math.pi

    def turn(a: float, b: float) -> float:
        return abs((a - b + math.pi) % two_pi - math.pi)

    cost = [turn(options[0][0], start), turn(options[0][1], start)]
    back = [(0, 0)]
    for k in range(1, len(options)):
        came, costs = [], []
        for j in range(2):
            via = [cost[i] + turn(options[k][j], options[k - 1][i]) for i in range(2)]
            i = 0 if via[0] <= via[1] else 1      # the first of equals, as np.argmin
            came.append(i)
            costs.append(via[i])
        back.append(tuple(came))
        cost = costs
    if end is not None:
        cost = [cost[0] + turn(options[-1][0], end), cost[1] + turn(options[-1][1], end)]
    choice = 0 if cost[0] <= cost[1] else 1
    out = np.empty(len(options))
    for k in range(len(options) - 1, -1, -1):
        out[k] = options[k][choice]
        choice = back[k][choice]
    return (out + np.pi) % (2 * np.pi) - np.pi


def cruise_heading(here: np.ndarray, goal: np.ndarray, final: float, speed: float, turn_rate: float,
                   slack: float, offset: float) -> float:
    """The heading to hold on the last leg, to a pose whose heading `final` is given (a cabinet's
    front): the diagonal of the way to `goal` nearest to `final` (heading = way -/+ offset) while
    the leg at `speed` still takes longer than the turn from it to `final` at `turn_rate` plus
    `slack` seconds, then `final`. A leg driven sideways, facing the cabinet from its start,
    goes at 0.5 m/s; on the diagonal at 0.71."""
    d = np.asarray(goal, dtype=float) - np.asarray(here, dtype=float)
    distance = float(np.hypot(*d))
    if distance < 1e-9:
        return final
    way = math.atan2(d[1], d[0])
    diagonal = min((way - offset, way + offset), key=lambda h: abs(wrap_angle(final - h)))
    rest = abs(wrap_angle(final - diagonal))
    return float(wrap_angle(diagonal)) if distance / speed > rest / turn_rate + slack else final
