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
    DRIVE_TO_DOOR  PP_MODE_DRIVE_TO_DOOR    lined up on the corridor's axis, the     → DRIVE_TO_EXIT
                                            footprint fitting in at its heading
                                            held up on the way (the first time)     → SCAN
                                            the door was no door, or is blocked     → SCAN (door forgotten)
    DRIVE_TO_EXIT  PP_MODE_DRIVE_TO_EXIT    past the end of the corridor's walls    → DONE
                                            held up in the mouth (the first time)   → DRIVE_TO_DOOR (back out to the
                                                                                      approach spot, line up again)
                                            blocked                                 → SCAN (door forgotten)

A door is blocked once the robot has been held up DOOR_TRIES times on its way there or in
its mouth; an opening the laser shows to be no door is forgotten at once.
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import EscapeConfig
from emc.geometry import FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y, wrap_angle
from emc.planner import escape as geo
from emc.tasks.table import Phase, TableTaskManager, Transition
from emc.world_model import Mode, Status, WorldModel

E, I = Mode.MODE_EXECUTE, Mode.MODE_IDLE
SQUEEZE = Mode.DC_MODE_SQUEEZE  # into and down the corridor: the drive may turn to fit its mouth
AXIS_TOLERANCE = 0.1       # m off the corridor's axis a robot may start down it (the planner's own)
AXIS_TOLERANCE_MIN = 0.02  # m: ... and never asked for less (laser noise, the estimate's own error)
LINE_UP_TIME = 1.0         # s lined up for the planner before driving in, on the axis or not
BACK_OUT_SLACK = 0.1       # m: backed out once within this of the approach spot, along the axis
DOOR_TRIES = 3             # held up this many times on the way to a door or in its mouth: it is blocked
FIT_CLEARANCE = 0.04       # m the footprint must keep on each side at its heading to drive in (the drive's
                           # guard keeps 0.03)


def _across(slant: float) -> float:
    """How wide the footprint is across a corridor whose axis is at `slant` to the robot's x axis."""
    return 2.0 * (FOOTPRINT_HALF_X * abs(math.sin(slant)) + FOOTPRINT_HALF_Y * abs(math.cos(slant)))


class EscapeTaskManager(TableTaskManager):
    def __init__(self, config: EscapeConfig):
        self.config = config
        self.scans = 0
        self._still_since = 0.0
        self._last_xy: tuple[float, float, float] | None = None
        self._lined_up_since: float | None = None  # since when the planner has had the robot lined up
        self._backing_out = False                  # held up in the mouth: back to the approach spot first
        self._held_up: list[np.ndarray] = []   # the entrances of doors the robot was held up at, once a time
        phases = [
            Phase("INIT", Mode.MODE_INIT, I, I),
            Phase("SCAN", E, Mode.PP_MODE_ROTATE, E),
            Phase("EXPLORE", E, Mode.PP_MODE_EXPLORE, E),
            Phase("DRIVE_TO_DOOR", E, Mode.PP_MODE_DRIVE_TO_DOOR, SQUEEZE),
            Phase("DRIVE_TO_EXIT", E, Mode.PP_MODE_DRIVE_TO_EXIT, SQUEEZE),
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
            Transition("DRIVE_TO_DOOR", lambda w: w.drive_status == Status.STATE_ERROR and self.may_retry(w), "SCAN",
                       "the way to the door is blocked: look again", self.count_try),
            Transition("DRIVE_TO_DOOR", lambda w: w.drive_status == Status.STATE_ERROR, "SCAN",
                       "the door is blocked", self.reject_door),
            Transition("DRIVE_TO_DOOR", self.lined_up, "DRIVE_TO_EXIT", "lined up on the corridor"),
            Transition("DRIVE_TO_EXIT", lambda w: w.planner_status == Status.STATE_DONE, "DONE",
                       "past the end of the corridor"),
            Transition("DRIVE_TO_EXIT", lambda w: w.drive_status == Status.STATE_ERROR and self.may_retry(w),
                       "DRIVE_TO_DOOR", "stuck in the corridor's mouth: back out and line up again", self.back_out),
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

    def lined_up(self, world: WorldModel) -> bool:
        """The planner has the robot lined up on the axis, and it is on the axis (`on_the_axis`),
        or it has been lined up for the planner LINE_UP_TIME already: a wall beside the axis (a
        corridor flush with a room corner) may push the robot off it further than a narrow
        corridor leaves, and standing there would only get the door rejected as blocked."""
        if self._backing_out and not self._backed_out(world):
            return False
        self._backing_out = False
        if world.planner_status != Status.STATE_DONE:
            self._lined_up_since = None
            return False
        if self._lined_up_since is None:
            self._lined_up_since = world.time
        return self.on_the_axis(world) or world.time - self._lined_up_since >= LINE_UP_TIME

    def _backed_out(self, world: WorldModel) -> bool:
        """Back at the spot the robot lines up from, after being held up in the mouth: a retry
        from where it got stuck would only get stuck again."""
        exit_ = world.local_map.exit if world.local_map is not None else None
        if exit_ is None:
            return True
        along, _ = geo.along_axis(exit_, np.array((world.pose.x, world.pose.y)))
        return along <= -(self.config.approach_distance - BACK_OUT_SLACK)

    def on_the_axis(self, world: WorldModel) -> bool:
        """Lined up well enough to drive into the corridor: off its centre line by at most
        half the room the footprint leaves on each side at the heading it goes through at
        (AXIS_TOLERANCE at most: the planner's own), and at the heading it has now the
        footprint fits in with FIT_CLEARANCE on each side. A 0.5 m corridor leaves PICO a
        few centimetres: what is off the line or turned at the mouth is a jamb in the way."""
        exit_ = world.local_map.exit if world.local_map is not None else None
        if exit_ is None:
            return True
        phi = geo.travel_angle(exit_.width, self.config.corridor_margin)
        tolerance = min(AXIS_TOLERANCE, max(AXIS_TOLERANCE_MIN, (exit_.width - _across(phi)) / 4.0))
        _, lateral = geo.along_axis(exit_, np.array((world.pose.x, world.pose.y)))
        slant = float(wrap_angle(math.atan2(exit_.axis[1], exit_.axis[0]) - world.pose.a))
        room = exit_.width / 2.0 - _across(slant) / 2.0 - abs(lateral)
        return abs(lateral) <= tolerance and room >= FIT_CLEARANCE

    def may_retry(self, world: WorldModel) -> bool:
        """This hold-up on the way to the door (or in its mouth) is not yet the DOOR_TRIES-th:
        a door the laser has seen through is not given up at the first squeeze (a 0.5 m
        corridor leaves PICO a few centimetres, and a slanted footprint or a mixed pixel at a
        jamb jams it), only when it keeps holding the robot up."""
        exit_ = world.local_map.exit if world.local_map is not None else None
        return exit_ is not None and self._tries(exit_.entrance) + 1 < DOOR_TRIES

    def _tries(self, entrance: np.ndarray) -> int:
        return sum(1 for p in self._held_up if np.hypot(*(p - entrance)) <= self.config.reject_radius)

    def standing_still(self, world: WorldModel) -> bool:
        return world.time - self._still_since > self.config.max_standstill

    # ---------------------------------------------------------------- actions
    def count_scan(self, world: WorldModel) -> None:
        self.scans += 1

    def count_try(self, world: WorldModel) -> None:
        self._held_up.append(np.array(world.local_map.exit.entrance))

    def back_out(self, world: WorldModel) -> None:
        self.count_try(world)
        self._backing_out = True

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
