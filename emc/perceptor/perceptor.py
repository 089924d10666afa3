"""The perceptor block: sensor data in, usable information for the world model out.

Modes:
- MODE_INIT: the first odometry reading becomes the zero pose (init position).
- MODE_EXECUTE: locate (pose in the zero frame), close proximity, and every new scan:
  scan (laser → walls), merge (into the local map), identify (corners, doors, exit).
  The proximity region also holds points of known walls behind the robot, where the
  laser is blind.
- MODE_IDLE, MODE_DISABLE: the world model is left as it is.
"""
from __future__ import annotations

import numpy as np

from emc.config import Config
from emc.perceptor.features import identify
from emc.perceptor.locate import locate, odometry_pose
from emc.perceptor.merge import is_confirmed, merge
from emc.perceptor.proximity import close_proximity, remembered_walls
from emc.perceptor.scan import fit_walls
from emc.perceptor.types import LocalMap
from emc.world_model import Mode, Status, WorldModel


class Perceptor:
    def __init__(self, config: Config):
        self.config = config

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
            world.pose = locate(world.odometry, world.zero_pose)
        if world.laser_is_new:
            world.proximity = close_proximity(world.laser, self.config.perceptor.proximity_radius)
            if mode == Mode.MODE_EXECUTE:
                self._map(world)
        world.perceptor_status = Status.STATE_DONE if mode == Mode.MODE_INIT else Status.STATE_BUSY

    def _map(self, world: WorldModel) -> None:
        scan = world.laser
        world.current_scan = fit_walls(scan, self.config.scan)
        local = world.local_map if world.local_map is not None else LocalMap()
        local = merge(local, world.current_scan, world.pose, world.time, self.config.merge)
        world.local_map = identify(local, world.pose, scan.angles(), scan.ranges.astype(float), world.time,
                                   self.config.features, world.rejected_doors)
        confirmed = [w for w in local.walls if is_confirmed(w, self.config.merge)]
        if confirmed:
            to_robot = world.pose.inverse()
            segments = to_robot.transform_points(np.array([[w.start, w.end] for w in confirmed]).reshape(-1, 2))
            behind = remembered_walls(segments.reshape(-1, 2, 2), scan, self.config.perceptor.proximity_radius,
                                      self.config.perceptor.memory_spacing)
            world.proximity = np.concatenate((world.proximity, behind))
