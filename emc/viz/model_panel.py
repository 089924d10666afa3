"""The robot's world model as a panel: what the robot believes, in the map frame.

Frames: zero-frame data (the local map, the believed trail) goes onto the map with the fit
(`world.map_from_zero`); each wall, corner and opening with the fit that held when it was last
seen, when `Trails` has the fit history (see emc/viz/trails.py: why). Before the first fit the
zero frame is drawn at `anchor` (the caller passes the true start pose, so both panels line
up; that is the viewer's knowledge, not the robot's), or else at the start area's centre.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from emc.geometry import Pose
from emc.viz.canvas import Canvas, Mark, draw_cabinets
from emc.viz.legend import Entry
from emc.viz.trails import Trails, transform_each
from emc.world_model import WorldModel

FOOTPRINT = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])  # PICO, robot frame
PROXIMITY_SECTORS = 36       # directions shown free or blocked on the proximity circle
MOVING_AHEAD_S = 1.0         # s: a moving track's arrow shows where it will be this much later
REJECTED_CROSS_M = 0.08      # m: half the size of the cross on an opening ruled out

MODEL_LEGEND: list[Entry] = [
    Entry("line", ("model_map_wall",), "map: wall"),
    Entry("dashed", ("model_doorway",), "map: doorway", "thin"),
    Entry("cabinet", ("model_cabinet", "model_cabinet_front", "model_cabinet_front"), "cabinet, number"),
    Entry("line", ("model_cabinet_front",), "cabinet front", "thick"),
    Entry("dashed", ("model_visit_square",), "visit square", "thin"),
    Entry("outline", ("model_start_area",), "start area", "thin"),
    Entry("line_and_dots", ("model_roadmap_link", "model_roadmap_node"), "roadmap", "thin"),
    Entry("line", ("model_broken_link",), "link found blocked"),
    Entry("line", ("model_local_wall",), "local map: wall"),
    Entry("line", ("model_old_wall",), "wall not seen lately"),
    Entry("dots", ("model_corner_convex",), "convex corner"),
    Entry("dots", ("model_corner_concave",), "concave corner"),
    Entry("dots", ("model_corner_loose",), "loose wall end"),
    Entry("line_and_dots", ("model_laser",), "laser: points, walls", "thin"),
    Entry("line", ("model_door_open",), "opening seen through", "thick"),
    Entry("line", ("model_door_possible",), "possible opening", "thin"),
    Entry("cross", ("model_door_rejected",), "not a door"),
    Entry("arrow", ("model_exit",), "exit corridor"),
    Entry("ring", ("model_proximity", "model_proximity"), "close proximity", "thin"),
    Entry("arrow", ("model_walking",), "moving: where in 1 s"),
    Entry("ring", ("model_tracked", "model_tracked"), "tracked off the map"),
    Entry("dots", ("model_free",), "direction free"),
    Entry("dots", ("model_blocked",), "direction blocked"),
    Entry("line_and_dots", ("model_path",), "planned path"),
    Entry("disc", ("model_next_node",), "next node"),
    Entry("disc", ("model_destination",), "destination"),
    Entry("robot", ("model_robot",), "robot (believed)"),
    Entry("line", ("model_trail",), "trail (believed)"),
]


def _wall_array(walls: Any) -> np.ndarray:
    """(N, 2, 2) from wall-like objects with `.start` and `.end`; the perceptor's types may vary."""
    out = [(w.start, w.end) for w in (walls or ()) if hasattr(w, "start") and hasattr(w, "end")]
    return np.asarray(out, dtype=float).reshape(-1, 2, 2)


def _laser_points(laser: Any) -> np.ndarray:
    """The valid beams (finite, inside the range limits) as robot-frame points."""
    if laser is None:
        return np.empty((0, 2))
    r = np.asarray(laser.ranges, dtype=float)
    a = laser.angles()
    ok = np.isfinite(r) & (r > laser.range_min) & (r < laser.range_max)
    return np.column_stack((r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])))


