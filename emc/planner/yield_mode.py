"""The path planner's yielding (PP_MODE_YIELD): a person walks this way, and the robot
driving on would meet them where there is no room to pass them (planner/oncoming.py). It
steps aside, off their line, and lets them walk past; or, with nowhere aside, it waits
where it is until it would meet them where there is a lane beside them, and takes that
lane past them.

A part of `PathPlanner` (path_planner.py), kept apart as a seam of its own: it works on the
planner's route and trail (`graph`, `_route`, `_index`, `_cut_point`, `_trail`, `config`) and
keeps its own state (`_yield_way`, `_hold`, `_aside`, `_passing`, `_yield_since`,
`_yielded`, and `_lane_room` from the config, set up by `_init_yield`)."""
from __future__ import annotations

import math

import numpy as np

from emc.geometry import FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y, Pose, wrap_angle
from emc.perceptor.people import Track
from emc.planner.oncoming import Room, passing_lane, pauses_at, side_spot, walking_towards, way_points
from emc.planner.route import DIAGONAL
from emc.world_model import Status, WorldModel

# the robot's half-width across its way when it drives on its diagonal (the widest it is)
DIAGONAL_HALF_WIDTH = float(np.hypot(FOOTPRINT_HALF_X, FOOTPRINT_HALF_Y))


