"""The path planner's hospital modes for when the way is blocked (PP_MODE_BREAKLINKS,
PP_MODE_RESETLINKS, and PP_MODE_EXPLORE on the map: giving way), and the robot's trail they
go back along. A part of `PathPlanner` (path_planner.py), kept apart because it is a seam of
its own: it works on the planner's graph, route and trail (`graph`, `_route`, `_index`,
`_from_node`, `config`; and its own `_leg_broken`, `_leg_blocked`, `_detour`, `_retreating`,
`_detour_heading`, `_trail`, set up by `_init_blocked`) and on `_break_shut_doors` and
`_route_to_cabinet`, which PathPlanner sets up. Where
to go when giving way is computed by the pure functions of give_way.py."""
from __future__ import annotations

import math

import numpy as np

from emc.geometry import Pose, wrap_angle
from emc.planner.give_way import detour_points
from emc.planner.route import DIAGONAL
from emc.world_model import Status, WorldModel


class BlockedModes:
    def _init_blocked(self) -> None:
        self._detour: list[np.ndarray] = []      # waypoints round something that moves
        self._retreating = False                 # the detour goes back the way the robot came
        self._detour_heading: float | None = None  # the heading held along the detour (sideways through a gap)
        self._trail: list[np.ndarray] = []       # where the robot drove on the map, newest last
        self._leg_broken: set[tuple[int, int]] = set()  # links broken on the way to this cabinet
        self._leg_blocked: list[np.ndarray] = []         # where the robot was blocked on the way there

    def _break_links(self, world: WorldModel, pose: Pose) -> None:
        """The robot could not get past: break the link it was on, and any link through the
        obstacle just ahead of it (the link to the next node when it came from the start spot).
        STATE_ERROR when nothing new could be broken, or only links broken before on the way
        to this cabinet (the links were reset since, and the robot came back to the same
        blockage): the way is blocked by something that moves (a person waiting for the
        robot), and the robot should give way instead."""
        before = set(self.graph.broken)
        if self._route:
            target = self._route[self._index]
            if self._from_node is not None and (min(self._from_node, target), max(self._from_node, target)) \
                    not in self.graph.broken:
                self.graph.break_link(self._from_node, target)
            here = np.array((pose.x, pose.y))
            ahead = self.graph.roadmap.nodes[target] - here
            reach = min(float(np.hypot(*ahead)), self.config.hospital.block_reach)
            if reach > 1e-6:
                self.graph.break_links_crossing(here, here + ahead / np.hypot(*ahead) * reach)
        newly = self.graph.broken - before
        # nothing new, or all of it broken before on this leg, or blocked again where it was
        # blocked before on this leg (the links differ as the robot heads for other nodes)
        here = np.array((pose.x, pose.y))
        again = newly <= self._leg_broken or any(
            np.hypot(*(here - spot)) < self.config.hospital.same_block_distance for spot in self._leg_blocked)
        self._leg_broken |= newly
        self._leg_blocked.append(here)
        world.broken_links = set(self.graph.broken)
        world.planner_status = Status.STATE_ERROR if again else Status.STATE_DONE

    def _reset_links(self, world: WorldModel, pose: Pose) -> None:
        """Open every broken link again, but the doorways seen shut; when even that leaves
        no path to the cabinet, forget those too (a person standing in a doorway looks like a
        shut door). A shut door is not forgotten just because a person blocked the way
        elsewhere: the robot would go and look at it again."""
        self.graph.reset_links()
        self._break_shut_doors(world)
        if world.shut_doors and self._route_to_cabinet(world, pose) is None:
            # forget the doors asked too: one that stayed shut may open when asked again from
            # better in front of it
            world.shut_doors = set()
            world.doors_requested.clear()
            world.doors_refused.clear()
            self.graph.reset_links()
        world.broken_links = set(self.graph.broken)
        world.planner_status = Status.STATE_DONE

    def _give_way(self, world: WorldModel, pose: Pose, entered: bool) -> None:
        """Something that moves stands in the way (a person waits for the robot as the robot
        waits for them): pass it on the side with room — first across, clear of what is
        ahead, then along, past it — or, when it cannot be passed, go back along the trail,
        or, with no trail to go back on, step aside."""
        if entered or not self._detour:
            self._detour, self._retreating, self._detour_heading = detour_points(
                pose, world.next_node, world.surroundings, self._trail, self.config)
        here = np.array((pose.x, pose.y))
        # sideways through a gap: the robot turns on the spot first (its corners swing out by
        # 2 cm beyond its width, too much in the gap), so the first point waits for the turn
        turning = self._detour_heading is not None and \
            abs(float(wrap_angle(self._detour_heading - pose.a))) > self.config.drive.arrive_heading
        while len(self._detour) > 1 and not turning \
                and np.hypot(*(self._detour[0] - here)) < self.config.hospital.pass_radius / 2:
            self._detour.pop(0)
        goal = self._detour[0]
        travel = float(wrap_angle(math.atan2(*(goal - here)[::-1]) - DIAGONAL)) \
            if np.hypot(*(goal - here)) > 0.2 else pose.a
        # passing, the robot keeps facing the way it was going (what it passes stays in view);
        # going back, it faces where it goes
        heading = travel if self._retreating or len(self._detour) == 1 else pose.a
        if self._detour_heading is not None:   # sideways through a gap: held until past it
            heading = self._detour_heading
        world.next_node = Pose(float(goal[0]), float(goal[1]), heading)
        world.destination = Pose(float(self._detour[-1][0]), float(self._detour[-1][1]), world.next_node.a)
        world.path = [Pose(float(p[0]), float(p[1]), world.next_node.a) for p in self._detour]
        # the last waypoint is reached once the drive says it has arrived (its own tolerance:
        # a planner asking for less than the drive settles to would wait for ever)
        reached = len(self._detour) == 1 and (np.hypot(*(goal - here)) < 0.1
                                               or (world.drive_status == Status.STATE_DONE and not entered))
        if reached or (world.drive_status == Status.STATE_ERROR and not entered):
            self._detour = []
            world.planner_status = Status.STATE_DONE
        else:
            world.planner_status = Status.STATE_BUSY

    def _extend_trail(self, pose: Pose) -> None:
        """Drop a breadcrumb every trail_spacing metres driven on the map."""
        here = np.array((pose.x, pose.y))
        h = self.config.hospital
        if not self._trail or np.hypot(*(here - self._trail[-1])) >= h.trail_spacing:
            self._trail.append(here)
            if len(self._trail) > h.trail_length:
                self._trail.pop(0)