def zero_to_map(world: WorldModel, anchor: Pose | None = None) -> Pose:
    """The zero frame on the map now: the fit, else `anchor`, else the start area's centre."""
    if world.map_from_zero is not None:
        return world.map_from_zero
    if world.map_pose is not None:
        return world.map_pose.compose(world.pose.inverse())
    if anchor is not None:
        return anchor
    gmap = world.global_map
    if gmap is not None and gmap.start_area is not None:
        c = np.asarray(gmap.start_area).mean(axis=0)
        return Pose(float(c[0]), float(c[1]), 0.0)
    return Pose()


def _mode(m: Any) -> str:
    return str(getattr(m, "value", m))


def draw_global_map(img: np.ndarray, canvas: Canvas, gmap: Any) -> list[Mark]:
    """The map handed to the robot: the static part of the panel."""
    style, c = canvas.style, canvas.style.colour
    if gmap.start_area is not None:
        canvas.polyline(img, gmap.start_area, c.model_start_area, style.thin, closed=True)
    canvas.segments(img, gmap.wall_segments(), c.model_map_wall, style.line)
    canvas.dashed(img, gmap.door_segments(), c.model_doorway, style.thin)
    n = len(gmap.cabinets)
    return draw_cabinets(img, canvas, [gmap.cabinet_polygon(i) for i in range(n)],
                         np.array([gmap.cabinet_front(i) for i in range(n)]).reshape(-1, 2, 2),
                         np.array([gmap.cabinet_visit_square(i) for i in range(n)]).reshape(-1, 4, 2),
                         c.model_cabinet, c.model_cabinet_front, c.model_cabinet_front)


def _fits_at(times: list[float], zero: Pose, trails: Trails | None) -> np.ndarray:
    """(n, 3): the zero frame's pose on the map at each time (today's when there is no history)."""
    if trails is None:
        return np.tile(np.array(zero.as_tuple()), (len(times), 1))
    return trails.zero_to_map(np.asarray(times, dtype=float), zero)


def _draw_local_map(img: np.ndarray, canvas: Canvas, local: Any, zero: Pose, trails: Trails | None,
                    now: float) -> None:
    """Each wall with the fit of when it was last seen; those not seen lately dim, as a wall
    merged from many scans carries the odometry drift between them, which no one fit undoes."""
    style, c = canvas.style, canvas.style.colour
    walls = [w for w in (getattr(local, "walls", ()) or ()) if hasattr(w, "start") and hasattr(w, "end")]
    seen = [float(getattr(w, "last_seen", 0.0)) for w in walls]
    fits = _fits_at(seen, zero, trails)
    ends = _wall_array(walls)
    if len(ends):
        drawn = np.stack([transform_each(fits, ends[:, 0]), transform_each(fits, ends[:, 1])], axis=1)
        recent = now - np.asarray(seen) <= style.recent_wall_s
        canvas.segments(img, drawn[~recent], c.model_old_wall, style.line)
        canvas.segments(img, drawn[recent], c.model_local_wall, style.line)
    colours = {"convex": c.model_corner_convex, "concave": c.model_corner_concave, "loose": c.model_corner_loose}
    by_kind: dict[str, tuple[list, list]] = {}
    for corner in getattr(local, "corners", ()) or ():
        pos = getattr(corner, "position", None)
        if pos is None:
            continue
        owners = [i for i in getattr(corner, "walls", ()) or () if 0 <= i < len(walls)]
        when = seen[owners[0]] if owners else (max(seen) if seen else 0.0)
        kind = _mode(getattr(corner, "kind", "loose")).lower()
        positions, times = by_kind.setdefault(kind if kind in colours else "loose", ([], []))
        positions.append(pos)
        times.append(when)
    for kind, (positions, times) in by_kind.items():   # one call per colour, not per corner
        pts = transform_each(_fits_at(times, zero, trails), np.asarray(positions, float))
        canvas.points(img, pts, colours[kind], 2 * style.dot)

    doors = list(getattr(local, "doors", ()) or ())
    if doors:
        fits = _fits_at([float(getattr(d, "last_seen", 0.0)) for d in doors], zero, trails)
        a = transform_each(fits, np.array([d.a for d in doors], float))
        b = transform_each(fits, np.array([d.b for d in doors], float))
        is_open = np.array([bool(getattr(d, "is_open", False)) for d in doors])
        segs = np.stack((a, b), axis=1)
        canvas.segments(img, segs[~is_open], c.model_door_possible, style.thin)
        canvas.segments(img, segs[is_open], c.model_door_open, style.thick)
    exit_ = getattr(local, "exit", None)
    if exit_ is not None:
        start = exit_.entrance
        end = start + exit_.axis * max(exit_.length_seen, 1.0)
        pts = zero.transform_points(np.array([start, end]))
        canvas.arrow(img, pts[0], pts[1], c.model_exit, style.line)


