"""The potential field of the drive controller, and the guard that keeps it off walls.

Attraction pulls the robot towards its target; every laser point within the proximity
radius pushes it away, harder the closer it is to the footprint (not to the centre: PICO
is a 0.2 x 0.4 m box, and a door jamb meets its corner first). The sum is a velocity in
the robot frame. Points in the laser's blind sector are known walls sampled every few
centimetres, not beams a few millimetres apart: each pushes for the beams it stands for
(`beam_weights`), so a wall behind pushes as hard as a wall in view. A last guard limits the speed along that velocity so the robot can
always stop before its footprint would touch a point: the field steers, the guard makes
sure nothing is hit. Because the laser points and the footprint are in the robot frame,
the guard also plays the command forward (`sweep_is_clear`): a turn while driving swings
the corners, and only the whole motion says whether a corner meets a point. A robot already
squeezed (a point within the margin) may move on only as far as no point comes closer than
the closest is now, and only points of what squeezes it may come within the margin: sliding
along a wall stays allowed, backing into a person behind while a box presses at the side
does not (the faults campaign's one collision, h2019-00059 at a310d5e).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

SAME_SURFACE = 0.05  # m: points chained this close are one surface (a wall slid along), farther apart another


def _away_from_footprint(points: np.ndarray, half_x: float, half_y: float) -> tuple[np.ndarray, np.ndarray]:
    """The vector from the footprint rectangle's nearest point to each point (robot frame),
    and its length (zero inside)."""
    # by column, with np.minimum/np.maximum: on a few hundred points np.column_stack and
    # np.clip's wrapper cost more than the arithmetic (the same numbers)
    away = np.empty((len(points), 2))
    away[:, 0] = points[:, 0] - np.minimum(np.maximum(points[:, 0], -half_x), half_x)
    away[:, 1] = points[:, 1] - np.minimum(np.maximum(points[:, 1], -half_y), half_y)
    return away, np.hypot(away[:, 0], away[:, 1])


def footprint_clearance(points: np.ndarray, half_x: float, half_y: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each point (robot frame) to the footprint rectangle, and the unit
    vector from the rectangle's nearest point towards the point (zero inside)."""
    away, dist = _away_from_footprint(points, half_x, half_y)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(dist[:, None] > 1e-9, away / dist[:, None], 0.0)
    return dist, unit


def _distance_to_box(x: np.ndarray, y: np.ndarray, half_x: float, half_y: float) -> np.ndarray:
    """Distance from points (x, y arrays, robot frame) to the footprint rectangle (0 inside)."""
    return np.hypot(np.maximum(np.abs(x) - half_x, 0.0), np.maximum(np.abs(y) - half_y, 0.0))


def attraction(target: np.ndarray, speed: float, deceleration: float = 0.0, gain: float = 0.0) -> np.ndarray:
    """Velocity towards `target` (robot frame): full speed far away; with a deceleration
    given (a destination to stop at), no faster than `arrival_speed` allows."""
    dist = float(np.hypot(*target))
    if dist < 1e-9:
        return np.zeros(2)
    scale = speed if deceleration <= 0 else arrival_speed(dist, speed, deceleration, gain)
    return target / dist * scale


def arrival_speed(distance: float, speed: float, deceleration: float, gain: float) -> float:
    """The speed to approach a stop `distance` ahead with: `speed` until braking at
    `deceleration` is due (sqrt(2 a d), the fastest speed that still stops there), and in
    the last centimetres, where that root is steeper than a 20 Hz loop can follow, no more
    than `gain` times the distance (a linear approach that settles without overshoot). A
    linear slow-down from far out (0.9 m/s times d / 0.5 m before) reached top speed's
    0.71 only 0.39 m out and crept the rest: 0.65 s from there to 0.1 m instead of 0.4."""
    return min(speed, math.sqrt(2.0 * deceleration * max(distance, 0.0)), gain * distance)


def repulsion(points: np.ndarray, half_x: float, half_y: float, influence: float, gain: float,
              laser: tuple[float, float, float] | None = None, cap: float = 0.0) -> np.ndarray:
    """Sum of the pushes of all points closer than `influence` to the footprint: each
    gain * (1/d - 1/influence), pointing from the point to the robot, times the laser beams
    it stands for (`beam_weights`, given the laser's (angle_min, angle_max, increment); else
    1 each)."""
    if len(points) == 0:
        return np.zeros(2)
    away, dist = _away_from_footprint(points, half_x, half_y)
    near = (dist < influence) & (dist > 1e-6)
    if not np.any(near):
        return np.zeros(2)
    # footprint_clearance's unit vectors, of the pushing points only (all farther than its 1e-9)
    d = dist[near]
    unit = away[near] / d[:, None]
    magnitude = gain * (1.0 / d - 1.0 / influence)
    w = np.ones(len(magnitude)) if laser is None else beam_weights(points[near], laser, cap)
    # average rather than sum: a wall of 200 beams must not push 200 times harder than a pole
    return -(unit * (magnitude * w)[:, None]).sum(axis=0) / max(1.0, math.sqrt(float(w.sum())))


