"""The hospital's task manager: the seed's five phases as a transition table.

    phase       perceptor     planner              leaves when ...
    INIT        init          idle                 the zero pose is set                  → FIT
    FIT         fit           PP_MODE_ROTATE       a good, unique fit                    → PLAN
                                                   a full turn without one, or a turn
                                                   something beside it blocks            → FIT_MOVE (or ERROR)
                                                   (the last turn takes a clearly better best)
    FIT_MOVE    fit           PP_MODE_EXPLORE      another spot of the start area        → FIT
    PLAN        execute       PP_MODE_PLAN         a path to the cabinet                 → FOLLOW
                                                   no path                               → RESET (or ERROR)
    FOLLOW      execute       PP_MODE_FOLLOW       at the cabinet, facing it             → CABINET
                                                   in front of a shut doorway of the
                                                   route, not asked yet                  → REQUEST_DOOR
                                                   blocked (a shut door, a box, a person)→ BREAK
                                                   a person walking this way, to be met
                                                   where there is no room to pass them   → YIELD
    YIELD       execute       PP_MODE_YIELD        (aside, or where there is room) no one
                                                   to wait for                           → FOLLOW
                                                   yield_max_wait without that           → PLAN
    REQUEST_DOOR execute      idle (stand still)   ask once; it opened                   → PLAN
                                                   still shut after door_wait            → PLAN (round it)
    BREAK       execute       PP_MODE_BREAKLINKS   the link is broken                    → PLAN
                                                   nothing new to break, or only what was
                                                   broken before on this leg (a person
                                                   waits)                                → GIVE_WAY
    GIVE_WAY    execute       PP_MODE_EXPLORE      passed, gone back, or stepped aside   → PLAN
    RESET       execute       PP_MODE_RESETLINKS   every link open again                 → PLAN
    CABINET     execute       idle                 spoken, snapshot taken                → PLAN, or DONE
    RELOCATE    fit           PP_MODE_ROTATE       (from any phase above once the perceptor says
                                                   tracking is lost) fitted again round the
                                                   last estimate                         → PLAN
                                                   a full turn without a fit             → ERROR
                                                   a turn something beside it blocks     → RELOCATE_MOVE
    RELOCATE_MOVE fit         PP_MODE_EXPLORE      fitted again                          → PLAN
                                                   another spot (nearby, by the local
                                                   map), or none to be reached           → RELOCATE
    ERROR       idle          idle                 the last resort: stop, tell the operator

The Relocate phase of the seed is PLAN, FOLLOW, BREAK and RESET together.
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import HospitalConfig
from emc.tasks.table import Phase, TableTaskManager, Transition
from emc.world_model import Mode, Status, WorldModel

E, I = Mode.MODE_EXECUTE, Mode.MODE_IDLE


class HospitalTaskManager(TableTaskManager):
    def __init__(self, config: HospitalConfig):
        self.config = config
        self.fit_turns = 0
        self.replans = 0
        self.relocate_moves = 0      # moves to turn elsewhere while relocating (a blocked turn)
        phases = [
            Phase("INIT", Mode.MODE_INIT, I, I),
            Phase("FIT", Mode.PC_MODE_FIT, Mode.PP_MODE_ROTATE, E),
            Phase("FIT_MOVE", Mode.PC_MODE_FIT, Mode.PP_MODE_EXPLORE, E),
            Phase("PLAN", E, Mode.PP_MODE_PLAN, I),
            Phase("FOLLOW", E, Mode.PP_MODE_FOLLOW, E),
            Phase("BREAK", E, Mode.PP_MODE_BREAKLINKS, I),
            Phase("RESET", E, Mode.PP_MODE_RESETLINKS, I),
            Phase("GIVE_WAY", E, Mode.PP_MODE_EXPLORE, E),
            Phase("YIELD", E, Mode.PP_MODE_YIELD, E),
            Phase("REQUEST_DOOR", E, I, I),
            Phase("CABINET", E, I, I),
            Phase("RELOCATE", Mode.PC_MODE_FIT, Mode.PP_MODE_ROTATE, E),
            Phase("RELOCATE_MOVE", Mode.PC_MODE_FIT, Mode.PP_MODE_EXPLORE, E),
            Phase("DONE", I, I, I, final="finished"),
            Phase("ERROR", I, I, I, final="gave_up"),
        ]
        perceptor_done = lambda w: w.perceptor_status == Status.STATE_DONE  # noqa: E731
        planner_done = lambda w: w.planner_status == Status.STATE_DONE  # noqa: E731
        planner_error = lambda w: w.planner_status == Status.STATE_ERROR  # noqa: E731
        lost = lambda w: w.tracking_lost  # noqa: E731
        # a turn is over when it is done, or when something beside the robot keeps it from turning
        turn_over = lambda w: planner_done(w) or planner_error(w)  # noqa: E731
        transitions = [
            *(Transition(phase, lost, "RELOCATE", "tracking lost: stop and fit again")
              for phase in ("PLAN", "FOLLOW", "REQUEST_DOOR", "BREAK", "GIVE_WAY", "RESET", "YIELD")),
            Transition("RELOCATE", perceptor_done, "PLAN", "fitted on the map again"),
            Transition("RELOCATE", planner_done, "ERROR", "tracking lost, and no unique fit round the last estimate"),
            Transition("RELOCATE", lambda w: planner_error(w) and self.relocate_moves >= config.max_fit_turns, "ERROR",
                       "tracking lost, and something beside the robot keeps it from turning"),
            Transition("RELOCATE", planner_error, "RELOCATE_MOVE",
                       "something beside the robot keeps it from turning: move a little and turn again",
                       self.count_relocate_move),
            Transition("RELOCATE_MOVE", perceptor_done, "PLAN", "fitted on the map again"),
            Transition("RELOCATE_MOVE", lambda w: w.planner_status in (Status.STATE_DONE, Status.STATE_ERROR),
                       "RELOCATE", "moved"),
            Transition("INIT", perceptor_done, "FIT", "zero pose set", self.first_cabinet),
            Transition("FIT", perceptor_done, "PLAN", "fitted on the map"),
            Transition("FIT", lambda w: turn_over(w) and self.fit_turns + 1 >= config.max_fit_turns, "ERROR",
                       "no unique fit from any spot of the start area"),
            Transition("FIT", turn_over, "FIT_MOVE", "a full turn (or as far as it could turn) without a unique fit",
                       self.count_fit_turn),
            Transition("FIT_MOVE", perceptor_done, "PLAN", "fitted on the map"),
            Transition("FIT_MOVE", lambda w: w.planner_status in (Status.STATE_DONE, Status.STATE_ERROR), "FIT",
                       "at another spot"),
            Transition("PLAN", lambda w: planner_error(w) and self.replans >= config.max_replans, "ERROR",
                       "no path to the cabinet, even with every link open"),
            Transition("PLAN", planner_error, "RESET", "no path left: open the broken links", self.count_replan),
            Transition("PLAN", planner_done, "FOLLOW", "path planned", self.plan_found),
            Transition("FOLLOW", planner_done, "CABINET", "at the cabinet", self.cabinet_action),
            Transition("FOLLOW", lambda w: w.door_ahead is not None, "REQUEST_DOOR",
                       "in front of a shut doorway: ask it to open", self.request_door),
            Transition("REQUEST_DOOR", lambda w: w.door_ahead not in w.shut_doors, "PLAN", "the door opened",
                       self.door_answered),
            Transition("REQUEST_DOOR", lambda w: w.time - w.doors_requested[w.door_ahead] >= config.door_wait,
                       "PLAN", "the door stayed shut: go round it", self.door_refused),
            Transition("FOLLOW", lambda w: planner_error(w) or w.drive_status == Status.STATE_ERROR, "BREAK",
                       "blocked"),
            Transition("FOLLOW", lambda w: w.yield_to is not None, "YIELD",
                       "a person walks this way where there is no room to pass them: wait where there is"),
            Transition("YIELD", planner_done, "FOLLOW", "no one to wait for: on along the route"),
            Transition("YIELD", planner_error, "PLAN", "waited long enough: plan again from here"),
            Transition("BREAK", planner_done, "PLAN", "link broken"),
            Transition("BREAK", planner_error, "GIVE_WAY", "blocked by something that moves: give way"),
            Transition("GIVE_WAY", lambda w: w.planner_status in (Status.STATE_DONE, Status.STATE_ERROR), "PLAN",
                       "stepped aside"),
            Transition("RESET", planner_done, "PLAN", "links reset"),
            Transition("CABINET", lambda w: not w.cabinets_to_visit, "DONE", "every cabinet visited"),
            Transition("CABINET", lambda w: True, "PLAN", "next cabinet", self.next_cabinet),
        ]
        super().__init__(phases, transitions, "INIT")

    def enter(self, world: WorldModel, name: str, why: str) -> None:
        super().enter(world, name, why)
        if name == "ERROR":
            world.message = f"{why}; {self.describe(world)}"

    # ---------------------------------------------------------------- actions
    def first_cabinet(self, world: WorldModel) -> None:
        world.current_cabinet = world.cabinets_to_visit[0] if world.cabinets_to_visit else None

    def next_cabinet(self, world: WorldModel) -> None:
        self.replans = 0
        world.current_cabinet = world.cabinets_to_visit[0]

    def count_fit_turn(self, world: WorldModel) -> None:
        self.fit_turns += 1
        # on the last turn the perceptor takes the better of two nearly alike poses rather than none
        world.fit_last_turn = self.fit_turns + 1 >= self.config.max_fit_turns

    def count_relocate_move(self, world: WorldModel) -> None:
        self.relocate_moves += 1

    def count_replan(self, world: WorldModel) -> None:
        self.replans += 1

    def plan_found(self, world: WorldModel) -> None:
        self.replans = 0  # only "no path" again and again, right after resets, is hopeless

    def request_door(self, world: WorldModel) -> None:
        world.door_request = True
        world.doors_requested[world.door_ahead] = world.time

    def door_answered(self, world: WorldModel) -> None:
        world.door_ahead = None

    def door_refused(self, world: WorldModel) -> None:
        world.doors_refused.add(world.door_ahead)
        world.door_ahead = None

    def cabinet_action(self, world: WorldModel) -> None:
        """Stand in the square facing the cabinet (the planner saw to that), say so, keep a proof."""
        cabinet = world.current_cabinet
        world.speech.append(f"I arrived at cabinet {cabinet}")
        scan = world.laser
        world.snapshots.append({
            "cabinet": cabinet, "time": round(world.time, 3),
            "pose": None if world.map_pose is None else [world.map_pose.x, world.map_pose.y, world.map_pose.a],
            "laser": None if scan is None else {
                "angle_min": scan.angle_min, "angle_increment": scan.angle_increment,
                "range_min": scan.range_min, "range_max": scan.range_max, "timestamp": scan.timestamp,
                "ranges": [None if not math.isfinite(r) else round(float(r), 4) for r in np.asarray(scan.ranges)]},
        })
        if world.cabinets_to_visit and world.cabinets_to_visit[0] == cabinet:
            world.cabinets_to_visit.pop(0)

    @staticmethod
    def describe(world: WorldModel) -> str:
        pose = world.map_pose
        where = "not localised" if pose is None else f"at ({pose.x:.2f}, {pose.y:.2f}, {pose.a:+.2f})"
        return (f"{where}, cabinet {world.current_cabinet}, still to visit {world.cabinets_to_visit}, "
                f"broken links {sorted(world.broken_links)}, shut doors {sorted(world.shut_doors)} "
                f"(seen shut at some time: {sorted(world.doors_seen_shut)})")
