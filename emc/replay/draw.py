"""Frames of a replay: the robot's world model on one panel, through emc.visualization.

There is no ground truth in a recording, so the simulator's two-panel `render` would
leave half of every frame empty; this draws the left panel alone, with the project's
own `Canvas` and `draw_world_model` (scan points and the walls fitted to this scan in
red, the local map's walls in green, corners as dots by kind, openings aquamarine when seen
through and amber while possible, the exit's axis in magenta, the proximity region in
pink: the [viz] colours), and replaces the header, whose planner and drive lines mean nothing here.

The view is fixed for the whole video (a video writer needs the frame size up front): it
holds every scan point within MAX_VIEW_RANGE of the robot, placed with the odometry as
the perceptor places it, and the frame is kept under MAX_FRAME_PX.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from emc.config import MergeConfig, VizConfig
from emc.geometry import Pose
from emc.perceptor.locate import locate, odometry_pose
from emc.perceptor.merge import is_confirmed
from emc.perceptor.proximity import scan_points
from emc.replay.recording import Recording
from emc.visualization import BLACK, HEADER_PX, WHITE, Bounds, Canvas, draw_world_model
from emc.world_model import WorldModel

MAX_VIEW_RANGE = 10.0     # m: farther points are left out of the view (PICO reports up to 60 m; the
                          # course's rooms and corridors are a few metres)
VIEW_MARGIN = 0.5         # m around the points and the robot's path
MAX_FRAME_PX = 1280       # the longer side of a frame at most (the scale shrinks for large recordings)
MIN_PIXELS_PER_METRE = 10
ZERO_FRAME = Pose()       # the zero frame is drawn as the frame itself: there is no map to put it on


def view_bounds(recording: Recording) -> Bounds:
    """(xmin, ymin, xmax, ymax) in the zero frame holding the robot's path and its scans."""
    zero: Pose | None = None
    pose = Pose()
    xs: list[np.ndarray] = []
    for scan, odom in recording.frames:
        if odom is not None:
            zero = odometry_pose(odom) if zero is None else zero
            pose = locate(odom, zero)
        pts = scan_points(scan)
        pts = pts[np.hypot(pts[:, 0], pts[:, 1]) <= MAX_VIEW_RANGE]
        xs.append(pose.transform_points(np.vstack((pts, np.zeros((1, 2))))))  # the robot itself too
    allp = np.concatenate(xs)
    lo, hi = allp.min(axis=0) - VIEW_MARGIN, allp.max(axis=0) + VIEW_MARGIN
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def fitted_viz(bounds: Bounds, viz: VizConfig) -> VizConfig:
    """The viz settings with the scale lowered, if needed, to keep frames under MAX_FRAME_PX."""
    span = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    room = MAX_FRAME_PX - 2 * viz.margin_px - HEADER_PX
    if span * viz.pixels_per_metre <= room:
        return viz
    return dataclasses.replace(viz, pixels_per_metre=max(MIN_PIXELS_PER_METRE, int(room / span)))


class ReplayFrames:
    """One canvas for a whole replay; `draw` returns a new BGR frame per call."""

    def __init__(self, bounds: Bounds, viz: VizConfig, merge: MergeConfig, title: str):
        self.canvas = Canvas(bounds, fitted_viz(bounds, viz))
        self.merge = merge
        self.title = title

    @property
    def size(self) -> tuple[int, int]:
        """(width, height), as a video writer takes it."""
        return self.canvas.width, self.canvas.height

    def draw(self, world: WorldModel, scan_index: int, scans: int) -> np.ndarray:
        img = self.canvas.blank(BLACK)
        draw_world_model(img, self.canvas, world, anchor=ZERO_FRAME)
        img[:HEADER_PX] = BLACK
        self.canvas.header(img, self.header(world, scan_index, scans), WHITE)
        return img

    def header(self, world: WorldModel, scan_index: int, scans: int) -> list[str]:
        local = world.local_map
        walls = local.walls if local is not None else []
        corners = local.corners if local is not None else []
        doors = local.doors if local is not None else []
        confirmed = sum(is_confirmed(w, self.merge) for w in walls)
        kinds = {k: sum(c.kind.value == k for c in corners) for k in ("concave", "convex", "loose")}
        opened = sum(d.is_open for d in doors)
        p = world.pose
        return [
            f"replay {self.title}  scan {scan_index + 1}/{scans}  t={world.time:.2f} s",
            f"this scan: {len(world.current_scan)} walls   pose x={p.x:+.2f} y={p.y:+.2f} a={p.a:+.2f}",
            f"local map: {len(walls)} walls ({confirmed} confirmed), corners " +
            " ".join(f"{k} {n}" for k, n in kinds.items()),
            f"openings: {len(doors)} ({opened} seen through)   exit: {'yes' if local and local.exit else 'no'}",
        ]
