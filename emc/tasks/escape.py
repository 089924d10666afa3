"""The escape room's task manager: scan, drive to a door, line up, leave through the
corridor. Fallbacks the original lacked: no door after a full turn → move to another
spot and scan again; an opening that turns out to be no door → forget it and go on;
never stand still for long.

    phase          planner mode             leaves when ...
    INIT           idle                     the perceptor has its zero pose        → SCAN
    SCAN           PP_MODE_ROTATE           an open door is known                   → DRIVE_TO_DOOR
                                            a full turn without one                 → EXPLORE (or GIVE_UP)
    EXPLORE        PP_MODE_EXPLORE          an open door is known                   → DRIVE_TO_DOOR
                                            the spot is reached, or unreachable     → SCAN
    DRIVE_TO_DOOR  PP_MODE_DRIVE_TO_DOOR    lined up on the corridor's axis          → DRIVE_TO_EXIT
                                            the door was no door, or is blocked     → SCAN (door forgotten)
    DRIVE_TO_EXIT  PP_MODE_DRIVE_TO_EXIT    past the end of the corridor's walls    → DONE
                                            blocked                                 → SCAN (door forgotten)
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import EscapeConfig
from emc.tasks.table import Phase, TableTaskManager, Transition
from emc.world_model import Mode, Status, WorldModel

E, I = Mode.MODE_EXECUTE, Mode.MODE_IDLE


class EscapeTaskManager(TableTaskManager):
    def __init__(self, config: EscapeConfig):
        self.config = config
        self.scans = 0
        self._still_since = 0.0
        self._last_xy: tuple[float, float, float] | None = None
        phases = [
            Phase("INIT", Mode.MODE_INIT, I, I),
            Phase("SCAN", E, Mode.PP_MODE_ROTATE, E),
            Phase("EXPLORE", E, Mode.PP_MODE_EXPLORE, E),
            Phase("DRIVE_TO_DOOR", E, Mode.PP_MODE_DRIVE_TO_DOOR, E),
            Phase("DRIVE_TO_EXIT", E, Mode.PP_MODE_DRIVE_TO_EXIT, E),
            Phase("DONE", I, I, I, final="finished"),
            Phase("GIVE_UP", I, I, I, final="gave_up"),
        ]
        door = self.door_known
        transitions = [
            Transition("INIT", lambda w: w.perceptor_status == Status.STATE_DONE, "SCAN", "zero pose set"),
            Transition("SCAN", door, "DRIVE_TO_DOOR", "open door seen"),
            Transition("SCAN", self.turned_and_out_of_spots, "GIVE_UP", "no door found from any spot"),
            Transition("SCAN", lambda w: w.planner_status == Status.STATE_DONE, "EXPLORE", "full turn, no door",
                       self.count_scan),
            Transition("EXPLORE", door, "DRIVE_TO_DOOR", "open door seen"),
            Transition("EXPLORE", lambda w: w.planner_status in (Status.STATE_DONE, Status.STATE_ERROR), "SCAN",
                       "new spot reached"),
            Transition("DRIVE_TO_DOOR", lambda w: w.planner_status == Status.STATE_ERROR, "SCAN",
                       "the opening was no door", self.reject_door),
            Transition("DRIVE_TO_DOOR", lambda w: w.drive_status == Status.STATE_ERROR, "SCAN",
                       "the door is blocked", self.reject_door),
            Transition("DRIVE_TO_DOOR", lambda w: w.planner_status == Status.STATE_DONE, "DRIVE_TO_EXIT",
                       "lined up on the corridor"),
            Transition("DRIVE_TO_EXIT", lambda w: w.planner_status == Status.STATE_DONE, "DONE",
                       "past the end of the corridor"),
            Transition("DRIVE_TO_EXIT", lambda w: w.drive_status == Status.STATE_ERROR, "SCAN",
                       "the corridor is blocked", self.reject_door),
        ]
        for phase in ("SCAN", "EXPLORE", "DRIVE_TO_DOOR", "DRIVE_TO_EXIT"):
            transitions.insert(0, Transition(phase, self.standing_still, "EXPLORE", "standing still too long",
                                             self.reset_watch))
        super().__init__(phases, transitions, "INIT")

    def step(self, world: WorldModel) -> None:
        self._watch_motion(world)
        super().step(world)

    # ---------------------------------------------------------------- conditions
    def door_known(self, world: WorldModel) -> bool:
        return world.local_map is not None and world.local_map.exit is not None

    def turned_and_out_of_spots(self, world: WorldModel) -> bool:
        return world.planner_status == Status.STATE_DONE and self.scans + 1 >= self.config.max_scans

    def standing_still(self, world: WorldModel) -> bool:
        return world.time - self._still_since > self.config.max_standstill

    # ---------------------------------------------------------------- actions
    def count_scan(self, world: WorldModel) -> None:
        self.scans += 1

    def reject_door(self, world: WorldModel) -> None:
        local = world.local_map
        if local is not None and local.exit is not None:
            world.rejected_doors.append(np.array(local.exit.entrance))

    def reset_watch(self, world: WorldModel) -> None:
        self._still_since = world.time

    def _watch_motion(self, world: WorldModel) -> None:
        p = world.pose
        if self._last_xy is None or math.hypot(p.x - self._last_xy[0], p.y - self._last_xy[1]) > 0.05 \
                or abs(p.a - self._last_xy[2]) > 0.1:
            self._last_xy = (p.x, p.y, p.a)
            self._still_since = world.time
