"""Where the hospital robot goes when something that moves blocks its way (GIVE_WAY): past it
on the side with room (first across, clear of what is ahead, then along), or, where that side
is too narrow for PICO's 0.4 m width, turned sideways (it is 0.2 m long) through the gap, or
back along its own trail far enough that whoever waits for it walks on, or, wedged in with no
trail, back off where there is room, or step aside. Pure functions of the pose, the
surroundings (robot frame) and the trail (map frame); the path planner (path_planner.py) owns
the state."""
from __future__ import annotations

import math

import numpy as np

from emc.config import Config
from emc.drive.potential_field import free_distance
from emc.geometry import FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y, Pose
from emc.perceptor.memory import with_hidden_side

DETOUR_START_OFFSET = 0.3  # m: a detour's legs start at most about this far from where the robot stands


def detour_points(pose: Pose, toward: Pose | None, surroundings: np.ndarray, trail: list[np.ndarray],
                  config: Config) -> tuple[list[np.ndarray], bool, float | None]:
    """The waypoints (map frame) of the way round what blocks the robot at `pose` (map frame)
    on its way to `toward` (None: straight ahead), given its `surroundings` (robot frame) and
    its `trail` on the map; whether they lead back along the trail; and the heading to hold
    all along them (None: the planner chooses, see blocked_modes._give_way)."""
    here = np.array((pose.x, pose.y))
    ahead = (np.array((toward.x, toward.y)) - here) if toward is not None \
        else np.array((math.cos(pose.a), math.sin(pose.a)))
    ahead = ahead / max(float(np.hypot(*ahead)), 1e-9)
    side = np.array((-ahead[1], ahead[0]))
    # what is in the way goes on behind the face the laser sees (a person is round)
    near = with_hidden_side(surroundings, config.perceptor.memory_depth, config.perceptor.memory_depth_step)
    points = pose.transform_points(near) - here if len(near) else np.empty((0, 2))
    along, lateral = points @ ahead, points @ side
    blockers = (along > 0.0) & (along < 1.0) & (np.abs(lateral) < 0.6)
    to_robot = pose.inverse()
    # how far a run from near the robot is vouched for by what it sees (the surroundings
    # reach that far from the robot, a move starts up to a few decimetres off it)
    seen_reach = config.perceptor.surroundings_radius - DETOUR_START_OFFSET

    def room(direction: np.ndarray, start: np.ndarray = np.zeros(2)) -> float:
        """Free run along a map-frame direction, from here moved by `start` (map frame,
        same heading)."""
        d = to_robot.transform_points((here + direction)[None])[0]
        offset = to_robot.transform_points((here + start)[None])[0]
        return free_run(near - offset, d / max(float(np.hypot(*d)), 1e-9), config.drive.guard_margin, seen_reach)

    hospital = config.hospital
    clearance = hospital.pass_clearance
    if np.any(blockers):
        # across first, clear of what is ahead; when the robot is too close to it to move
        # across (its own corners would sweep into it), back off a little first; then
        # along, past it, if nothing else (a box beside a person) is in the way there
        backs = hospital.pass_back_step * np.arange(hospital.pass_back_steps + 1)
        backs = backs[backs <= room(-ahead) - 0.05]
        beyond = float(np.max(along[blockers])) + clearance + 0.3   # past what blocks, from where it stands
        for back in backs:
            start = -ahead * back
            past = beyond + back
            options = []
            for sign in (1.0, -1.0):
                extent = float(np.max(sign * lateral[blockers]))   # how far the obstacle reaches to that side
                shift = max(extent + clearance, 0.0)
                across = start + sign * side * shift
                if room(sign * side, start) >= shift + 0.05 and \
                        room(ahead, across) >= min(past, seen_reach) - 0.05:
                    options.append((shift, sign))
            if options:
                shift, sign = min(options)
                first = here + start + sign * side * shift
                return ([here + start] if back > 0 else []) + [first, first + ahead * past], False, None
        # too narrow for PICO's width either side: sideways, turned on the spot (backed off
        # first if it has no room to turn where it stands)
        for back in backs:
            start = -ahead * back
            past = min(beyond, seen_reach - back)
            lane = sideways_lane(points - start, ahead, side, past, config)
            if lane is not None:
                offset, heading = lane
                first = here + start + side * offset
                return [here + start, first, first + ahead * past], False, heading
        retreat = retreat_points(trail, here, hospital.give_way_retreat, hospital.trail_spacing)
        if retreat:
            # no way past: go back the way the robot came, far enough that whoever waits for
            # it walks on, and try again from there
            return retreat, True, None
    left, right = room(side), room(-side)
    sign = 1.0 if left >= right else -1.0
    step = min(hospital.give_way_step, max(left, right) - 0.05)
    if step < hospital.give_way_step / 2:
        # wedged in (a wall on one side, a person on the other) with no trail to go back on:
        # back off, straight or aslant, wherever there is most room. A step aside of nothing
        # would end at once, and the robot would be blocked in the same place again and again
        backs = [-ahead, (side - ahead) / math.sqrt(2.0), (-side - ahead) / math.sqrt(2.0)]
        runs = [room(d) for d in backs]
        k = int(np.argmax(runs))
        if runs[k] - 0.05 > max(step, 0.0):
            return [here + backs[k] * min(hospital.give_way_retreat, runs[k] - 0.05)], False, None
    return [here + sign * side * max(step, 0.0) - ahead * 0.1], False, None


