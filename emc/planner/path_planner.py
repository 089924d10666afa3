"""The path planner block: turns the task manager's mode into the drive controller's next
node (and the destination it leads to).

Targets are poses in the frame the robot knows itself in: the global map once fitted,
else the zero frame (odometry).

Both challenges:
- PP_MODE_ROTATE: turn on the spot; STATE_DONE once `scan_turn` radians are turned, STATE_ERROR
  when the drive cannot turn (something beside the robot).
- PP_MODE_EXPLORE: drive to another spot (of the room, or of the start area); STATE_DONE there.
Escape room (the seed's "Drive_to_door" and "Drive_to_exit"):
- PP_MODE_DRIVE_TO_DOOR: line up on the axis of the best open door, without stopping;
  STATE_DONE when lined up, STATE_ERROR when the door turned out to be no door.
- PP_MODE_DRIVE_TO_EXIT: along the corridor's axis until past the end of its walls.
Hospital (the seed's roadmap):
- PP_MODE_PLAN: Dijkstra over the nodes and open links to the current cabinet's node;
  STATE_DONE with a path, STATE_ERROR when there is none.
- PP_MODE_FOLLOW: drive the path node by node without stopping at them (the next node is
  set on passing each one, the seed's PP_MODE_NEXTNODE), replanning at once when a shut
  doorway cuts it; STATE_DONE at the cabinet facing it, STATE_ERROR when blocked.
- PP_MODE_NEXTNODE: skip to the next node of the path.
- PP_MODE_BREAKLINKS: break the link the robot could not pass (and every link crossing the
  obstacle ahead); PP_MODE_RESETLINKS: open every broken link again.
- PP_MODE_EXPLORE on the map: give way to something that moves (the way round it, or back
  along the trail: give_way.py).
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import Config
from emc.geometry import Pose, wrap_angle
from emc.planner import escape as geo
from emc.planner.door_toll import door_toll
from emc.planner.escape_legs import EscapeLegs
from emc.planner.blocked_modes import BlockedModes
from emc.planner.yield_mode import YieldMode
from emc.planner.graph import Graph
from emc.planner.roadmap import build_roadmap, cabinet_visit_pose, in_visit_square
from emc.planner.route import (DIAGONAL, cruise_heading, diagonal_headings, door_in_front, points_along,
                               straight_reach, way_crosses)
from emc.world_model import Mode, Status, WorldModel

ROTATE_LEAD = 1.0  # rad: the rotate target stays this far ahead, so the turn goes at full rate


START_REACH_LINKS = 2.0  # the robot links to roadmap nodes within this many max_link_lengths first


class PathPlanner(BlockedModes, YieldMode):
    def __init__(self, config: Config):
        self.config = config
        self.escape = config.escape
        self._mode: Mode | None = None
        self.graph: Graph | None = None
        self._route: list[int] = []              # node indices of the path being followed
        self._index = 0                          # the next node's position in _route
        self._from_node: int | None = None       # the node last passed (None: from the start spot)
        self._init_blocked()
        self._init_yield()
        self._follows = 0                                # PP_MODE_FOLLOW steps so far (shortcuts every few)
        self._turned = 0.0
        self._last_heading: float | None = None
        self._explore: Pose | None = None
        self._scans = 0
        self.escape_legs = EscapeLegs(config.escape)
        self._visit_poses: dict[int, tuple[np.ndarray, float]] = {}   # cabinet -> its visit pose (fixed by the map)
        self._inner_squares: dict[int, np.ndarray] = {}   # cabinet -> its visit square less visit_margin (ditto)
        self._face_midpoint: int | None = None   # the cabinet an arrival beside its visit pose turns to face
        self._pending_doors: frozenset[int] = frozenset()   # doorways seen shut that may still be asked
        self._cut: tuple[list[int], int, np.ndarray] | None = None   # (route, index, point): _cut_point
        self._tolled_doors: frozenset[int] = frozenset()    # ... every one that was when a route was planned

    def step(self, world: WorldModel) -> None:
        mode = world.planner_mode
        entered = mode != self._mode
        self._mode = mode
        pose = world.map_pose if world.map_pose is not None else world.pose
        if world.global_map is not None and self.graph is None:
            self._build_graph(world)
        if self.graph is not None:
            self._break_shut_doors(world)
            if world.map_pose is not None:  # the trail is in the map frame: only once fitted
                self._extend_trail(pose)
        if mode in self._hospital_modes:
            self._hospital_modes[mode](self, world, pose)
        elif mode == Mode.PP_MODE_ROTATE:
            self._rotate(world, pose, entered)
        elif mode == Mode.PP_MODE_EXPLORE:
            self._explore_step(world, pose, entered)
        elif mode == Mode.PP_MODE_YIELD:
            self._yield(world, pose, entered)
        elif mode == Mode.PP_MODE_DRIVE_TO_DOOR:
            self.escape_legs.drive_to_door(world, pose)
        elif mode == Mode.PP_MODE_DRIVE_TO_EXIT:
            self.escape_legs.drive_to_exit(world, pose)
        else:  # MODE_IDLE, MODE_DISABLE
            world.next_node = None
            world.destination = None
            world.path = []
            world.planner_status = Status.STATE_DONE

    # ------------------------------------------------------------------ hospital modes
    def _build_graph(self, world: WorldModel) -> None:
        roadmap = build_roadmap(world.global_map, self.config.roadmap)
        self.graph = Graph(roadmap, world.global_map.wall_segments(), self.config.roadmap.clearance,
                           START_REACH_LINKS * self.config.roadmap.max_link_length)
        world.roadmap = roadmap
        self._visit_poses = {}
        self._inner_squares = {}

    def _break_shut_doors(self, world: WorldModel) -> None:
        """Break the links through every doorway seen shut, except a doorway of the map not yet
        asked to open: the route may still lead there (at a toll), and the robot asks in front
        of it (or is asking now). A doorway seen open again is open again."""
        askable = {d for d in world.shut_doors if self._may_ask(world, d)}
        for door in world.shut_doors - askable - {world.door_ahead}:   # the one being asked is neither
            self.graph.shut_doorway(door)
        for door in self.graph.shut - world.shut_doors:
            self.graph.open_doorway(door)
        # a doorway still to be asked is a bet (door_toll.py): its toll is set when a route is
        # planned, and a route planned before it was seen shut is planned again
        self._pending_doors = frozenset(askable - {world.door_ahead})
        for door in set(self.graph.toll) - self._pending_doors:
            self.graph.set_toll(door, None)
        world.broken_links = set(self.graph.broken)

    @staticmethod
    def _may_ask(world: WorldModel, door: int) -> bool:
        """A doorway of the map's `doors` (those the world may open on request) not yet asked."""
        return door < len(world.global_map.doors) and door not in world.doors_requested

    def _shut_door_ahead(self, world: WorldModel, pose: Pose) -> int | None:
        """A doorway seen shut, not asked yet, that the route crosses next, with the robot in
        front of it (route.door_in_front)."""
        pending = [d for d in sorted(world.shut_doors) if self._may_ask(world, d)]
        if not pending:            # door_in_front's own answer then, without gathering the way
            return None
        ahead = self.graph.roadmap.nodes[self._route[self._index:self._index + 2]]
        h = self.config.hospital
        return door_in_front(np.array((pose.x, pose.y)), ahead, world.global_map.door_segments(), pending,
                             h.door_request_distance, h.door_request_margin)

    def _plan(self, world: WorldModel, pose: Pose) -> None:
        route = self._route_to_cabinet(world, pose)
        if route is None:
            world.path, world.next_node, world.destination = [], None, None
            world.planner_status = Status.STATE_ERROR
            return
        self._route, self._index, self._from_node = route, 0, None
        self._face_midpoint = None   # a new approach: arrived beside the visit pose, it turns again
        self._publish(world, pose)
        world.planner_status = Status.STATE_DONE

    def _route_to_cabinet(self, world: WorldModel, pose: Pose) -> list[int] | None:
        if world.current_cabinet is None:
            return None
        goal = self.graph.roadmap.cabinet_nodes[world.current_cabinet]
        h = self.config.hospital
        for door in sorted(self._pending_doors):
            self.graph.set_toll(door, door_toll(self.graph, door, goal, h.door_open_chance, h.door_request_cost))
        self._tolled_doors = self._tolled_doors | self._pending_doors
        return self.graph.plan(np.array((pose.x, pose.y)), goal)

    def _uses_broken_link(self) -> bool:
        route = ([self._from_node] if self._from_node is not None else []) + self._route[self._index:]
        return any((min(a, b), max(a, b)) in self.graph.broken for a, b in zip(route, route[1:]))

    def _newly_shut_ahead(self, world: WorldModel, pose: Pose) -> bool:
        """A doorway seen shut (not yet asked) since the route was planned, and the way ahead
        crosses it: its toll is not in the plan. Only new ones count: a doorway that the
        laser sees shut one scan and open the next (at a slant, past a person) must not swing
        the route to and fro."""
        new = self._pending_doors - self._tolled_doors
        if not new:
            return False
        way = np.vstack([[pose.x, pose.y], self.graph.roadmap.nodes[self._route[self._index:]]])
        return way_crosses(way, world.global_map.door_segments()[sorted(new)])

    def _follow(self, world: WorldModel, pose: Pose) -> None:
        if not self._route:
            world.planner_status = Status.STATE_ERROR
            return
        if self._uses_broken_link() or self._newly_shut_ahead(world, pose):
            # a shut doorway was seen on the way (gone round, or to be asked): replan from here
            route = self._route_to_cabinet(world, pose)
            if route is None:
                world.planner_status = Status.STATE_ERROR
                return
            self._route, self._index, self._from_node = route, 0, None
        here = np.array((pose.x, pose.y))
        last = len(self._route) - 1
        if self._cut_point() is not None and np.hypot(*(self._cut_point() - here)) < self.config.hospital.pass_radius:
            self._cut = None
        while self._index < last and np.hypot(*(self.graph.roadmap.nodes[self._route[self._index]] - here)) \
                < self.config.hospital.pass_radius:
            self._from_node = self._route[self._index]
            self._index += 1
        self._follows += 1
        if self._follows % self.config.hospital.shortcut_every == 0:   # the way ahead changes slowly
            self._shortcut(here)
        self._publish(world, pose)
        world.door_ahead = self._shut_door_ahead(world, pose)
        self._check_oncoming(world, pose)
        if world.drive_status == Status.STATE_ERROR and world.door_ahead is None:
            world.planner_status = Status.STATE_ERROR
        elif self._index == last and (self._arrived(world.next_node, pose) or self._at_cabinet(world, pose)):
            world.planner_status = Status.STATE_DONE
            self._leg_broken = set()
            self._leg_blocked = []
        else:
            world.planner_status = Status.STATE_BUSY

    def _shortcut(self, here: np.ndarray) -> None:
        """Head for the farthest point of the route ahead, over its next `shortcut_nodes` legs,
        that the robot can drive to straight (route.straight_reach): a node, or a point partway
        along a leg (every `cut_step`). A route over a grid of nodes becomes a few straight
        legs, each driven at full speed on the diagonal, instead of a zig-zag; and round a
        corner or through a doorway the point to head for moves on along the leg beyond as
        the robot comes round (every shortcut_every steps), so that the way hugs the corner
        and the doorway's near jamb as closely as shortcut_clearance lets it, instead of going
        through the doorway's middle and the nodes in front of it. Nothing in reach: the
        target stays as it is."""
        cmap = self.graph.roadmap.clearance
        last = len(self._route) - 1
        if cmap is None or self._index >= last:
            return
        h = self.config.hospital
        nodes = self.graph.roadmap.nodes
        cut = self._cut_point()
        start = cut if cut is not None else nodes[self._route[self._index]]
        first = self._index if cut is not None else self._index + 1
        legs = np.arange(first, min(last, self._index + h.shortcut_nodes) + 1)
        points, leg, is_node = points_along(start, nodes[[self._route[j] for j in legs]], h.cut_step)
        if not len(points):
            return
        seen = self.graph.obstacles()[len(self.graph.walls):]   # never cut across what blocked the way
        reach = straight_reach(cmap, here, points, h.shortcut_clearance, seen)
        if reach == 0:
            return
        k = reach - 1
        j = int(legs[leg[k]])
        self._index, self._from_node = j, self._route[j - 1]
        self._cut = None if is_node[k] else (self._route, j, points[k])

    def _cut_point(self) -> np.ndarray | None:
        """The point partway along the leg to the next node that the robot heads for instead
        of the leg's start (_shortcut), while the route and the next node are still those it
        was found for."""
        if self._cut is None:
            return None
        route, index, point = self._cut
        return point if route is self._route and index == self._index else None

    def _arrived(self, target: Pose | None, pose: Pose) -> bool:
        """At the final pose, by the drive controller's own tolerances (its status may still
        be the one of the phase before)."""
        drive = self.config.drive
        return target is not None and math.hypot(target.x - pose.x, target.y - pose.y) < drive.arrive_distance \
            and abs(float(wrap_angle(target.a - pose.a))) < drive.arrive_heading

    def _at_cabinet(self, world: WorldModel, pose: Pose) -> bool:
        """Well inside the current cabinet's visit square (visit_margin from its edges) and facing
        its front's midpoint within visit_heading: a visit the judge counts, with room for the
        localisation's error, without creeping onto the exact pose first."""
        cabinet = world.current_cabinet
        if cabinet is None or world.global_map is None:
            return False
        h = self.config.hospital
        inner = self._inner_squares.get(cabinet)
        if inner is None:   # asked every tick at the last node; the square is the map's
            square = world.global_map.cabinet_visit_square(cabinet)
            centre = square.mean(axis=0)
            size = float(np.linalg.norm(square[1] - square[0]))
            inner = self._inner_squares[cabinet] = centre + (square - centre) * max(0.0, 1.0 - 2.0 * h.visit_margin / size)
        if not in_visit_square(np.array([[pose.x, pose.y]]), inner)[0]:
            return False
        return abs(float(wrap_angle(self._facing_front(world, pose) - pose.a))) < h.visit_heading

    def _next_node(self, world: WorldModel, pose: Pose) -> None:
        if self._route and self._index < len(self._route) - 1:
            self._from_node = self._route[self._index]
            self._index += 1
        self._publish(world, pose)
        world.planner_status = Status.STATE_DONE

    def _publish(self, world: WorldModel, pose: Pose) -> None:
        """The path as poses: each node headed so that the robot travels on a diagonal towards
        it, the two diagonals chosen along the whole path for the least turning
        (route.diagonal_headings), the last one facing the cabinet."""
        nodes = self.graph.roadmap.nodes
        cabinet = world.current_cabinet
        # the path's points as one (K, 2) array (one gather: a stack of K rows costs more than the path)
        points = nodes[self._route[self._index:]] if self._index < len(self._route) else np.zeros((0, 2))
        cut = self._cut_point()
        if cut is not None:
            points = np.concatenate((np.reshape(cut, (1, 2)), points))
        end = None
        if len(points) and cabinet is not None and self._route:
            # stand in the visit square facing the front, far enough out to turn
            if cabinet not in self._visit_poses:   # the path is published every tick; the pose is the map's
                self._visit_poses[cabinet] = cabinet_visit_pose(world.global_map, cabinet,
                                                                self.config.hospital.visit_depth)
            xy, end = self._visit_poses[cabinet]
            points[-1] = xy      # into the gathered copy: the kept visit pose stays as it is
        before = np.empty_like(points)       # each point's predecessor on the way: np.diff's, without its wrapper
        if len(points):
            before[0] = (pose.x, pose.y)
            before[1:] = points[:-1]
        legs = points - before
        free = len(points) - (1 if end is not None else 0)       # the legs whose heading is ours to choose
        travel = np.arctan2(legs[:free, 1], legs[:free, 0])
        # the path is published anew every tick: only the next few legs' choices matter now
        horizon = self.config.hospital.heading_horizon
        near_end = end if free <= horizon else None
        headings = [diagonal_headings(travel[:horizon], pose.a, near_end, DIAGONAL), travel[horizon:] - DIAGONAL]
        if end is not None:
            if free == 0:  # on the last leg: on the diagonal until it is time to turn to the cabinet
                r, h = self.config.robot, self.config.hospital
                end = self._arrival_heading(world, pose, points[-1], end)
                end = cruise_heading(np.array((pose.x, pose.y)), points[-1], end, math.hypot(r.max_vx, r.max_vy),
                                     r.max_va, h.cruise_slack, DIAGONAL)
            headings.append([end])
        # all headings wrapped in one operation (elementwise as one at a time), the points as floats
        wrapped = wrap_angle(np.concatenate(headings).astype(float)).tolist()
        poses = [Pose(x, y, a) for (x, y), a in zip(points.tolist(), wrapped)]
        world.path = poses
        world.next_node = poses[0] if poses else None
        world.destination = poses[-1] if poses else None

    def _arrival_heading(self, world: WorldModel, pose: Pose, visit_xy: np.ndarray, end: float) -> float:
        """The heading to arrive at the visit pose with: its own, square on to the front, unless
        the robot has arrived by the drive's tolerance so far to one side that it would face
        the front's midpoint worse than visit_heading_max (10 cm beside the visit pose, the
        square's heading is 0.34 rad off the way there, the judge allows 0.35): from then on,
        until the next plan, the way to the midpoint from where the robot stands."""
        cabinet = world.current_cabinet
        if self._face_midpoint == cabinet:
            return self._facing_front(world, pose)
        d = self.config.drive
        if math.hypot(visit_xy[0] - pose.x, visit_xy[1] - pose.y) >= d.arrive_distance \
                or abs(float(wrap_angle(end - pose.a))) >= d.arrive_heading:
            return end                     # not arrived yet: the square's heading
        facing = self._facing_front(world, pose)
        if abs(float(wrap_angle(facing - pose.a))) < self.config.hospital.visit_heading_max:
            return end                     # arrived facing the front well enough
        self._face_midpoint = cabinet
        return facing

    @staticmethod
    def _facing_front(world: WorldModel, pose: Pose) -> float:
        """The heading from the robot to the current cabinet's front midpoint (the judge's)."""
        mid = world.global_map.cabinet_front(world.current_cabinet).mean(axis=0)
        return math.atan2(mid[1] - pose.y, mid[0] - pose.x)

    _hospital_modes = {
        Mode.PP_MODE_PLAN: _plan,
        Mode.PP_MODE_FOLLOW: _follow,
        Mode.PP_MODE_NEXTNODE: _next_node,
        Mode.PP_MODE_BREAKLINKS: BlockedModes._break_links,
        Mode.PP_MODE_RESETLINKS: BlockedModes._reset_links,
    }

    # ------------------------------------------------------------------ escape modes
    def _rotate(self, world: WorldModel, pose: Pose, entered: bool) -> None:
        if entered:
            self._turned, self._last_heading = 0.0, pose.a
        self._turned += abs(float(wrap_angle(pose.a - self._last_heading)))
        self._last_heading = pose.a
        world.next_node = Pose(pose.x, pose.y, float(wrap_angle(pose.a + ROTATE_LEAD)))
        world.destination = world.next_node
        world.path = []
        if self._turned >= self.escape.scan_turn:
            world.planner_status = Status.STATE_DONE
        elif world.drive_status == Status.STATE_ERROR and not entered:
            world.planner_status = Status.STATE_ERROR    # something beside the robot keeps it from turning
        else:
            world.planner_status = Status.STATE_BUSY

    def _explore_step(self, world: WorldModel, pose: Pose, entered: bool) -> None:
        if world.map_pose is not None:  # on the map: explore means giving way
            self._give_way(world, pose, entered)
            return
        if entered or self._explore is None:
            self._scans += 1
            # in the hospital the robot only moves to another spot of the start area
            step = self.config.hospital.fit_move_step if world.global_map is not None else self.escape.explore_step
            self._explore = geo.explore_target(world.local_map, pose, step, self._scans)
        world.next_node = world.destination = self._explore
        world.path = [self._explore]
        reached = math.hypot(self._explore.x - pose.x, self._explore.y - pose.y) < self.escape.pass_radius
        if reached:
            world.planner_status = Status.STATE_DONE
        elif world.drive_status == Status.STATE_ERROR and not entered:
            world.planner_status = Status.STATE_ERROR
        else:
            world.planner_status = Status.STATE_BUSY