def beam_weights(points: np.ndarray, laser: tuple[float, float, float], cap: float) -> np.ndarray:
    """How many laser beams each point (robot frame) stands for, given the laser's
    (angle_min, angle_max, increment): 1 inside its field of view, where the points are the
    beams'; in the blind sector, where they are known walls sampled every few centimetres,
    the beams that the angle between a point and its neighbours by bearing would hold (at
    most `cap` radians' worth). A wall behind the robot then pushes as hard as it would if
    the laser saw it: in a corridor driven sideways, one wall seen and the other remembered,
    the robot is pushed to the middle, not onto the remembered wall."""
    lo, hi, increment = laser
    weights = np.ones(len(points))
    if len(points) == 0 or increment <= 0.0:
        return weights
    bearing = np.arctan2(points[:, 1], points[:, 0])
    blind = np.flatnonzero((bearing < lo) | (bearing > hi))
    if len(blind) == 0:
        return weights
    # bearings round the back from the field of view's last beam: the blind sector's points
    # in one run, however it straddles +-pi
    b = (bearing[blind] - hi) % (2.0 * math.pi)
    order = np.argsort(b)
    b = b[order]
    gaps = np.minimum(np.diff(b), cap)
    share = np.full(len(b), increment)
    if len(b) > 1:  # half the gap to each neighbour; the run's two ends count their one gap whole
        share = np.concatenate((gaps, [0.0])) / 2.0 + np.concatenate(([0.0], gaps)) / 2.0
        share[0] += gaps[0] / 2.0
        share[-1] += gaps[-1] / 2.0
    weights[blind[order]] = np.maximum(share, increment) / increment
    return weights


def free_distance(points: np.ndarray, direction: np.ndarray, half_x: float, half_y: float) -> float:
    """How far the footprint can translate along the unit `direction` before it touches
    a point (robot frame, slab test per point; +inf when nothing is in the way). A point
    already inside the rectangle blocks only the directions that lead towards it."""
    if len(points) == 0:
        return math.inf
    # the entry and exit of each point's slab along the direction, intersected over the axes
    # (None: unbounded yet; the first axis's slab is the intersection with an unbounded one)
    lo = hi = None
    for axis, half in ((0, half_x), (1, half_y)):
        u = direction[axis]
        p = points[:, axis]
        if abs(u) < 1e-12:
            hi = np.where(np.abs(p) <= half, np.inf if hi is None else hi, -np.inf)
        else:
            a, b = (p - half) / u, (p + half) / u
            enter, leave = np.minimum(a, b), np.maximum(a, b)
            lo = enter if lo is None else np.maximum(lo, enter)
            hi = leave if hi is None else np.minimum(hi, leave)
    lo = np.full(len(points), -np.inf) if lo is None else lo
    hi = np.full(len(points), np.inf) if hi is None else hi
    ahead = (lo <= hi) & (hi >= 0.0)
    inside = ahead & (lo < 0.0)
    towards = points @ direction > 0.0
    blocking = ahead & (~inside | towards)
    return float(np.maximum(lo[blocking], 0.0).min()) if np.any(blocking) else math.inf


def guard_speed(velocity: np.ndarray, points: np.ndarray, half_x: float, half_y: float,
                margin: float, deceleration: float, latency: float) -> np.ndarray:
    """Scale the velocity down so the robot can stop `margin` short of any point along it."""
    speed = float(np.hypot(*velocity))
    if speed < 1e-9:
        return velocity
    room = free_distance(points, velocity / speed, half_x + margin, half_y + margin)
    if math.isinf(room):
        return velocity
    # largest v with v * latency + v^2 / (2 a) <= room
    a = deceleration
    allowed = max(0.0, -a * latency + math.sqrt((a * latency) ** 2 + 2.0 * a * room))
    return velocity * min(1.0, allowed / speed)


def slide(velocity: np.ndarray, points: np.ndarray, half_x: float, half_y: float, margin: float,
          deceleration: float, latency: float, directions: int, max_angle: float) -> np.ndarray:
    """The guarded velocity that makes the most progress along `velocity`: among `directions`
    headings round the circle within max_angle of it, the one whose guarded speed times the
    cosine of its angle to `velocity` is largest (the guarded `velocity` itself when nothing
    beats it). A robot whose corner grazes a point can still slip past it sideways."""
    speed = float(np.hypot(*velocity))
    best = guard_speed(velocity, points, half_x, half_y, margin, deceleration, latency)
    if speed < 1e-9:
        return best
    best_progress = float(np.hypot(*best))
    wanted = math.atan2(velocity[1], velocity[0])
    for k in range(directions):
        off = float(((2.0 * math.pi * k / directions) + math.pi) % (2.0 * math.pi) - math.pi)
        if abs(off) > max_angle or off == 0.0:
            continue
        u = np.array((math.cos(wanted + off), math.sin(wanted + off)))
        guarded = guard_speed(u * speed, points, half_x, half_y, margin, deceleration, latency)
        progress = float(np.hypot(*guarded)) * math.cos(off)
        if progress > best_progress + 1e-6:
            best, best_progress = guarded, progress
    return best


