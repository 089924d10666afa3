"""The world model: the one dataclass every block reads and writes (the seed's Table 3).

Blocks never talk to each other; they meet here. The task manager writes the block
modes, each block writes its status and outputs, and the loop moves sensor data in
and the command, speech and door requests out.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from emc.geometry import Pose
from emc.io import LaserData, OdometryData

if TYPE_CHECKING:
    from emc.global_map import GlobalMap


class Mode(Enum):
    """Block modes, with the names of the original design."""
    MODE_EXECUTE = "execute"
    MODE_INIT = "init"
    MODE_IDLE = "idle"
    MODE_DISABLE = "disable"
    PP_MODE_ROTATE = "rotate"
    PP_MODE_PLAN = "plan"
    PP_MODE_NEXTNODE = "next node"
    PP_MODE_FOLLOW = "follow"
    PP_MODE_BREAKLINKS = "break links"
    PP_MODE_RESETLINKS = "reset links"
    PC_MODE_FIT = "fit"
    # the escape room's modes of the path planner (the seed's "Drive_to_door", "Drive_to_exit")
    PP_MODE_DRIVE_TO_DOOR = "drive to door"
    PP_MODE_DRIVE_TO_EXIT = "drive to exit"
    PP_MODE_EXPLORE = "explore"             # our fallback: move to another spot of the room
    PP_MODE_YIELD = "yield"                 # ours: wait where there is room for a person to come through
    # the drive's mode for a narrow mouth: as MODE_EXECUTE, and a turn that only takes the
    # footprint further from what is already within the guard margin stays allowed
    DC_MODE_SQUEEZE = "squeeze"


class Status(Enum):
    """Block statuses, with the names of the original design."""
    STATE_BUSY = "busy"
    STATE_DONE = "done"
    STATE_ERROR = "error"


@dataclass(frozen=True)
class Twist:
    """A base reference in the robot frame: m/s, m/s, rad/s."""
    vx: float = 0.0
    vy: float = 0.0
    va: float = 0.0


ZERO_TWIST = Twist()


@dataclass
class WorldModel:
    # --- sensors (written by the loop) ---------------------------------------------
    time: float = 0.0                        # the IO clock at the start of this tick
    tick: int = 0
    laser: LaserData | None = None           # the latest scan
    laser_is_new: bool = False               # it arrived this tick
    odometry: OdometryData | None = None     # the latest odometry reading
    odometry_is_new: bool = False

    # --- perceptor ---------------------------------------------------------------------
    current_scan: list[Any] = field(default_factory=list)  # walls fitted to this scan (robot frame)
    local_map: Any = None                     # walls and corners merged over time (zero frame)
    global_map: GlobalMap | None = None       # the map handed to the robot (map frame)
    proximity: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))  # laser points near the robot (robot frame)
    surroundings: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))  # the same, farther out (for the planner)
    people: list[Any] = field(default_factory=list)  # what the map does not explain, tracked (perceptor/people.py Track, map frame)
    zero_pose: Pose | None = None             # the first odometry reading: origin of the zero frame
    pose: Pose = field(default_factory=Pose)  # current pose in the zero frame (odometry)
    map_pose: Pose | None = None              # current pose on the global map; None until the first fit
    map_from_zero: Pose | None = None         # the zero frame on the global map (the fit, kept aligned)
    fit_score: float | None = None
    fit_time: float | None = None             # when the first fit on the global map succeeded
    scan_age: float = 0.0                     # s from the last scan's moment to world.pose's (latency, dropouts)
    scan_stale: bool = False                  # scan_age beyond perceptor.max_scan_age: the points are not steered by
    tracking_lost: bool = False               # alignment failed while the robot moved on: fit again
    relocate_area: np.ndarray | None = None   # where to fit again (map frame polygon round the last estimate)
    relocations: int = 0                      # times tracking was lost and the robot fitted again
    odometry_jumps: int = 0                   # odometry readings not believed (absorbed into the zero frame)
    fit_searches: int = 0                     # exhaustive pose searches run: first fits, and tracking lost
    fit_last_turn: bool = False               # the task manager's last turn for a first fit: the better of two
                                              # nearly alike poses is taken rather than none (perceptor)
    rejected_doors: list[np.ndarray] = field(default_factory=list)  # openings found to be no door (zero frame)

    shut_doors: set[int] = field(default_factory=set)  # doorways of the global map the laser saw shut
    doors_seen_shut: set[int] = field(default_factory=set)  # every doorway seen shut in this run (never forgotten)
    doors_requested: dict[int, float] = field(default_factory=dict)  # door -> when the robot asked it to open
    doors_refused: set[int] = field(default_factory=set)  # asked, and still shut after the wait: a shut door

    # --- path planner ------------------------------------------------------------------
    roadmap: Any = None                       # nodes and links (emc.planner.roadmap.Roadmap)
    broken_links: set[tuple[int, int]] = field(default_factory=set)
    path: list[Pose] = field(default_factory=list)  # the optimal path ("next set of positions")
    next_node: Pose | None = None             # the drive controller's current target
    destination: Pose | None = None           # where the path ends (the next cabinet's node)
    yield_to: int | None = None               # a person walking this way, met too narrow to pass them: wait (planner/oncoming.py)
    door_ahead: int | None = None             # a shut doorway of the route, the robot in front of it: ask

    # --- task manager ------------------------------------------------------------------
    cabinets_to_visit: list[int] = field(default_factory=list)
    current_cabinet: int | None = None
    phase: str = "init"
    finished: bool = False                    # the task is done (won, as far as the robot knows)
    gave_up: bool = False                     # the task manager is out of options
    message: str = ""                         # why it finished or gave up, for the operator
    snapshots: list[dict] = field(default_factory=list)  # cabinet proofs queued for the entry point to save

    # --- block modes (task manager) and statuses (blocks) -----------------------------
    perceptor_mode: Mode = Mode.MODE_INIT
    planner_mode: Mode = Mode.MODE_IDLE
    drive_mode: Mode = Mode.MODE_IDLE
    perceptor_status: Status = Status.STATE_BUSY
    planner_status: Status = Status.STATE_BUSY
    drive_status: Status = Status.STATE_BUSY

    # --- outputs (read by the loop) ------------------------------------------------------
    command: Twist = ZERO_TWIST
    speech: list[str] = field(default_factory=list)  # queued; the loop speaks and empties it
    door_request: bool = False                # queued; the loop sends one open-door request and clears it

    @property
    def done(self) -> bool:
        """The loop stops once the task manager has finished or given up."""
        return self.finished or self.gave_up
