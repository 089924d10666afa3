"""The path planner block: turns the task manager's mode into the drive controller's next
node (and the destination it leads to).

Escape-room modes (the seed's "Drive_to_door" and "Drive_to_exit", plus our fallback):
- PP_MODE_ROTATE: turn on the spot; STATE_DONE once `scan_turn` radians are turned.
- PP_MODE_EXPLORE: drive to another spot of the room; STATE_DONE there.
- PP_MODE_DRIVE_TO_DOOR: line up on the axis of the best open door, without stopping;
  STATE_DONE when lined up, STATE_ERROR when the door turned out to be no door.
- PP_MODE_DRIVE_TO_EXIT: along the corridor's axis until past the end of its walls.
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import EscapeConfig
from emc.geometry import Pose, wrap_angle
from emc.perceptor.types import Exit
from emc.planner import escape as geo
from emc.world_model import Mode, Status, WorldModel

CARROT_LEAD = 0.6  # m ahead on the corridor axis
ROTATE_LEAD = 1.0  # rad: the rotate target stays this far ahead, so the turn goes at full rate


class PathPlanner:
    def __init__(self, escape: EscapeConfig):
        self.escape = escape
        self._mode: Mode | None = None
        self._turned = 0.0
        self._last_heading: float | None = None
        self._explore: Pose | None = None
        self._scans = 0
        self._exit: Exit | None = None

    def step(self, world: WorldModel) -> None:
        mode = world.planner_mode
        entered = mode != self._mode
        self._mode = mode
        pose = world.pose
        if mode == Mode.PP_MODE_ROTATE:
            self._rotate(world, pose, entered)
        elif mode == Mode.PP_MODE_EXPLORE:
            self._explore_step(world, pose, entered)
        elif mode == Mode.PP_MODE_DRIVE_TO_DOOR:
            self._drive_to_door(world, pose)
        elif mode == Mode.PP_MODE_DRIVE_TO_EXIT:
            self._drive_to_exit(world, pose)
        else:  # MODE_IDLE, MODE_DISABLE
            world.next_node = None
            world.destination = None
            world.path = []
            world.planner_status = Status.STATE_DONE

    # ------------------------------------------------------------------ escape modes
    def _rotate(self, world: WorldModel, pose: Pose, entered: bool) -> None:
        if entered:
            self._turned, self._last_heading = 0.0, pose.a
        self._turned += abs(float(wrap_angle(pose.a - self._last_heading)))
        self._last_heading = pose.a
        world.next_node = Pose(pose.x, pose.y, float(wrap_angle(pose.a + ROTATE_LEAD)))
        world.destination = world.next_node
        world.path = []
        world.planner_status = Status.STATE_DONE if self._turned >= self.escape.scan_turn else Status.STATE_BUSY

    def _explore_step(self, world: WorldModel, pose: Pose, entered: bool) -> None:
        if entered or self._explore is None:
            self._scans += 1
            self._explore = geo.explore_target(world.local_map, pose, self.escape.explore_step, self._scans)
        world.next_node = world.destination = self._explore
        world.path = [self._explore]
        reached = math.hypot(self._explore.x - pose.x, self._explore.y - pose.y) < self.escape.pass_radius
        if reached:
            world.planner_status = Status.STATE_DONE
        elif world.drive_status == Status.STATE_ERROR and not entered:
            world.planner_status = Status.STATE_ERROR
        else:
            world.planner_status = Status.STATE_BUSY

    def _current_exit(self, world: WorldModel) -> Exit | None:
        local = world.local_map
        if local is not None and local.exit is not None:
            self._exit = local.exit
        return self._exit

    def _drive_to_door(self, world: WorldModel, pose: Pose) -> None:
        local = world.local_map
        if local is None or local.exit is None:  # the door is gone: it was none
            self._exit = None
            world.planner_status = Status.STATE_ERROR
            return
        exit_ = self._current_exit(world)
        margin = self.escape.corridor_margin
        approach = geo.approach_point(exit_, self.escape.approach_distance, margin)
        beyond = geo.exit_target(exit_, self.escape.past_end, margin)
        along, lateral = geo.along_axis(exit_, np.array((pose.x, pose.y)))
        heading_ok = abs(float(wrap_angle(approach.a - pose.a))) < 0.3
        lined_up = (-self.escape.approach_distance - self.escape.pass_radius <= along
                    and abs(lateral) < min(0.1, exit_.width / 4) and heading_ok)
        world.next_node = approach
        world.destination = beyond
        world.path = [approach, beyond]
        world.planner_status = Status.STATE_DONE if lined_up else Status.STATE_BUSY

    def _drive_to_exit(self, world: WorldModel, pose: Pose) -> None:
        exit_ = self._current_exit(world)
        if exit_ is None:
            world.planner_status = Status.STATE_ERROR
            return
        here = np.array((pose.x, pose.y))
        along, _ = geo.along_axis(exit_, here)
        heading = geo.corridor_heading(exit_, self.escape.corridor_margin)
        # a carrot on the axis ahead pulls the robot onto the centre line at once; the
        # destination moves on ahead of it, so the robot never slows down in the corridor
        carrot = exit_.entrance + exit_.axis * (max(along, 0.0) + CARROT_LEAD)
        far = exit_.entrance + exit_.axis * (max(along, 0.0) + CARROT_LEAD + 2.0)
        world.next_node = Pose(float(carrot[0]), float(carrot[1]), heading)
        world.destination = Pose(float(far[0]), float(far[1]), heading)
        world.path = [world.next_node, world.destination]
        points = pose.transform_points(world.proximity) if len(world.proximity) else np.empty((0, 2))
        past = along > self.escape.approach_distance and (
            (exit_.open_end and along > exit_.length_seen + self.escape.past_end)
            or geo.beside_nothing(exit_, points, along, self.escape.past_end))
        world.planner_status = Status.STATE_DONE if past else Status.STATE_BUSY