class YieldMode:
    def _init_yield(self) -> None:
        self._yield_way: list[np.ndarray] | None = None  # yielding to a person: the way aside,
        self._hold: list[np.ndarray] | None = None       # what is left of it (or where the robot stands),
        self._aside = False                              # whether that is aside, off their line,
        self._passing = False                            # driving the lane past them,
        self._yield_since = 0.0                          # and since when
        self._yielded: set[int] = set()          # the people (track idents) yielded to once already
        h = self.config.hospital
        spread = np.arange(0.0, h.yield_lane_spread + 1e-9, h.yield_lane_step)
        self._lane_room = Room(DIAGONAL_HALF_WIDTH + h.yield_lane_margin, tuple(float(o) for o in spread))

    def _way_ahead(self, here: np.ndarray) -> np.ndarray:
        """The route ahead of the robot as points yield_step apart, yield_look long."""
        h = self.config.hospital
        nodes = self.graph.roadmap.nodes[self._route[self._index:]]
        cut = self._cut_point()
        if cut is not None:
            nodes = np.vstack((np.reshape(cut, (1, 2)), nodes))
        return way_points(here, nodes, h.yield_step, h.yield_look)

    def _others(self, world: WorldModel, person: Track) -> list[Track]:
        return [t for t in world.people if t.ident != person.ident]

    def _lane_if_driving_on(self, world: WorldModel, person: Track, here: np.ndarray,
                            speed: float) -> tuple[np.ndarray, np.ndarray] | None:
        """The lane past the person (oncoming.passing_lane) where they would stop for the robot
        driving on towards them at `speed` (0: waiting where it is); None: no lane there."""
        h = self.config.hospital
        station = pauses_at(person, world.time, here, speed, h.yield_pause_reach)
        return passing_lane(person, world.time, station, self.graph.roadmap.clearance.at, self._others(world, person),
                            self._lane_room, h.yield_lane_beyond, h.yield_step)

    def _check_oncoming(self, world: WorldModel, pose: Pose) -> None:
        """world.yield_to: a person walking this way (not yielded to before) whom the robot,
        driving on, would meet where there is no lane beside them, when there is a way aside
        (kept in _yield_way) or, waiting here, it would meet them where there is one; else
        None."""
        world.yield_to = None
        if not world.people or self.graph.roadmap.clearance is None or not self._route:
            return
        h, walk = self.config.hospital, self.config.people.walk_time
        walkers = [t for t in world.people if t.walking(world.time, walk)]
        if not walkers:          # mostly no one: the way ahead need not be gathered
            return
        here = np.array((pose.x, pose.y))
        person = walking_towards(walkers, here, self._way_ahead(here), world.time, walk, h.yield_min_speed,
                                 h.yield_crossing)
        if person is None or person.ident in self._yielded \
                or self._lane_if_driving_on(world, person, here, h.yield_robot_speed) is not None:
            return
        # off their line they walk past without pausing (and whoever follows them too): a spot
        # aside from here, or from a point of the trail the robot came along; on their line they
        # stop before the robot, which passes them where it waits if there is a lane there
        self._yield_way = self._aside_way(world, person, here)
        if self._yield_way is None and self._lane_if_driving_on(world, person, here, 0.0) is None:
            return
        world.yield_to = person.ident

    def _aside_way(self, world: WorldModel, person: Track, here: np.ndarray) -> list[np.ndarray] | None:
        """The way to the nearest spot aside (oncoming.side_spot) from here or, going back along
        the trail, from the nearest of its breadcrumbs within yield_back_reach that has one
        from which the route's next target can be driven to straight: the breadcrumbs back to
        it, then the spot. None: nowhere."""
        h = self.config.hospital
        others, half_width = self._others(world, person), self._lane_room.half_width
        # the drive arrives within its tolerance of the spot: that much farther out
        aside = h.yield_aside + self.config.drive.arrive_distance
        back, walked, last = [], 0.0, here
        for crumb in [here] + self._trail[::-1]:
            walked += float(np.hypot(*(crumb - last)))
            if walked > h.yield_back_reach:
                break
            spot = side_spot(person, world.time, crumb, self.graph.roadmap.clearance.at, others, half_width,
                             aside, h.yield_side_reach, h.yield_step)
            if crumb is not here:
                back.append(crumb)
            if spot is not None and self._sees_route(spot, half_width):
                return back + [spot]
            last = crumb
        return None

    def _sees_route(self, spot: np.ndarray, half_width: float) -> bool:
        """Whether the robot can drive straight from `spot` to the route's next target, keeping
        half_width on the raster (it goes on along the route from there)."""
        target = self._cut_point()
        if target is None:
            target = self.graph.roadmap.nodes[self._route[self._index]]
        length = float(np.hypot(*(target - spot)))
        steps = np.linspace(0.0, 1.0, max(2, int(math.ceil(length / self.config.hospital.yield_step)) + 1))
        line = spot + np.outer(steps, target - spot)
        return bool((self.graph.roadmap.clearance.at(line) >= min(half_width, self.config.roadmap.clearance)).all())

    def _yield(self, world: WorldModel, pose: Pose, entered: bool) -> None:
        """Go aside (the way _aside_way found) and stand there until no one walks this way
        (walking_towards: they walked past, behind the robot, or stopped: STATE_DONE); or,
        with no way aside, stand where the robot is until that, or until driving on now it
        would meet whoever walks this way where there is a lane beside them: then drive that
        lane past them (STATE_DONE at its end); yield_max_wait at most (STATE_ERROR)."""
        here = np.array((pose.x, pose.y))
        h = self.config.hospital
        if entered or self._hold is None:
            self._hold = list(self._yield_way) if self._yield_way else [here]
            self._aside, self._passing, self._yield_since = bool(self._yield_way), False, world.time
            if world.yield_to is not None:
                self._yielded.add(world.yield_to)   # once: a person who waits in turn is passed
        while len(self._hold) > 1 and np.hypot(*(self._hold[0] - here)) < h.pass_radius / 2:
            self._hold.pop(0)
        goal = self._hold[0]
        # on the way aside the robot faces where it goes, on a diagonal (in view, at speed)
        heading = pose.a if np.hypot(*(goal - here)) < h.pass_radius / 2 \
            else float(wrap_angle(math.atan2(*(goal - here)[::-1]) - DIAGONAL))
        world.next_node = world.destination = Pose(float(goal[0]), float(goal[1]), heading)
        world.path = [Pose(float(p[0]), float(p[1]), heading) for p in self._hold]
        if self._passing:        # along the lane past them, then on along the route
            done = (len(self._hold) == 1 and np.hypot(*(goal - here)) < h.pass_radius / 2) \
                or world.drive_status == Status.STATE_ERROR
            self._end_yield(world, Status.STATE_DONE if done else Status.STATE_BUSY)
            return
        # whoever walks this way now (a track may be lost and found again under another ident)
        person = walking_towards(world.people, here, self._way_ahead(here), world.time, self.config.people.walk_time,
                                 h.yield_min_speed, h.yield_crossing)
        if person is not None and not self._aside:
            # on their line: once driving on would meet them where there is a lane beside them,
            # the robot takes that lane (the route may pass them on the other, narrow side)
            lane = self._lane_if_driving_on(world, person, here, h.yield_robot_speed)
            if lane is not None:
                self._hold, self._passing = list(lane), True
                world.planner_status = Status.STATE_BUSY
                return
        if person is None:
            self._end_yield(world, Status.STATE_DONE)
        elif world.time - self._yield_since >= h.yield_max_wait:
            self._end_yield(world, Status.STATE_ERROR)
        else:
            world.planner_status = Status.STATE_BUSY

    def _end_yield(self, world: WorldModel, status: Status) -> None:
        if status != Status.STATE_BUSY:
            world.yield_to, self._hold, self._yield_way, self._passing = None, None, None, False
        world.planner_status = status
