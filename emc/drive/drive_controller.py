"""The drive controller block: drive to the world model's next node with a potential field.

Modes: MODE_EXECUTE drives to `world.next_node` (a pose in the frame the robot knows
itself in: the map once fitted, else the zero frame); MODE_IDLE and MODE_DISABLE stop.
Status: STATE_DONE on arrival (0.1 m, 0.1 rad), STATE_BUSY on the way, STATE_ERROR when
blocked (no progress for blocked_time; standing, neither moved nor turned, for stuck_time;
the destination inside an obstacle, or a waypoint for occupied_time) so that the planner
and the task manager can react; STATE_BUSY, standing, while the scans are stale (world.scan_stale:
no scan for longer than perceptor.max_scan_age, a laser dropout).

The laser sees only ahead: where the heading asked for would leave the way to the target in
the blind sector, the robot holds the nearest heading that sees it (well inside the field of
view) and turns to the one asked for only once it would otherwise arrive before it could
(committed, blind and slow, for the rest of that target).
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import DriveConfig, RobotConfig
from emc.drive import potential_field as pf
from emc.geometry import FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y, Pose, wrap_angle
from emc.world_model import ZERO_TWIST, Mode, Status, Twist, WorldModel

HALF_X, HALF_Y = FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y
# what is tried, in turn, when the commanded motion would bring a point within the guard
# margin: (share of the velocity, keep the turn)
SWEEP_FALLBACKS = ((1.0, True), (1.0, False), (0.5, False), (0.25, False), (0.0, True))
NEW_TARGET = 0.5  # m, or rad of heading: a target this far from the last one is a new one (progress afresh)
BLIND_GAP_CAP = 0.15  # rad: a point remembered in the blind sector stands for the beams of at most this angle
COMMIT_SLACK = 0.5  # s: a blind robot turns to the heading asked for this long before it could still make it
OCCUPIED_REACH = 0.7  # m: a target nearer than this is checked for laser points on it (farther, the laser's view of it may change)


class DriveController:
    def __init__(self, config: DriveConfig, robot: RobotConfig):
        self.config = config
        self.robot = robot
        self._target: Pose | None = None
        self._best = math.inf
        self._best_time = 0.0
        self._target_now: Pose | None = None   # the target of this tick
        self._committed: Pose | None = None    # the target the robot turns to the heading of, blind or not
        self._occupied_since: float | None = None  # since when the target has had laser points on it
        self._still_from: tuple[float, float, float, float] | None = None  # (time, x, y, a) standing since

    def step(self, world: WorldModel) -> None:
        if world.drive_mode not in (Mode.MODE_EXECUTE, Mode.DC_MODE_SQUEEZE) or world.next_node is None:
            world.command = ZERO_TWIST
            world.drive_status = Status.STATE_DONE
            self._target = self._still_from = None
            return
        if world.scan_stale:
            # no scan for a while (a dropout): the points carried along by odometry are too old
            # to steer by. Stand and wait; the wait is no lack of progress (the blocked clock
            # starts afresh when scans come back)
            world.command = ZERO_TWIST
            world.drive_status = Status.STATE_BUSY
            self._target = self._still_from = None
            return
        pose = world.map_pose if world.map_pose is not None else world.pose
        target = world.next_node
        rel = target.relative_to(pose)
        distance = math.hypot(rel.x, rel.y)
        heading_error = 0.0 if math.isnan(target.a) else float(wrap_angle(target.a - pose.a))
        final = world.destination is None or _same(world.destination, target)
        if final and distance < self.config.arrive_distance and abs(heading_error) < self.config.arrive_heading:
            world.command = ZERO_TWIST
            world.drive_status = Status.STATE_DONE
            self._still_from = None
            return
        if self._blocked(world, target, distance + abs(heading_error) * HALF_Y, rel, final):
            world.command = ZERO_TWIST
            world.drive_status = Status.STATE_ERROR
            self._still_from = None
            return
        self._target_now = target
        scan = world.laser
        fov = None if scan is None else scan.field_of_view()
        increment = 0.0 if scan is None else abs(float(scan.angle_increment))
        world.command = self.command(np.array((rel.x, rel.y)), heading_error, world.proximity, final, fov, increment,
                                     squeeze=world.drive_mode == Mode.DC_MODE_SQUEEZE)
        world.drive_status = Status.STATE_BUSY
        # standing (neither moved nor turned by the blocked_progress of a while) on the way to a
        # target: boxed in, by a person waiting for the robot as often as not. Say so well
        # before blocked_time, which also waits out slow progress: the planner gives way
        here = (world.time, pose.x, pose.y, pose.a)
        if self._still_from is None or math.hypot(pose.x - self._still_from[1], pose.y - self._still_from[2]) \
                > self.config.blocked_progress or abs(float(wrap_angle(pose.a - self._still_from[3]))) \
                > self.config.blocked_progress:
            self._still_from = here
        elif world.time - self._still_from[0] >= self.config.stuck_time:
            world.command = ZERO_TWIST
            world.drive_status = Status.STATE_ERROR
            self._still_from = here

    def command(self, target_xy: np.ndarray, heading_error: float, points: np.ndarray, final: bool,
                fov: tuple[float, float] | None = None, increment: float = 0.0, squeeze: bool = False) -> Twist:
        """The potential-field velocity towards a target given in the robot frame; `fov` is the
        laser's field of view (angle_min, angle_max) and `increment` its beams' spacing;
        `squeeze` allows the turns that fit the footprint into a narrow mouth (DC_MODE_SQUEEZE)."""
        c = self.config
        laser = None if fov is None or increment <= 0.0 else (fov[0], fov[1], increment)
        velocity = pf.attraction(target_xy, c.max_speed, c.arrive_deceleration if final else 0.0, c.arrive_gain)
        push = pf.repulsion(points, HALF_X, HALF_Y, c.repulsion_influence, c.repulsion_gain, laser, BLIND_GAP_CAP)
        if final:  # a destination may lie close to something (a cabinet): fade the push out on arrival
            push = push * min(1.0, float(np.hypot(*target_xy)) / c.slow_radius) ** 2
        velocity = velocity + push
        velocity = pf.clip_per_axis(velocity, self.robot.max_vx, self.robot.max_vy)
        turn = pf.heading_rate(heading_error, c.heading_gain, self.robot.max_va)
        if fov is not None and np.hypot(*velocity) > 1e-3:
            # the laser cannot see where the robot would go: go slowly there, on memory alone,
            # and turn until it can see its way
            bearing = math.atan2(velocity[1], velocity[0])
            lo, hi = fov[0] + c.blind_margin, fov[1] - c.blind_margin
            # the way to the target (not the push's, which swings about near walls)
            way = math.atan2(target_xy[1], target_xy[0])
            seeing = pf.seeing_turn(way, heading_error, lo + c.blind_margin, hi - c.blind_margin)
            if seeing is not None and not self._commit(target_xy, velocity, heading_error, seeing):
                # the heading asked for would not see the way, and there is time to turn to it
                # later: keep the nearest heading that sees the way, well inside the field of
                # view (a heading held at its edge is blind every other tick, and slow)
                turn = pf.heading_rate(seeing, c.heading_gain, self.robot.max_va)
                if not lo <= bearing <= hi:
                    speed = float(np.hypot(*velocity))
                    if speed > c.blind_speed:
                        velocity = velocity * (c.blind_speed / speed)
            elif not lo <= bearing <= hi:
                speed = float(np.hypot(*velocity))
                if speed > c.blind_speed:
                    velocity = velocity * (c.blind_speed / speed)
                if abs(heading_error) < c.blind_heading_error:
                    # nearly at the heading asked for, yet blind that way (a detour, a step
                    # aside): turn until the laser covers the way, but never further than
                    # blind_heading_error from the heading asked for (beyond it the heading
                    # control would turn back: the robot would swing to and fro, blind)
                    see = bearing - min(max(bearing, lo), hi)
                    see = min(max(see, heading_error - c.blind_heading_error), heading_error + c.blind_heading_error)
                    turn = pf.heading_rate(see, c.heading_gain, self.robot.max_va)
                # else: the heading asked for faces the way (the planner heads every node so that
                # the robot travels on its diagonal, in view), so the heading control turns it there
        guarded = pf.guard_speed(velocity, points, HALF_X, HALF_Y, c.guard_margin, c.guard_deceleration, c.guard_latency)
        if np.hypot(*guarded) < c.slide_below * np.hypot(*velocity):
            # held back hard: a way a little to the side may still get on (past a corner it grazes)
            guarded = pf.slide(velocity, points, HALF_X, HALF_Y, c.guard_margin, c.guard_deceleration,
                               c.guard_latency, c.slide_directions, c.slide_max_angle)
        velocity = guarded
        if not pf.rotation_is_clear(points, turn * c.turn_lookahead, HALF_X + c.guard_margin, HALF_Y + c.guard_margin) \
                and not (squeeze and pf.sweep_is_clear(points, np.zeros(2), turn, c.turn_lookahead, HALF_X, HALF_Y,
                                                        c.guard_margin)):
            # a corner would swing into something: drive on, turn later (unless squeezing and
            # the turn only takes the footprint further from what is already within the
            # margin: squeezed into a narrow mouth at a slant, the turn that fits it in must
            # stay allowed; elsewhere it swings the robot about beside people and boxes)
            turn = 0.0
        return self._swept(velocity, turn, points)

    def _commit(self, target_xy: np.ndarray, velocity: np.ndarray, heading_error: float, seeing: float) -> bool:
        """Whether to turn to the heading asked for now, blind or not: once the robot would
        reach the target before it could turn the rest of the way (then for as long as the
        target stays the same one)."""
        if self._committed is not None and _same_target(self._committed, self._target_now):
            return True
        self._committed = None
        rest = abs(float(wrap_angle(heading_error - seeing)))
        arrive = float(np.hypot(*target_xy)) / max(float(np.hypot(*velocity)), 1e-3)
        if arrive <= rest / self.robot.max_va + COMMIT_SLACK:
            self._committed = self._target_now
            return True
        return False

    def _swept(self, velocity: np.ndarray, turn: float, points: np.ndarray) -> Twist:
        """The command itself if the motion it starts keeps clear of every point until the
        robot could have stopped; else the first of: without the turn, slower, only the turn,
        standing still."""
        c = self.config
        horizon = max(c.turn_lookahead, c.guard_latency + float(np.hypot(*velocity)) / c.guard_deceleration)
        for scale, keep_turn in SWEEP_FALLBACKS:
            v, t = velocity * scale, turn if keep_turn else 0.0
            if pf.sweep_is_clear(points, v, t, horizon, HALF_X, HALF_Y, c.guard_margin):
                return Twist(float(v[0]), float(v[1]), t)
        return ZERO_TWIST

    def _blocked(self, world: WorldModel, target: Pose, remaining: float, rel: Pose, final: bool) -> bool:
        """No progress towards this target for blocked_time, or the target is occupied: the
        destination at once, a waypoint on the way once it has been for occupied_time."""
        if self._target is None or not _same_target(self._target, target):  # a new target, not a moving one
            self._target, self._best, self._best_time = target, remaining, world.time
        if remaining < self._best - self.config.blocked_progress:
            self._best, self._best_time = remaining, world.time
        if world.time - self._best_time > self.config.blocked_time:
            return True
        points = world.proximity
        occupied = False
        if len(points) and math.hypot(rel.x, rel.y) < OCCUPIED_REACH:
            near = np.hypot(points[:, 0] - rel.x, points[:, 1] - rel.y)
            occupied = bool(np.any(near < self.config.target_clearance))
        # a person walking on ahead clears a waypoint within a moment; a box stays on it. The
        # destination is where the robot must stop: driving on towards it while it is occupied
        # only takes the robot closer to what is there (where it may not turn any more)
        if not occupied:
            self._occupied_since = None
            return False
        if final:
            return True
        if self._occupied_since is None:
            self._occupied_since = world.time
        return world.time - self._occupied_since >= self.config.occupied_time


def _same_target(a: Pose, b: Pose) -> bool:
    """The same target for the blocked check: within NEW_TARGET in place and in heading, where a
    heading a quarter turn off counts as the same (the planner heads a node on one of the robot's
    two diagonals, and which one may flip as the robot moves round something)."""
    if math.hypot(a.x - b.x, a.y - b.y) >= NEW_TARGET:
        return False
    if math.isnan(a.a) or math.isnan(b.a):
        return math.isnan(a.a) and math.isnan(b.a)
    quarter = math.pi / 2
    off = (float(wrap_angle(a.a - b.a)) + quarter / 2) % quarter - quarter / 2
    return abs(off) < NEW_TARGET


def _same(a: Pose, b: Pose, tolerance: float = 0.05) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) < tolerance and (
        (math.isnan(a.a) and math.isnan(b.a)) or abs(float(wrap_angle(a.a - b.a))) < tolerance)
