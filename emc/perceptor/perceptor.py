"""The perceptor block: sensor data in, usable information for the world model out.

Modes:
- MODE_INIT: the first odometry reading becomes the zero pose (init position).
- MODE_EXECUTE: locate (pose in the zero frame), close proximity, and on every new scan:
  scan (laser → walls), merge (into the local map), and then
  - with no global map (escape): identify corners, doors and the exit;
  - once fitted on the global map (hospital): align against it, and spot shut doorways.
  The proximity region (for the drive) and the wider surroundings (for the planner) also
  hold, behind the robot where the laser is blind, points of known walls and, on the
  global map, the clutter the laser saw there before (perceptor/memory.py).
- PC_MODE_FIT: as MODE_EXECUTE, and fit the robot on the global map from the scans
  gathered so far (the robot turns meanwhile); STATE_DONE once the fit is good and unique.
- MODE_IDLE, MODE_DISABLE: the world model is left as it is.

Time: a scan is taken at its timestamp (and each beam a time_increment after the one
before) while the robot drives on. Its beams are put where they were seen from, by the
recent odometry (perceptor/odometry_history.py), and on ticks without a new scan the points
the drive steers by are carried along by the odometry; `world.scan_age` says how old they are.
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import Config
from emc.geometry import Pose, wrap_angle
from emc.perceptor import localize
from emc.perceptor.features import identify
from emc.perceptor.hospital_map import DoorBand, door_band, off_doorways, seen_open, shut_doorways
from emc.perceptor.locate import is_odometry_jump, locate, odometry_pose, rebased_zero
from emc.perceptor.memory import Memory, recalled, remember, with_hidden_side
from emc.perceptor.merge import is_confirmed, merge
from emc.perceptor.odometry_history import OdometryHistory, deskewed_points
from emc.perceptor.people import Track, blobs, track
from emc.perceptor.proximity import beam_trig, close_proximity, remembered_walls, scan_points
from emc.perceptor.scan import fit_walls
from emc.io import OdometryData
from emc.perceptor.types import LocalMap
from emc.segments import face_bounds, faces_near
from emc.world_model import Mode, Status, WorldModel

TIME_EPS = 1e-6  # s: stamps this close are one moment (both are sums of float sub-steps)


def _moved_beyond(pose: Pose, since: Pose, distance: float, turn: float) -> bool:
    return math.hypot(pose.x - since.x, pose.y - since.y) > distance or abs(float(wrap_angle(pose.a - since.a))) > turn


class Perceptor:
    def __init__(self, config: Config):
        self.config = config
        self._field: localize.DistanceField | None = None
        self._fit_clouds: list[np.ndarray] = []   # zero-frame points of the scans seen while fitting
        self._fit_heading: float | None = None    # heading at the last fit attempt
        self._fit_origin: Pose | None = None      # zero-frame pose of the first scan gathered for the fit
        self._scans = 0
        self._points = np.empty((0, 2))          # this scan's valid beams, robot frame
        self._ranges = np.empty(0)               # ... and their distances from the robot
        self._memory = Memory()                  # clutter seen and now behind the robot (zero frame)
        self._map_walls: np.ndarray | None = None  # the global map's walls and cabinets (S, 2, 2)
        self._map_bounds: tuple[np.ndarray, np.ndarray] | None = None  # their bounding boxes (face_bounds)
        self._door_band: DoorBand | None = None    # the nodes near the global map's doorways (door_band)
        self._aligned_at: Pose | None = None     # the odometry pose (zero frame) of the last accepted alignment
        self._confirmed_at: Pose | None = None   # ... of the last scan that agreed with the estimate (accepted or
                                                 # consistent): tracking is lost only this far from it
        self._odometry: OdometryData | None = None  # the last reading, to tell a jump from a motion
        p = config.perceptor
        self._history = OdometryHistory(p.history_span, p.history_extrapolate)  # zero-frame poses a moment back
        self._pose_time: float | None = None     # the time of world.pose (its odometry reading's stamp)
        self._scan_pose: Pose | None = None      # zero-frame pose at which this scan was taken
        self._tracks: list[Track] = []           # what the map does not explain, followed (map frame)
        self._next_track = 0

    def step(self, world: WorldModel) -> None:
        mode = world.perceptor_mode
        if mode in (Mode.MODE_IDLE, Mode.MODE_DISABLE):
            return
        if world.zero_pose is None:
            if world.odometry is None:
                world.perceptor_status = Status.STATE_BUSY
                return
            world.zero_pose = odometry_pose(world.odometry)
        if world.odometry_is_new:
            self._gate_odometry(world)
            moved_from = world.pose
            world.pose = locate(world.odometry, world.zero_pose)
            self._pose_time = world.odometry.timestamp
            self._history.add(self._pose_time, world.pose)
            if world.map_from_zero is not None:
                world.map_pose = world.map_from_zero.compose(world.pose)
            if not world.laser_is_new and moved_from is not None:
                self._carry_points(world, moved_from)
        if mode == Mode.PC_MODE_FIT and world.tracking_lost and world.map_from_zero is not None:
            self._start_relocation(world)
        status = Status.STATE_DONE if mode == Mode.MODE_INIT else Status.STATE_BUSY
        if world.laser_is_new:
            self._points = self._scan_points(world)  # once per scan: every step below uses them
            if mode in (Mode.MODE_EXECUTE, Mode.PC_MODE_FIT):
                self._scans += 1
                # on the global map the local map only shows what the robot sees: every few scans do
                if world.map_from_zero is None or self._scans % self.config.perceptor.map_every == 0:
                    self._map(world)
                self._remember_behind(world)  # the proximity region and the surroundings
                if world.global_map is not None:
                    if mode == Mode.PC_MODE_FIT and world.map_from_zero is None:
                        self._fit(world)
                    elif world.map_from_zero is not None:
                        # odometry drifts by millimetres a tick: aligning every few scans holds the
                        # estimate as well and leaves the tick time to the rest of the stack
                        if self._scans % self.config.perceptor.align_every == 0:
                            self._align(world)
                        self._check_doors(world)
                        if self._scans % self.config.people.every == 0:
                            self._track_people(world)
            else:  # MODE_INIT: only this scan's points
                world.proximity = close_proximity(self._points, self.config.perceptor.proximity_radius)
        if mode == Mode.PC_MODE_FIT:
            status = Status.STATE_DONE if world.map_from_zero is not None else Status.STATE_BUSY
        if world.laser is not None and self._pose_time is not None:
            world.scan_age = max(self._pose_time - world.laser.timestamp, 0.0)
            world.scan_stale = world.scan_age > self.config.perceptor.max_scan_age
        world.perceptor_status = status

    # ------------------------------------------------------------------ time
    def _scan_points(self, world: WorldModel) -> np.ndarray:
        """This scan's valid beams in the robot frame of world.pose. A scan taken when the
        pose was (no latency, no sweep: the 2019 simulator) is used as it is; otherwise each
        beam is put where it was seen from, by the odometry history."""
        scan = world.laser
        self._scan_pose = world.pose
        if self._pose_time is None or world.pose is None:
            return scan_points(scan)
        late = abs(self._pose_time - scan.timestamp) > TIME_EPS
        if not late and scan.time_increment <= 0.0:
            return scan_points(scan)
        self._scan_pose = self._history.pose_at(scan.timestamp)
        ranges = np.asarray(scan.ranges, dtype=float)
        valid = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
        beams = np.flatnonzero(valid)
        times = scan.timestamp + scan.time_increment * beams
        cos, sin = beam_trig(scan)
        return deskewed_points(ranges[valid], None, times, self._history, self._pose_time, (cos[valid], sin[valid]))

    def _carry_points(self, world: WorldModel, moved_from: Pose) -> None:
        """No new scan this tick: what the drive steers by is carried into the new robot frame
        by the odometry (it was left in the old one), until the scan is too old to trust."""
        motion = world.pose.relative_to(moved_from).inverse()
        for name in ("proximity", "surroundings"):
            points = getattr(world, name)
            if points is not None and len(points):
                setattr(world, name, motion.transform_points(points))
        self._points = motion.transform_points(self._points) if len(self._points) else self._points

    def _gate_odometry(self, world: WorldModel) -> None:
        """A reading further from the last one than the base can move in between is a jump of
        the odometry, not of the robot: the zero frame absorbs it, and the robot is taken to
        have gone on at its last command."""
        previous, self._odometry = self._odometry, world.odometry
        if previous is None:
            return
        p, r = self.config.perceptor, self.config.robot
        if is_odometry_jump(previous, world.odometry, math.hypot(r.max_vx, r.max_vy), r.max_va,
                            p.odometry_jump_distance, p.odometry_jump_turn):
            dt = max(world.odometry.timestamp - previous.timestamp, 0.0)
            c = world.command
            world.zero_pose = rebased_zero(world.zero_pose, previous, world.odometry,
                                           Pose(c.vx * dt, c.vy * dt, c.va * dt))
            world.odometry_jumps += 1

    # ------------------------------------------------------------------ local map
    def _map(self, world: WorldModel) -> None:
        scan = world.laser
        world.current_scan = fit_walls(scan, self.config.scan)
        local = world.local_map if world.local_map is not None else LocalMap()
        local = merge(local, world.current_scan, self._scan_pose, world.time, self.config.merge)
        if world.global_map is None:
            local = identify(local, self._scan_pose, scan.angles(), scan.ranges.astype(float), world.time,
                             self.config.features, world.rejected_doors)
        world.local_map = local

    def _clutter_behind(self, world: WorldModel, radius: float, ranges: np.ndarray) -> np.ndarray:
        """Clutter seen before and now in the laser's blind sector, within `radius`: a box, a
        shut door or a person that the robot turned its back on is still there. Points on
        the global map's walls are left to the map once the robot is fitted on it; the rest
        is remembered with its hidden side. `ranges`: the distance of each of this scan's points."""
        p = self.config.perceptor
        reach = radius + p.memory_reach
        if self._scans % p.memory_every == 0:   # what the laser saw changes little from scan to scan
            seen = self._points[ranges < reach][:: p.memory_stride]
            if world.map_from_zero is not None and len(seen):
                on_map = self._distance_field(world).lookup(world.map_pose.transform_points(seen)) < p.memory_off_map
                seen = seen[~on_map]
            seen = with_hidden_side(seen, p.memory_depth, p.memory_depth_step)
            self._memory = remember(self._memory, world.pose, world.laser, seen, world.time, reach, p.memory_max_age)
        return recalled(self._memory, world.pose, world.laser, radius)

    def _track_people(self, world: WorldModel) -> None:
        """world.people: this scan's points within reach that the global map does not explain,
        in blobs, matched to the tracks of the scans before (perceptor/people.py)."""
        c = self.config.people
        beams = self._points[::c.beam_stride]
        points = beams[self._ranges[::c.beam_stride] <= c.reach]
        here = world.map_pose            # the scan's points are in its robot frame (_scan_points)
        on_map = here.transform_points(points) if len(points) else points
        clutter = on_map[self._distance_field(world).lookup(on_map) > c.off_map] if len(on_map) else on_map
        found = blobs(clutter, np.array((here.x, here.y)), c.join, c.min_points, c.max_size)
        self._tracks, self._next_track = track(self._tracks, found, world.laser.timestamp, self._next_track,
                                               c.gate, c.window, c.forget_after, c.moving_speed, c.walk_time,
                                               c.shape_change, c.straightness, c.walker_size)
        world.people = self._tracks

    def _remember_behind(self, world: WorldModel) -> None:
        """The surroundings (for the planner) and the proximity region (for the drive): this
        scan's points, and in the laser's blind sector the known walls (the global map's once
        fitted, else the confirmed walls of the local map) and, on the global map, the
        clutter seen a moment ago that is now behind the robot."""
        p = self.config.perceptor
        radius = p.surroundings_radius
        # each point's distance once, for close_proximity's filter and the clutter's (the same numbers)
        ranges = np.hypot(self._points[:, 0], self._points[:, 1])
        self._ranges = ranges            # the people tracker's too, later this scan
        parts = [self._points[ranges <= radius]]
        if world.global_map is not None:
            # only where there is clutter the map does not know (boxes, people, shut doors): in
            # an escape room the local map's walls cover the blind sector, and smeared memories
            # of them (odometry lags a scan by up to one reading) would crowd a 0.55 m corridor
            parts.append(self._clutter_behind(world, radius, ranges))
        segments = None
        if world.map_from_zero is not None:
            # only the map's faces about the robot can come within the radius (a big map has hundreds)
            walls = self._map_segments(world)
            if self._map_bounds is None:
                self._map_bounds = face_bounds(walls)
            segments = faces_near(walls, (world.map_pose.x, world.map_pose.y), radius, self._map_bounds)
            to_robot = world.map_pose.inverse()
        elif world.local_map is not None:
            # only walls seen a moment ago: an older one was placed by an odometry that has drifted
            # since (a degree per full turn), and its ghost beside the true wall would narrow a
            # 0.55 m corridor until the robot jams in it
            confirmed = [w for w in world.local_map.walls if is_confirmed(w, self.config.merge)
                         and world.time - w.last_seen <= p.wall_memory_age]
            if confirmed:
                segments, to_robot = np.array([[w.start, w.end] for w in confirmed]), world.pose.inverse()
        if segments is not None:
            robot_frame = to_robot.transform_points(segments.reshape(-1, 2)).reshape(-1, 2, 2)
            parts.append(remembered_walls(robot_frame, world.laser, radius, p.memory_spacing))
        world.surroundings = np.concatenate(parts)
        world.proximity = close_proximity(world.surroundings, p.proximity_radius)

    # ------------------------------------------------------------------ global map
    def _map_segments(self, world: WorldModel) -> np.ndarray:
        if self._map_walls is None:
            self._map_walls = localize.map_segments(world.global_map)
        return self._map_walls

    def _distance_field(self, world: WorldModel) -> localize.DistanceField:
        if self._field is None:
            c = self.config.localize
            self._field = localize.build_distance_field(self._map_segments(world), c.resolution, c.margin)
        return self._field

    def _doorway_band(self, world: WorldModel) -> DoorBand:
        if self._door_band is None:
            p = self.config.perceptor
            self._door_band = door_band(world.global_map.door_segments(), p.door_tolerance, p.door_band_cell)
        return self._door_band

    def _fit(self, world: WorldModel) -> None:
        """Fit on the first scan; while it is not unique, gather the scans of the turn (and of
        the turns from other spots the task manager moves it to) and try again every
        `fit_retry_turn` radians. The scans are gathered in the zero frame and fitted in the
        frame of the first one, whose pose lies in the start area however far the robot has
        moved since: a view that looks the same turned round (a symmetric hallway) is told
        apart by what the robot saw from where it went."""
        c, p = self.config.localize, self.config.perceptor
        points = self._points[:: p.fit_beam_stride]
        if self._fit_origin is None:
            self._fit_origin = world.pose
        self._fit_clouds.append(world.pose.transform_points(points))
        if self._fit_heading is not None and abs(float(wrap_angle(world.pose.a - self._fit_heading))) < p.fit_retry_turn:
            return
        self._fit_heading = world.pose.a
        cloud = self._fit_origin.inverse().transform_points(np.concatenate(self._fit_clouds))
        area = world.relocate_area if world.relocate_area is not None else world.global_map.start_area
        result = localize.global_fit(cloud, self._distance_field(world), area, c, world.global_map.door_segments())
        world.fit_searches += 1
        world.fit_score = result.score
        # the last turn allowed: the better of two nearly alike poses rather than none (a start
        # area in a hallway of repeated rooms), when it is clearly the better one
        last_resort = (world.fit_last_turn and not world.tracking_lost and result.runner_up is not None
                       and result.runner_up_score - result.score >= p.last_turn_fit_margin)
        if (result.unique or last_resort) and result.inliers >= p.min_fit_inliers:
            world.map_from_zero = result.pose.compose(self._fit_origin.inverse())
            world.map_pose = world.map_from_zero.compose(world.pose)
            self._aligned_at = self._confirmed_at = world.pose
            if world.tracking_lost:
                world.tracking_lost, world.relocate_area = False, None
                world.relocations += 1
            else:
                world.fit_time = world.time
            self._fit_clouds.clear()
            self._fit_origin = self._fit_heading = None
        elif world.tracking_lost:   # not round the last estimate: look farther, each try twice as far
            centre = world.relocate_area.mean(axis=0)
            world.relocate_area = centre + p.relocate_growth * (world.relocate_area - centre)

    def _align(self, world: WorldModel) -> None:
        c, p = self.config.localize, self.config.perceptor
        points = self._points[:: p.align_beam_stride]
        predicted = world.map_from_zero.compose(world.pose)
        doors = world.global_map.door_segments()
        if len(doors):
            points = points[off_doorways(predicted.transform_points(points), doors, p.door_tolerance,
                                         self._doorway_band(world))]
        # a scan the map explains badly (a person right in front) right after a good alignment,
        # with the odometry hardly moved since, is clutter, not an odometry error worth a search
        moved = self._aligned_at is None or _moved_beyond(world.pose, self._aligned_at, p.search_after,
                                                         p.search_after_turn)
        pose, inliers, accepted, searched, consistent = localize.align(points, self._distance_field(world), predicted,
                                                                       c, search_when_unclear=moved)
        world.fit_searches += int(searched)
        if consistent:
            self._confirmed_at = world.pose
        if accepted:
            self._aligned_at = world.pose
            # odometry drifts by millimetres per tick: a larger correction is followed only a
            # step at a time, so that a scan the map explains badly (a person right in front,
            # a shut door that continues a wall) cannot drag the estimate away
            step = pose.relative_to(predicted)
            shift = math.hypot(step.x, step.y)
            scale = min(1.0, p.align_max_step / shift) if shift > 0 else 1.0
            turn = max(-p.align_max_turn, min(p.align_max_turn, step.a))
            pose = predicted.compose(Pose(step.x * scale, step.y * scale, turn))
            world.map_from_zero = pose.compose(world.pose.inverse())
            world.map_pose = pose
        else:
            # lost only after driving this far with no scan agreeing: one that the map explains
            # too weakly to correct the estimate, but where the odometry says, confirms it
            world.map_pose = predicted
            if self._confirmed_at is not None and _moved_beyond(world.pose, self._confirmed_at, p.lost_distance,
                                                                p.lost_turn):
                self._lose_track(world)

    def _lose_track(self, world: WorldModel) -> None:
        """The robot moved on this far and no scan fitted the map: the odometry alone is not
        to be driven by. Say so; the task manager stops the robot and has it fitted again
        around the last estimate."""
        if not world.tracking_lost:
            r = self.config.perceptor.relocate_radius
            x, y = world.map_pose.x, world.map_pose.y
            world.relocate_area = np.array([[x - r, y - r], [x + r, y - r], [x + r, y + r], [x - r, y + r]])
            world.tracking_lost = True

    def _start_relocation(self, world: WorldModel) -> None:
        world.map_from_zero = world.map_pose = None
        self._fit_clouds.clear()
        self._fit_origin = self._fit_heading = None

    def _check_doors(self, world: WorldModel) -> None:
        """Which of the map's doorways the laser sees shut, and which open (every door_every scans:
        doors change slowly)."""
        p = self.config.perceptor
        doors = world.global_map.door_segments()
        if len(doors) and self._scans % p.door_every == 0:
            all_points = world.map_pose.transform_points(self._points)
            shut = shut_doorways(all_points, doors, p.door_tolerance, p.door_min_share, p.door_bin,
                                 self._doorway_band(world))
            opened = seen_open(world.map_from_zero.compose(self._scan_pose), doors, world.laser.angles(), world.laser.ranges.astype(float),
                               p.door_open_depth)
            world.shut_doors = (world.shut_doors | shut) - (opened - shut)
            world.doors_seen_shut |= shut
