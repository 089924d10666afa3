"""The perceptor block: sensor data in, usable information for the world model out.

Modes: MODE_INIT takes the first odometry reading as the zero pose; MODE_EXECUTE
locates the robot in the zero frame and refreshes the close-proximity region.
MODE_IDLE and MODE_DISABLE leave the world model untouched.
"""
from __future__ import annotations

from emc.config import PerceptorConfig
from emc.perceptor.locate import locate, odometry_pose
from emc.perceptor.proximity import close_proximity
from emc.world_model import Mode, Status, WorldModel


class Perceptor:
    def __init__(self, config: PerceptorConfig):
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
            world.proximity = close_proximity(world.laser, self.config.proximity_radius)
        world.perceptor_status = Status.STATE_DONE if mode == Mode.MODE_INIT else Status.STATE_BUSY