def _draw_rejected(img: np.ndarray, canvas: Canvas, zero: Pose, rejected: Any) -> None:
    centres = np.asarray(list(rejected or ()), dtype=float).reshape(-1, 2)
    if not len(centres):
        return
    c = zero.transform_points(centres)
    d = REJECTED_CROSS_M
    crosses = np.concatenate([np.stack((c + (-d, -d), c + (d, d)), axis=1), np.stack((c + (-d, d), c + (d, -d)), axis=1)])
    canvas.segments(img, crosses, canvas.style.colour.model_door_rejected, canvas.style.line)


def _roadmap(world: WorldModel) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The roadmap the planner uses (nodes, links): its own once built, else the map's."""
    gmap, roadmap = world.global_map, getattr(world, "roadmap", None)
    if roadmap is not None:
        return getattr(roadmap, "nodes", None), getattr(roadmap, "links", None)
    return (gmap.nodes, gmap.nodelinks) if gmap is not None else (None, None)


def draw_roadmap(img: np.ndarray, canvas: Canvas, world: WorldModel) -> None:
    """The roadmap's links and nodes: static once the planner has built it (cached with the map)."""
    style, c = canvas.style, canvas.style.colour
    nodes, links = _roadmap(world)
    if nodes is None:
        return
    if links is not None and len(links):
        canvas.segments(img, nodes[np.asarray(links)], c.model_roadmap_link, style.thin)
    canvas.points(img, nodes, c.model_roadmap_node, style.dot)


def _draw_broken_links(img: np.ndarray, canvas: Canvas, world: WorldModel) -> None:
    nodes, _ = _roadmap(world)
    if nodes is None:
        return
    n = len(nodes)
    broken = [(i, j) for i, j in getattr(world, "broken_links", None) or () if 0 <= i < n and 0 <= j < n]
    if broken:
        canvas.segments(img, nodes[np.array(broken)], canvas.style.colour.model_broken_link, canvas.style.line)


def _draw_proximity(img: np.ndarray, canvas: Canvas, world: WorldModel, robot: Pose) -> None:
    style, c = canvas.style, canvas.style.colour
    prox = np.asarray(world.proximity, dtype=float).reshape(-1, 2)
    if not len(prox):
        return
    radius = getattr(world, "proximity_radius", None) or float(np.linalg.norm(prox, axis=1).max())
    canvas.circle(img, (robot.x, robot.y), radius, c.model_proximity, style.thin)
    canvas.points(img, robot.transform_points(prox), c.model_proximity, style.dot)
    # the seed's free/blocked directions: a sector is blocked when a point lies in it
    sector = ((np.arctan2(prox[:, 1], prox[:, 0]) + math.pi) / (2 * math.pi) * PROXIMITY_SECTORS).astype(int)
    blocked = np.zeros(PROXIMITY_SECTORS, dtype=bool)
    blocked[np.clip(sector, 0, PROXIMITY_SECTORS - 1)] = True
    angles = -math.pi + (np.arange(PROXIMITY_SECTORS) + 0.5) * 2 * math.pi / PROXIMITY_SECTORS
    marks = robot.transform_points(radius * np.column_stack((np.cos(angles), np.sin(angles))))
    canvas.points(img, marks[~blocked], c.model_free, style.dot + 1)
    canvas.points(img, marks[blocked], c.model_blocked, style.dot + 1)


def _draw_people(img: np.ndarray, canvas: Canvas, world: WorldModel) -> None:
    """What the perceptor tracks off the map (map frame): moving now (perceptor/people.py: fast
    and straight), with an arrow to where it will be in MOVING_AHEAD_S; the rest (boxes,
    someone standing) as rings."""
    style, c = canvas.style, canvas.style.colour
    for track in getattr(world, "people", ()):
        moving = track.moving_since is not None
        colour = c.model_walking if moving else c.model_tracked
        canvas.circle(img, (track.x, track.y), track.radius, colour, style.line)
        if moving:
            ahead = (track.x + track.vx * MOVING_AHEAD_S, track.y + track.vy * MOVING_AHEAD_S)
            canvas.arrow(img, (track.x, track.y), ahead, colour, style.line)


