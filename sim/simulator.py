"""The PICO simulator: a world file in pymunk, behind the course's IO interface.

pymunk holds the geometry and moves the bodies: walls, cabinets, shut doors and boxes
are static shapes, the robot and the people kinematic bodies whose velocities we set
(the robot's from the base reference, within the simulated PICO's own speed caps and
acceleration limits, `sim.settings.SimSettings`: the robot's own config never reaches here). Doors,
shut, opening on request and shutting during the run, are `sim.doors`. Every
sub-step, pymunk's shape query tells whether the footprint touches anything: the first
contact ends the run, as a bump ended a trial in the course. The laser is cast against
the same geometry by `sim.laser`; odometry integrates the twist as the wheels report it.
When readings are taken and first readable (rates, sweep, latency) is `sim.sensors`.

With `scenario.compute` "charged", the stack's computing takes simulated time too: from a
tick's first `read_laser_data` to its `send_base_reference`, the wall time it took passes in
the world at the previous command before the new one takes effect (so the loop needs no
change; a tick that overruns its period makes `emc.io.Rate` skip to its next slot).
"""
from __future__ import annotations

import math
import sys
import time as walltime

import numpy as np
import pymunk

from emc.geometry import Pose
from emc.io import LaserData, OdometryData
from sim.world import World
from sim import judge
from sim.doors import Doors
from sim.odometry import Odometry
from sim.people import Walker
from sim.sensors import EPS_T, Laser, OdometrySensor, ScanHits
from sim.settings import SimSettings
from sim.truth import GroundTruth

# Random streams, one per purpose: the first four are the ideal simulator's own (their draws
# never change), the realism keys each draw from a stream of their own.
STREAMS = ("drift", "offset", "noise", "fault", "mixed", "wheel_noise", "redraw")


def _line_start() -> str:
    """What starts a line of the run's log on stderr: on a terminal, a return and a clear (a
    progress line may stand there, rewritten in place); elsewhere nothing (no blank lines)."""
    return "\r\033[K" if sys.stderr.isatty() else ""


def _polygon_edges(vertices: np.ndarray) -> np.ndarray:
    return np.stack((vertices, np.roll(vertices, -1, axis=0)), axis=1)


class SimClock:
    """The simulator's time: `sleep_until` runs the simulation up to that moment."""

    def __init__(self, sim: "Simulator", realtime: bool):
        self.sim = sim
        self.realtime = realtime
        self._wall_origin: float | None = None

    def now(self) -> float:
        return self.sim.time

    def sleep_until(self, t: float) -> None:
        self.sim.run_until(t)
        if self.realtime:
            if self._wall_origin is None:
                self._wall_origin = walltime.perf_counter() - self.sim.time
            delay = self._wall_origin + self.sim.time - walltime.perf_counter()
            if delay > 0:
                walltime.sleep(delay)


