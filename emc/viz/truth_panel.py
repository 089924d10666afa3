"""The simulator's ground truth as a panel, on white: the true world, the true robot, the true
trail; the map handed to the robot faint underneath, to show what differs.

It does not import `sim`: the truth is duck-typed (`TruthLike`, which
`sim.truth.GroundTruth` provides). Each kind of thing is drawn its own way: walls black,
cabinets filled and numbered, boxes as crossed grey squares, people as discs, a door shut
for good as a solid bar across its doorway and a request door still shut as a dashed one.
"""
from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from emc.geometry import Pose
from emc.viz.canvas import Canvas, Mark, draw_cabinets
from emc.viz.legend import Entry
from emc.viz.trails import Trails


class TruthLike(Protocol):
    """What `sim.truth.GroundTruth` provides; anything with these attributes will do."""
    time: float
    pose: Pose
    footprint: np.ndarray                # (k, 2) world
    segments: np.ndarray                 # (S, 2, 2) everything the laser sees
    people: np.ndarray                   # (P, 3) x, y, radius
    scan_points: np.ndarray              # (K, 2) world
    finish_line: np.ndarray | None
    walls: np.ndarray                    # (W, 2, 2) the world's wall faces
    cabinets: tuple[np.ndarray, ...]     # each (k, 2) polygon
    cabinet_fronts: np.ndarray           # (C, 2, 2)
    visit_squares: np.ndarray            # (C, 4, 2)
    start_area: np.ndarray | None        # (k, 2)
    start_footprint: np.ndarray          # (k, 2) the robot where it started
    objects: tuple[np.ndarray, ...]      # boxes standing now: the scenario's objects, fault blocks
    shut_doors: np.ndarray               # (K, 2, 2) what blocks now of each shut door
    request_doors_shut: np.ndarray       # (K,) bool: that door opens on request (else shut for good)


TRUTH_LEGEND: list[Entry] = [
    Entry("line", ("truth_wall",), "wall", "thin"),
    Entry("line", ("truth_handed_map",), "map handed to robot", "thick"),
    Entry("cabinet", ("truth_cabinet", "truth_cabinet_front", "truth_text", "truth_wall"), "cabinet, number"),
    Entry("line", ("truth_cabinet_front",), "cabinet front", "thick"),
    Entry("dashed", ("truth_cabinet_front",), "visit square", "thin"),
    Entry("box", ("truth_box", "truth_box_edge"), "box, fault block"),
    Entry("disc", ("truth_person",), "person"),
    Entry("line", ("truth_door_shut",), "door shut", "bar"),
    Entry("dashed", ("truth_door_request",), "request door, shut", "bar"),
    Entry("outline", ("truth_start_area",), "start area, pose", "line"),
    Entry("dashed", ("truth_finish",), "finish line", "line"),
    Entry("dots", ("truth_laser",), "laser hits"),
    Entry("robot", ("truth_robot", "truth_heading"), "robot (true)"),
    Entry("line", ("truth_trail",), "trail (true)"),
]


def static_key(truth: TruthLike | None) -> tuple[Any, ...]:
    """What the cached static part of the panel depends on (identity: the simulator hands the
    same arrays every time)."""
    if truth is None:
        return (None,)
    return (truth.walls, truth.cabinets, truth.start_area, truth.start_footprint, truth.finish_line)


def draw_static(img: np.ndarray, canvas: Canvas, truth: TruthLike | None, handed_map: np.ndarray | None) -> list[Mark]:
    """What stays: the handed map faint, the start area, the walls, the cabinets, the finish line."""
    style, c = canvas.style, canvas.style.colour
    if handed_map is not None:
        canvas.segments(img, handed_map, c.truth_handed_map, style.thick)
    if truth is None:
        return []
    if truth.start_area is not None:
        canvas.polyline(img, truth.start_area, c.truth_start_area, style.line, closed=True)
    canvas.polyline(img, truth.start_footprint, c.truth_start_area, style.thin, closed=True)
    canvas.segments(img, truth.walls, c.truth_wall, style.thin)
    marks = draw_cabinets(img, canvas, list(truth.cabinets), truth.cabinet_fronts, truth.visit_squares,
                          c.truth_cabinet, c.truth_cabinet_front, c.truth_text, edge=c.truth_wall)
    if truth.finish_line is not None:
        canvas.dashed(img, truth.finish_line, c.truth_finish, style.line)
    return marks


def header_lines(truth: TruthLike | None) -> list[str]:
    if truth is None:
        return ["ground truth: not available"]
    p = truth.pose
    return [f"ground truth  t={truth.time:.2f} s", f"pose x={p.x:.2f} y={p.y:.2f} a={p.a:+.2f}"]


def draw_truth(img: np.ndarray, canvas: Canvas, truth: TruthLike, trails: Trails | None = None,
               static_drawn: bool = False, header: bool = True) -> list[Mark]:
    """The true world onto `img` (its static part too unless `static_drawn`: cached; the header
    lines above the map when `header`)."""
    style, c = canvas.style, canvas.style.colour
    marks = [] if static_drawn else draw_static(img, canvas, truth, None)
    objects = list(truth.objects)
    if objects:
        canvas.polygons(img, objects, c.truth_box)
        canvas.polylines(img, objects, c.truth_box_edge, style.thin)
        canvas.segments(img, _crosses(objects), c.truth_box_edge, style.thin)
    shut = np.asarray(truth.shut_doors, dtype=float).reshape(-1, 2, 2)
    request = np.asarray(truth.request_doors_shut, dtype=bool).reshape(-1)
    canvas.segments(img, shut[~request], c.truth_door_shut, style.bar)
    canvas.dashed(img, shut[request], c.truth_door_request, style.bar)
    if trails is not None and len(trails.true) >= 2:
        p = truth.pose
        canvas.trail(img, np.vstack((trails.true.points, (p.x, p.y))), c.truth_trail, style.line)
    canvas.points(img, truth.scan_points, c.truth_laser, max(1, style.dot - 1))   # finer than the robot's
    for x, y, r in np.asarray(truth.people, dtype=float).reshape(-1, 3):
        canvas.circle(img, (x, y), r, c.truth_person, -1)
    canvas.polygon(img, truth.footprint, c.truth_robot)
    p = truth.pose
    tip = (p.x + style.heading_m * math.cos(p.a), p.y + style.heading_m * math.sin(p.a))
    canvas.arrow(img, (p.x, p.y), tip, c.truth_heading, style.line)
    marks.append(Mark("robot", "true", canvas.pixel((p.x, p.y)), c.truth_robot))
    if header:
        canvas.header(img, header_lines(truth), c.truth_text)
    return marks


def _crosses(polygons: list[np.ndarray]) -> np.ndarray:
    """(M, 2, 2): two diagonals across each polygon (a box's cross: it is not a cabinet)."""
    out = []
    for poly in map(np.asarray, polygons):
        n = len(poly)
        out.append((poly[0], poly[n // 2]))
        if n >= 4:
            out.append((poly[n // 4], poly[(3 * n) // 4]))
    return np.asarray(out, dtype=float).reshape(-1, 2, 2)