def _draw_targets(img: np.ndarray, canvas: Canvas, world: WorldModel, zero: Pose) -> None:
    """The path, the next node and the destination, in the frame the robot knows itself in:
    the map once fitted, else the zero frame."""
    style, c = canvas.style, canvas.style.colour
    frame = Pose() if world.map_pose is not None else zero
    if world.path:
        path = frame.transform_points(np.array([(p.x, p.y) for p in world.path]))
        canvas.polyline(img, path, c.model_path, style.line)
        canvas.points(img, path, c.model_path, style.dot + 1)
    for target, colour in ((world.next_node, c.model_next_node), (world.destination, c.model_destination)):
        if target is not None:
            canvas.circle(img, frame.transform_points(np.array([[target.x, target.y]]))[0], style.marker_m, colour, -1)


def header_lines(world: WorldModel) -> list[str]:
    cmd = world.command
    frame = "map frame" if world.map_pose is not None else "not fitted"
    fit = "-" if world.fit_score is None else f"{world.fit_score:.3f}"
    return [
        f"robot's world model  t={world.time:.2f} s  [{frame}]",
        f"phase: {world.phase}  fit score: {fit}",
        f"perceptor {_mode(world.perceptor_mode)}/{_mode(world.perceptor_status)}  "
        f"planner {_mode(world.planner_mode)}/{_mode(world.planner_status)}",
        f"drive {_mode(world.drive_mode)}/{_mode(world.drive_status)}  "
        f"cmd vx={cmd.vx:+.2f} vy={cmd.vy:+.2f} va={cmd.va:+.2f}",
    ]


def draw_world_model(img: np.ndarray, canvas: Canvas, world: WorldModel, *, map_drawn: bool = False,
                     anchor: Pose | None = None, trails: Trails | None = None, header: bool = True) -> list[Mark]:
    """What the robot believes, onto `img`; map_drawn: `img` already shows the global map and the
    roadmap (`draw_global_map`, `draw_roadmap`: cached);
    anchor: where to draw the zero frame before the first fit; trails: the believed trail and the
    fit history; header: write `header_lines` above the map. Returns the Marks drawn (the
    cabinets' numbers, when the map is drawn here)."""
    style, c = canvas.style, canvas.style.colour
    marks: list[Mark] = []
    if not map_drawn:
        if world.global_map is not None:
            marks += draw_global_map(img, canvas, world.global_map)
        draw_roadmap(img, canvas, world)
    zero = zero_to_map(world, anchor)                # zero frame -> map frame, now
    robot = zero.compose(world.pose)                  # = map_pose once fitted

    _draw_broken_links(img, canvas, world)
    _draw_local_map(img, canvas, world.local_map, zero, trails, world.time)
    _draw_rejected(img, canvas, zero, getattr(world, "rejected_doors", ()))
    if trails is not None and len(trails.believed) >= 2:
        canvas.trail(img, np.vstack((trails.estimated(zero), (robot.x, robot.y))), c.model_trail, style.line)

    scan = _wall_array(world.current_scan)
    if len(scan):
        canvas.segments(img, robot.transform_points(scan.reshape(-1, 2)), c.model_laser, style.thin)
    canvas.points(img, robot.transform_points(_laser_points(world.laser)), c.model_laser, style.dot)
    _draw_proximity(img, canvas, world, robot)
    _draw_people(img, canvas, world)
    _draw_targets(img, canvas, world, zero)

    canvas.polyline(img, robot.transform_points(FOOTPRINT), c.model_robot, style.line, closed=True)
    tip = robot.transform_points(np.array([[style.heading_m, 0.0]]))[0]
    canvas.arrow(img, (robot.x, robot.y), tip, c.model_robot, style.line)
    marks.append(Mark("robot", "believed", canvas.pixel((robot.x, robot.y)), c.model_robot))
    if header:
        canvas.header(img, header_lines(world), c.model_text)
    return marks