class Simulator:
    """Implements `emc.io.IO` over a pymunk world, and judges the run from ground truth."""

    def __init__(self, world: World, seed: int, settings: SimSettings | None = None, requested: tuple[int, ...] = (),
                 realtime: bool = False, verbose: bool = False):
        self.world = world
        self.scenario = sc = world.scenario
        self.settings = settings = SimSettings() if settings is None else settings
        self.requested = tuple(requested)
        self.verbose = verbose
        rng = dict(zip(STREAMS, (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(len(STREAMS)))))

        self.space = pymunk.Space()
        gmap = world.map
        fixed = [gmap.wall_segments()] + [_polygon_edges(gmap.cabinet_polygon(i)) for i in range(len(gmap.cabinets))]
        for segs in fixed:
            for a, b in segs:
                self.space.add(pymunk.Segment(self.space.static_body, tuple(a), tuple(b), 0.0))
        for polygon in sc.objects:
            self.space.add(pymunk.Poly(self.space.static_body, [tuple(p) for p in polygon]))
            fixed.append(_polygon_edges(polygon))
        self._fixed_segments = np.concatenate([s.reshape(-1, 2, 2) for s in fixed]) if fixed else np.zeros((0, 2, 2))
        self._block_shapes: dict[int, pymunk.Poly] = {}
        self._segments_dirty = True
        self._segments = self._fixed_segments
        # what stays of the world, by kind, handed with every truth() (the same arrays: drawing caches on them)
        cabinets = tuple(gmap.cabinet_polygon(i) for i in range(len(gmap.cabinets)))
        self._truth_layout = (gmap.wall_segments(), cabinets,
                              np.array([gmap.cabinet_front(i) for i in range(len(cabinets))]).reshape(-1, 2, 2),
                              np.array([gmap.cabinet_visit_square(i) for i in range(len(cabinets))]).reshape(-1, 4, 2),
                              gmap.start_area, sc.start.transform_points(np.asarray(sc.footprint, dtype=float)))
        self._objects = tuple(np.asarray(p, dtype=float) for p in sc.objects)

        # the robot
        self.robot_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.robot_body.position = (sc.start.x, sc.start.y)
        self.robot_body.angle = sc.start.a
        self.footprint = np.asarray(sc.footprint, dtype=float)
        self.robot_shape = pymunk.Poly(self.robot_body, [tuple(p) for p in self.footprint])
        self.space.add(self.robot_body, self.robot_shape)

        # people
        self.walkers = [Walker(p.path) for p in sc.people]
        self.people_bodies = []
        for person, walker in zip(sc.people, self.walkers):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = tuple(walker.state()[0])
            self.space.add(body, pymunk.Circle(body, person.radius))
            self.people_bodies.append(body)

        self.doors = Doors(self.space, gmap.door_segments(), sc.request_doors, self._add_clear_of_robot)
        for door in (*sc.closed_doors, *sc.request_doors):
            self.doors.shut(door)
        self._doors_version = self.doors.version

        # odometry: per-wheel radius factors and the power-on offset, both from the seed
        drift = sc.odometry.drift
        scale = 1.0 + rng["drift"].uniform(-drift, drift, 3) if drift > 0 else np.ones(3)
        if sc.odometry.offset is not None:
            offset = sc.odometry.offset.as_tuple()
        else:
            span = settings.odometry_offset_range
            offset = (float(rng["offset"].uniform(-span, span)), float(rng["offset"].uniform(-span, span)),
                      float(rng["offset"].uniform(-math.pi, math.pi)))
        odo = sc.odometry
        self.odometry = Odometry(scale, offset, odo.noise, rng["wheel_noise"], drift, odo.redraw_s, rng["redraw"])
        self._odometry_sensor = OdometrySensor(self.odometry, settings.odometry_rate_hz, odo.latency)
        self.laser = Laser(sc.laser, sc.laser.rate_hz or settings.laser_rate_hz, sc.faults, settings.physics_dt,
                           rng["noise"], rng["fault"], rng["mixed"])
        self.laser_increment = self.laser.increment
        self.laser.record_pose(0.0, sc.start.x, sc.start.y, sc.start.a)
        self.charged = sc.compute == "charged"
        self._tick_started: float | None = None  # wall clock at this tick's first read (charged compute)

        # state
        self.time = 0.0
        self.command = (0.0, 0.0, 0.0)
        self.velocity = np.zeros(3)  # true robot-frame twist
        self.ended = False
        self.success = False
        self.reason: str | None = None
        self.collisions = 0
        self.distance = 0.0
        self.standstill = judge.Standstill(settings.standstill_speed, settings.standstill_turn)
        self.localization = judge.LocalizationError()
        self.visited: list[int] = []
        self.spoken: list[dict] = []
        self.door_requests: list[dict] = []
        self._pending_doors = sorted(sc.faults.close_door, key=lambda f: f.t)
        self._pending_blocks = list(enumerate(sc.faults.block))
        self._odometry_jumps = sorted(sc.faults.odometry_jump, key=lambda f: f.t)
        self._laser: LaserData | None = None
        self._odom: OdometryData | None = None
        self._last_scan_world: ScanHits | None = None   # the last scan's hits (drawn in the ground truth)
        self._publish_sensors()
        self.clock = SimClock(self, realtime)

    # ----------------------------------------------------------------- IO protocol
    def read_laser_data(self) -> LaserData | None:
        if self.charged and self._tick_started is None:
            self._tick_started = walltime.perf_counter()
        scan, self._laser = self._laser, None
        return scan

    def read_odometry_data(self) -> OdometryData | None:
        reading, self._odom = self._odom, None
        return reading

    def send_base_reference(self, vx: float, vy: float, va: float) -> None:
        values = [float(v) if math.isfinite(v) else 0.0 for v in (vx, vy, va)]  # a NaN command is no command
        caps = (self.settings.max_vx, self.settings.max_vy, self.settings.max_va)
        self._charge_compute()
        self.command = tuple(max(-c, min(c, v)) for v, c in zip(values, caps))

    def _charge_compute(self) -> None:
        """Charged compute: the wall time since this tick's first read passes in the world,
        at the command still in force."""
        if self._tick_started is not None:
            elapsed = walltime.perf_counter() - self._tick_started
            self._tick_started = None
            self.run_until(self.time + elapsed)

    def speak(self, text: str) -> None:
        self.spoken.append({"t": round(self.time, 3), "text": text})
        if self.verbose:
            print(f"{_line_start()}[{self.time:7.2f} s] PICO says: {text}", file=sys.stderr)
        if self.ended:
            return
        x, y = self.robot_body.position
        a = self.robot_body.angle
        gmap = self.world.map
        for i in range(len(gmap.cabinets)):
            if judge.is_visit(x, y, a, gmap.cabinet_visit_square(i), gmap.cabinet_front(i)):
                self.visited.append(i)
        if self.world.challenge == "hospital" and judge.visits_satisfy(self.requested, self.visited):
            self._end("finished", success=True)

    def send_open_door_request(self) -> None:
        """Every request door still shut that the robot stands in front of starts opening.
        Each request is recorded: one entry per door it opened, or one with door None."""
        x, y = self.robot_body.position
        opened = [] if self.ended else self.doors.request(self.time, np.array((x, y)))
        t = round(self.time, 3)
        self.door_requests += [{"t": t, "door": d} for d in opened] or [{"t": t, "door": None}]
        if self.verbose:
            what = f"door {', '.join(map(str, opened))} opens" if opened else "no door in front"
            print(f"{_line_start()}[{self.time:7.2f} s] PICO asks for a door: {what}", file=sys.stderr)

    def ok(self) -> bool:
        return not self.ended

    # ----------------------------------------------------------------- observers
    def observe_estimate(self, estimate: Pose | None) -> None:
        """The robot's map-frame pose estimate this tick (None before its first fit)."""
        if estimate is not None and not self.ended:
            self.localization.add(estimate.as_tuple(), self.true_pose().as_tuple(), self.time)

    def true_pose(self) -> Pose:
        x, y = self.robot_body.position
        return Pose(x, y, (self.robot_body.angle + math.pi) % (2 * math.pi) - math.pi)

    def footprint_world(self) -> np.ndarray:
        return self.true_pose().transform_points(self.footprint)

    def truth(self) -> GroundTruth:
        doors = self.doors.blocking()
        blocks = tuple(self.scenario.faults.block[i].polygon for i in sorted(self._block_shapes))
        return GroundTruth(self.time, self.true_pose(), self.footprint_world(), self._laser_segments().copy(),
                           self._people(),
                           np.zeros((0, 2)) if self._last_scan_world is None else self._last_scan_world.points(),
                           self.scenario.finish_line,
                           *self._truth_layout, objects=self._objects + blocks,
                           shut_doors=self.doors.segments(),
                           request_doors_shut=np.array([d in self.doors.request_doors for d in doors], dtype=bool))

    def result(self) -> dict:
        """The judged part of the run report."""
        out = {"success": self.success, "reason": self.reason, "sim_time_s": round(self.time, 3),
               "collisions": self.collisions, "distance_m": round(self.distance, 4),
               "max_standstill_s": round(self.standstill.longest, 3)}
        if self.world.challenge == "hospital":
            out.update(requested=list(self.requested), visited=list(self.visited),
                       localization=self.localization.summary(), door_requests=list(self.door_requests))
        out["spoken"] = list(self.spoken)
        return out

    # ----------------------------------------------------------------- stepping
    def run_until(self, t: float) -> None:
        dt_max = self.settings.physics_dt
        while not self.ended and self.time < t - EPS_T:
            self.step(min(dt_max, t - self.time))

    def step(self, dt: float) -> None:
        """One physics sub-step of dt seconds, then sensors and the judge."""
        self._apply_faults()
        body = self.robot_body
        before = body.position   # one read each side of the physics step (a pymunk property call)
        self._move_people(dt, before.x, before.y)
        self._drive_robot(dt, body.angle)
        self.space.step(dt)
        self.time += dt
        self.doors.update(self.time)
        vx, vy, va = self.velocity.tolist()
        self.odometry.integrate(vx, vy, va, dt)
        after = body.position
        self.laser.record_pose(self.time, after.x, after.y, body.angle)
        moved = (after - before).length
        self.distance += moved
        self.standstill.update(moved / dt, va, dt)
        self._judge()
        if not self.ended:
            self._publish_sensors()

    def _drive_robot(self, dt: float, angle: float) -> None:
        """Accelerate the twist towards the command, within the limits, and set the body's
        world-frame velocity from it (at the heading `angle`)."""
        lim_xy, lim_a = self.settings.max_acc_xy * dt, self.settings.max_acc_a * dt
        (vx, vy, va), (cx, cy, ca) = self.velocity.tolist(), self.command
        vx += max(-lim_xy, min(lim_xy, cx - vx))
        vy += max(-lim_xy, min(lim_xy, cy - vy))
        va += max(-lim_a, min(lim_a, ca - va))
        self.velocity = np.array((vx, vy, va))
        c, s = math.cos(angle), math.sin(angle)
        self.robot_body.velocity = (c * vx - s * vy, s * vx + c * vy)
        self.robot_body.angular_velocity = va

    def _move_people(self, dt: float, rx: float, ry: float) -> None:
        """Each person walks on, unless the robot (centred at rx, ry) stands close ahead."""
        pause = self.settings.person_pause_distance
        for person, walker, body in zip(self.scenario.people, self.walkers, self.people_bodies):
            (px, py), (dx, dy) = walker.where()
            ahead = (rx - px) * dx + (ry - py) * dy > 0.0
            if not (ahead and self.robot_shape.point_query((px, py)).distance - person.radius < pause):
                walker.advance(person.speed * dt)
            (tx, ty), _ = walker.where()
            bx, by = body.position
            body.velocity = ((tx - bx) / dt, (ty - by) / dt)

    def _judge(self) -> None:
        if self.space.shape_query(self.robot_shape):
            self.collisions += 1
            self._end("collision", success=False)
        elif self.scenario.finish_line is not None and judge.past_finish_line(
                self.footprint_world(), self.scenario.finish_line, np.array((self.scenario.start.x, self.scenario.start.y))):
            self._end("finished", success=True)
        elif self.time >= self.scenario.time_limit - EPS_T:
            self._end("timeout", success=False)

    def _end(self, reason: str, success: bool) -> None:
        self.ended, self.reason, self.success = True, reason, success
        self.velocity = np.zeros(3)
        self.robot_body.velocity = (0.0, 0.0)
        self.robot_body.angular_velocity = 0.0

    def abort(self) -> None:
        """The robot's software gave up or failed before the simulator ended the run."""
        if not self.ended:
            self._end("aborted", success=False)

    # ----------------------------------------------------------------- faults
    def _add_clear_of_robot(self, shape: pymunk.Shape, margin: float = 0.0) -> bool:
        """Add a static shape unless it would come within `margin` of the robot (doors and
        blocks never appear onto the robot, and a block is not put down right in front of
        it: they wait until the way is clear)."""
        probe = self.robot_shape
        if margin > 0.0:   # the footprint grown by the margin, probed and never added
            probe = pymunk.Poly(self.robot_body, [tuple(p) for p in self.footprint], radius=margin)
        self.space.add(shape)
        if any(hit.shape is shape for hit in self.space.shape_query(probe)):
            self.space.remove(shape)
            return False
        return True

    def _apply_faults(self) -> None:
        while self._pending_doors and self._pending_doors[0].t <= self.time + EPS_T:
            if not self.doors.shut(self._pending_doors[0].door):
                break
            self._pending_doors.pop(0)
        for entry in list(self._pending_blocks):
            index, block = entry
            if index not in self._block_shapes and block.t0 <= self.time + EPS_T < block.t1:
                shape = pymunk.Poly(self.space.static_body, [tuple(p) for p in block.polygon])
                if self._add_clear_of_robot(shape, self.settings.block_clearance):
                    self._block_shapes[index] = shape
                    self._segments_dirty = True
            elif index in self._block_shapes and self.time + EPS_T >= block.t1:
                self.space.remove(self._block_shapes.pop(index))
                self._pending_blocks.remove(entry)
                self._segments_dirty = True
            elif self.time + EPS_T >= block.t1:
                self._pending_blocks.remove(entry)
        while self._odometry_jumps and self._odometry_jumps[0].t <= self.time + EPS_T:
            jump = self._odometry_jumps.pop(0)
            self.odometry.jump(jump.dx, jump.dy, jump.da)

    # ----------------------------------------------------------------- sensors
    def _laser_segments(self) -> np.ndarray:
        if self._segments_dirty or self._doors_version != self.doors.version:
            blocks = [_polygon_edges(self.scenario.faults.block[i].polygon) for i in sorted(self._block_shapes)]
            self._segments = np.concatenate([self._fixed_segments, self.doors.segments(), *blocks])
            self._segments_dirty = False
            self._doors_version = self.doors.version
        return self._segments

    def _people(self) -> np.ndarray:
        return np.array([(b.position.x, b.position.y, p.radius)
                         for b, p in zip(self.people_bodies, self.scenario.people)]).reshape(-1, 3)

    def _publish_sensors(self) -> None:
        odom = self._odometry_sensor.update(self.time)
        if odom is not None:
            self._odom = odom
        scan = self.laser.update(self.time, self.true_pose, self._laser_segments, self._people)
        if scan is not None:
            self._laser, self._last_scan_world = scan