def clip_per_axis(velocity: np.ndarray, max_x: float, max_y: float) -> np.ndarray:
    """Scale (keeping the direction) so that |vx| <= max_x and |vy| <= max_y: a holonomic
    base with per-axis caps is fastest on the diagonal (0.71 m/s for 0.5 per axis)."""
    scale = max(abs(velocity[0]) / max_x, abs(velocity[1]) / max_y, 1.0)
    return velocity / scale


def heading_rate(error: float, gain: float, max_rate: float) -> float:
    """Proportional heading control, capped."""
    return max(-max_rate, min(max_rate, gain * error))


def seeing_turn(bearing: float, heading_error: float, lo: float, hi: float) -> float | None:
    """None when turning by `heading_error` leaves the bearing of the way (robot frame) within
    [lo, hi]; else the turn nearest to `heading_error` that brings it there (to lo or hi,
    whichever edge the way is nearer to, round the circle)."""
    ahead = float((bearing - heading_error + math.pi) % (2.0 * math.pi) - math.pi)  # the way, once turned
    if lo <= ahead <= hi:
        return None
    past_hi = (ahead - hi) % (2.0 * math.pi)
    before_lo = (lo - ahead) % (2.0 * math.pi)
    edge = hi if past_hi <= before_lo else lo
    return float((bearing - edge + math.pi) % (2.0 * math.pi) - math.pi)


def rotation_is_clear(points: np.ndarray, angle: float, half_x: float, half_y: float, steps: int = 4) -> bool:
    """Whether the footprint can turn by `angle` on the spot without a corner meeting a
    point (checked at `steps` angles along the way)."""
    if len(points) == 0 or angle == 0.0:
        return True
    reach = math.hypot(half_x, half_y)
    near = points[np.hypot(points[:, 0], points[:, 1]) <= reach]
    if len(near) == 0:
        return True
    for k in range(1, steps + 1):
        c, s = math.cos(-angle * k / steps), math.sin(-angle * k / steps)
        x = c * near[:, 0] - s * near[:, 1]   # the points as seen from the turned footprint
        y = s * near[:, 0] + c * near[:, 1]
        if np.any((np.abs(x) <= half_x) & (np.abs(y) <= half_y)):
            return False
    return True


def sweep_is_clear(points: np.ndarray, velocity: np.ndarray, turn: float, horizon: float,
                   half_x: float, half_y: float, margin: float, steps: int = 5) -> bool:
    """Whether driving the twist (velocity (2,), turn) for `horizon` seconds keeps the
    points (robot frame) `margin` clear of the footprint, or at least no closer to it than
    the closest is now: a robot already squeezed may move away, or slide along a wall it is
    close to (each wall point ahead comes closer as it passes, the wall does not)."""
    vx, vy = float(velocity[0]), float(velocity[1])   # plain floats for the per-step sums (the same numbers)
    if len(points) == 0 or horizon <= 0.0 or (vx == 0.0 and vy == 0.0 and turn == 0.0):
        return True
    reach = math.hypot(half_x, half_y) + margin + float(np.hypot(*velocity)) * horizon
    near = points[np.hypot(points[:, 0], points[:, 1]) <= reach]
    if len(near) == 0:
        return True
    dt = horizon / steps
    poses = []
    x = y = a = 0.0
    for _ in range(steps):
        # the pose after each step of the constant twist (midpoint heading: exact enough at 5 steps)
        mid = a + 0.5 * turn * dt
        x += (math.cos(mid) * vx - math.sin(mid) * vy) * dt
        y += (math.sin(mid) * vx + math.cos(mid) * vy) * dt
        a += turn * dt
        poses.append((x, y, a))
    poses = np.array(poses)
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    dx, dy = near[None, :, 0] - poses[:, 0, None], near[None, :, 1] - poses[:, 1, None]
    # the points as seen from each pose, and how close each comes
    along_way = _distance_to_box(c * dx + s * dy, -s * dx + c * dy, half_x, half_y)     # (steps, points)
    later = float(along_way.min())
    if later >= margin:        # the common case: what it is now does not matter then
        return True
    now = _distance_to_box(near[:, 0], near[:, 1], half_x, half_y)
    if later < float(now.min()) - 1e-3:
        return False
    # squeezed already (a point within the margin): the motion may bring other points as close
    # only if they belong to what squeezes it (the wall it slides along), not to something else
    # (a person behind the robot while a box is at its side)
    each = along_way.min(axis=0)
    enter = (now >= margin) & (each < margin)     # points the motion brings within the margin
    if not enter.any():
        return True
    inside = now < margin
    if not inside.any():
        return False
    # one surface: points chained at most SAME_SURFACE apart
    pairs = cKDTree(near).query_pairs(SAME_SURFACE, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(near), len(near)))
    _, label = connected_components(graph, directed=False)
    return bool(np.isin(label[enter], label[inside]).all())
