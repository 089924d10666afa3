"""The path planner's escape-room legs (the seed's "Drive_to_door" and "Drive_to_exit"): the
door the robot heads for, kept while the perceptor still sees it, and the targets that line
the robot up on its corridor and take it through. The geometry is in planner/escape.py."""
from __future__ import annotations

import numpy as np

from emc.config import EscapeConfig
from emc.geometry import Pose, wrap_angle
from emc.perceptor.types import Exit
from emc.planner import escape as geo
from emc.world_model import Status, WorldModel

CARROT_LEAD = 0.6  # m ahead on the corridor axis


class EscapeLegs:
    def __init__(self, config: EscapeConfig):
        self.config = config
        self._exit: Exit | None = None

    def current_exit(self, world: WorldModel) -> Exit | None:
        local = world.local_map
        if local is not None and local.exit is not None:
            self._exit = local.exit
        return self._exit

    def drive_to_door(self, world: WorldModel, pose: Pose) -> None:
        """PP_MODE_DRIVE_TO_DOOR: line up on the axis of the best open door, without stopping;
        STATE_DONE when lined up, STATE_ERROR when the door turned out to be no door."""
        local = world.local_map
        if local is None or local.exit is None:  # the door is gone: it was none
            self._exit = None
            world.planner_status = Status.STATE_ERROR
            return
        exit_ = self.current_exit(world)
        margin = self.config.corridor_margin
        approach = geo.approach_point(exit_, self.config.approach_distance, margin)
        beyond = geo.exit_target(exit_, self.config.past_end, margin)
        along, lateral = geo.along_axis(exit_, np.array((pose.x, pose.y)))
        heading_ok = abs(float(wrap_angle(approach.a - pose.a))) < 0.3
        lined_up = (-self.config.approach_distance - self.config.pass_radius <= along
                    and abs(lateral) < min(0.1, exit_.width / 4) and heading_ok)
        world.next_node = approach
        world.destination = beyond
        world.path = [approach, beyond]
        world.planner_status = Status.STATE_DONE if lined_up else Status.STATE_BUSY

    def drive_to_exit(self, world: WorldModel, pose: Pose) -> None:
        """PP_MODE_DRIVE_TO_EXIT: along the corridor's axis until past the end of its walls."""
        exit_ = self.current_exit(world)
        if exit_ is None:
            world.planner_status = Status.STATE_ERROR
            return
        here = np.array((pose.x, pose.y))
        along, _ = geo.along_axis(exit_, here)
        heading = geo.corridor_heading(exit_, self.config.corridor_margin)
        # a carrot on the axis ahead pulls the robot onto the centre line at once; the
        # destination moves on ahead of it, so the robot never slows down in the corridor
        carrot = exit_.entrance + exit_.axis * (max(along, 0.0) + CARROT_LEAD)
        far = exit_.entrance + exit_.axis * (max(along, 0.0) + CARROT_LEAD + 2.0)
        world.next_node = Pose(float(carrot[0]), float(carrot[1]), heading)
        world.destination = Pose(float(far[0]), float(far[1]), heading)
        world.path = [world.next_node, world.destination]
        points = pose.transform_points(world.proximity) if len(world.proximity) else np.empty((0, 2))
        past = along > self.config.approach_distance and (
            (exit_.open_end and along > exit_.length_seen + self.config.past_end)
            or geo.beside_nothing(exit_, points, along, self.config.past_end))
        world.planner_status = Status.STATE_DONE if past else Status.STATE_BUSY