def footprint_run(points: np.ndarray, direction: np.ndarray, heading: float, margin: float) -> float:
    """How far the footprint turned to `heading` and grown by `margin` may translate along the
    unit `direction` from the origin before it meets one of `points` (all in one frame, the
    map's axes about the robot)."""
    c, s = math.cos(heading), math.sin(heading)
    local = np.column_stack((points @ (c, s), points @ (-s, c)))
    way = np.array((direction @ (c, s), direction @ (-s, c)))
    return free_distance(local, way, FOOTPRINT_HALF_X + margin, FOOTPRINT_HALF_Y + margin)


def sideways_lane(points: np.ndarray, ahead: np.ndarray, side: np.ndarray, past: float,
                  config: Config) -> tuple[float, float] | None:
    """A way past what blocks the robot for PICO turned sideways: across the way it is 0.2 m,
    not 0.4 m (a person in a 1.2-1.6 m hallway leaves 0.4 m to the wall on one side).

    `points` (N, 2): what the robot sees, relative to the spot it would turn on (map axes).
    The robot turns there on the spot to face across the way, towards what it passes: that
    stays in the laser's view (a person walks on once the robot is past them; facing the
    wall instead, the robot of the 2019 map without nodes ran into one it remembered
    standing), and so does the way along, at a right angle. The move across to the lane is
    then backwards, blind and slow, so only lanes within `pass_side_reach` are tried: the
    nearest, either side, where the footprint grown by `pass_side_margin` runs `past` metres
    along. Returns (the lane's offset along `side`, the heading), or None when there is no
    such lane or no room to turn on the spot."""
    c = config
    if len(points) and float(np.min(np.hypot(points[:, 0], points[:, 1]))) \
            < math.hypot(FOOTPRINT_HALF_X + c.drive.guard_margin, FOOTPRINT_HALF_Y + c.drive.guard_margin):
        return None
    margin, step = c.hospital.pass_side_margin, c.hospital.pass_side_step
    offsets = step * np.arange(1, int(c.hospital.pass_side_reach / step) + 1)
    best = None
    for sign in (1.0, -1.0):
        heading = math.atan2(-sign * side[1], -sign * side[0])
        across = footprint_run(points, sign * side, heading, margin)
        for offset in offsets[offsets <= across]:
            if footprint_run(points - sign * side * offset, ahead, heading, margin) >= past:
                if best is None or offset < abs(best[0]):
                    best = (sign * float(offset), heading)
                break
    return best


def retreat_points(trail: list[np.ndarray], here: np.ndarray, distance: float, spacing: float) -> list[np.ndarray]:
    """Breadcrumbs (dropped `spacing` apart) back along the trail until one is `distance`
    metres from here (straight line), skipping the loops of a robot that went to and fro:
    from each crumb on, the oldest crumb near it is next. Empty when the trail does not lead
    that far."""
    if not trail:
        return []
    crumbs = np.array(trail)
    near = 1.5 * spacing
    points, i = [], len(crumbs) - 1
    while i > 0:
        close = np.flatnonzero(np.hypot(*(crumbs[:i] - crumbs[i]).T) < near)
        i = int(close[0]) if len(close) else i - 1
        points.append(crumbs[i])
        if np.hypot(*(crumbs[i] - here)) >= distance:
            return points
    return []


def free_run(points: np.ndarray, direction: np.ndarray, margin: float, cap: float) -> float:
    """How far the footprint, grown by `margin`, may translate along a unit direction
    (robot frame) before it meets one of the points, capped at `cap` (as far as the points
    are known to reach)."""
    return min(cap, free_distance(points, direction, FOOTPRINT_HALF_X + margin, FOOTPRINT_HALF_Y + margin))
