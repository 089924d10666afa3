"""Headless OpenCV drawing of the robot's beliefs next to the simulator's ground truth.

The seed's visualization was a debug canvas, outside the block architecture, filled
from the world model each loop iteration. This one renders a two-panel BGR frame
(left: what the robot believes, right: what is true) for PNG snapshots and videos.
It never opens a window. It does not import `sim`: the ground truth is duck-typed.

Frames: everything on the left is drawn in the map frame. Zero-frame data (local map)
goes through zero->map = map_pose ∘ pose⁻¹ once the map is fitted; before that the
zero frame is drawn at `anchor` (the caller passes the true start pose, so both panels
line up; that is the viewer's knowledge, not the robot's), or else at the start area's
centre.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Protocol

import cv2
import numpy as np

from emc.config import VizConfig
from emc.geometry import Pose
from emc.world_model import WorldModel

Bounds = tuple[float, float, float, float]
SHIFT = 2                    # cv2 fixed-point bits: quarter-pixel precision for AA lines
ONE = 1 << SHIFT
HEADER_PX = 76               # text band above the map: room for four header lines
MIN_PANEL_W = 360            # the header must stay readable on small maps
FONT = cv2.FONT_HERSHEY_SIMPLEX
FOOTPRINT = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])  # PICO, robot frame

# BGR colours, after the seed's description of the original canvas.
PURPLE, GREEN, RED, ORANGE = (200, 60, 190), (0, 220, 0), (40, 40, 255), (0, 150, 255)
LIGHT_BLUE, DARK_BLUE, LOOSE = (250, 206, 135), (200, 50, 0), (210, 210, 210)
WHITE, GREY, BLACK, BLUE = (255, 255, 255), (150, 150, 150), (0, 0, 0), (220, 60, 0)
CABINET, CABINET_FRONT, START_GREEN = (0, 170, 220), (0, 255, 255), (0, 140, 0)
PATH_GREEN, DEST_RED, ROBOT = (0, 200, 0), (0, 0, 230), (255, 255, 0)
PERSON, FINISH = (30, 110, 230), (0, 160, 0)
CORNER_COLOURS = {"convex": LIGHT_BLUE, "concave": DARK_BLUE, "loose": LOOSE}
DOOR_OPEN, DOOR_POSSIBLE, DOOR_REJECTED, EXIT = (0, 255, 255), (0, 200, 255), (80, 80, 200), (255, 0, 255)
FREE, BLOCKED = (0, 220, 0), (40, 40, 255)
PROXIMITY_SECTORS = 36       # directions shown free (green) or blocked (red) on the proximity circle


class TruthLike(Protocol):
    """What `sim.simulator.GroundTruth` provides; anything with these attributes will do."""
    time: float
    pose: Pose
    footprint: np.ndarray          # (k, 2) world
    segments: np.ndarray           # (S, 2, 2) world
    people: np.ndarray             # (P, 3) x, y, radius
    scan_points: np.ndarray        # (K, 2) world
    finish_line: np.ndarray | None


class Canvas:
    """World metres -> pixels for fixed bounds: x right, y up, HEADER_PX of text on top."""

    def __init__(self, bounds: Bounds, config: VizConfig):
        self.xmin, self.ymin, self.xmax, self.ymax = map(float, bounds)
        self.ppm, self.margin = float(config.pixels_per_metre), int(config.margin_px)
        w = max(math.ceil((self.xmax - self.xmin) * self.ppm) + 2 * self.margin, MIN_PANEL_W)
        h = math.ceil((self.ymax - self.ymin) * self.ppm) + 2 * self.margin + HEADER_PX
        self.width, self.height = w + w % 2, h + h % 2   # even: video encoders want even sizes
        self._template: tuple[Any, np.ndarray] | None = None  # (global map, static two-panel frame)

    def blank(self, colour: tuple[int, int, int]) -> np.ndarray:
        img = np.empty((self.height, self.width, 3), np.uint8)
        img[:] = colour
        return img

    def to_px(self, pts: np.ndarray) -> np.ndarray:
        """(..., 2) metres -> float pixel coordinates (column, row)."""
        pts = np.asarray(pts, dtype=float)
        u = self.margin + (pts[..., 0] - self.xmin) * self.ppm
        v = HEADER_PX + self.margin + (self.ymax - pts[..., 1]) * self.ppm
        return np.stack((u, v), axis=-1)

    def _fixed(self, pts: np.ndarray) -> np.ndarray:
        # clipped so a wild belief (a pose 1e9 m away) cannot overflow int32
        px = np.nan_to_num(np.round(self.to_px(pts) * ONE), nan=-2**28)
        return np.clip(px, -2**28, 2**28).astype(np.int32)

    def pixel(self, xy: Iterable[float]) -> tuple[int, int]:
        u, v = self.to_px(np.asarray(xy, dtype=float))
        return int(round(u)), int(round(v))

    def segments(self, img, segs, colour, thickness: int = 1) -> None:
        segs = np.asarray(segs, dtype=float).reshape(-1, 2, 2)
        if len(segs):
            cv2.polylines(img, self._fixed(segs), False, colour, thickness, cv2.LINE_AA, SHIFT)

    def polyline(self, img, pts, colour, thickness: int = 1, closed: bool = False) -> None:
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        if len(pts) >= 2:
            cv2.polylines(img, [self._fixed(pts)], closed, colour, thickness, cv2.LINE_AA, SHIFT)

    def dashed(self, img, segs, colour, thickness: int = 1, dash: float = 0.08) -> None:
        """Each segment as dashes `dash` metres long with equal gaps."""
        pieces = []
        for a, b in np.asarray(segs, dtype=float).reshape(-1, 2, 2):
            n = max(1, int(np.linalg.norm(b - a) / dash))
            t = np.linspace(0.0, 1.0, n + 1)
            ends = a + t[:, None] * (b - a)
            pieces.append(np.stack((ends[:-1], ends[1:]), axis=1)[::2])
        if pieces:
            self.segments(img, np.concatenate(pieces), colour, thickness)

    def points(self, img, pts, colour, radius: int = 1) -> None:
        """Many small dots by numpy indexing: one cv2.circle call per point costs ~1 ms per 500."""
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        if not len(pts):
            return
        px = np.round(self.to_px(pts)).astype(np.int64)
        d = np.arange(-radius + 1, radius)
        dx, dy = (a.ravel() for a in np.meshgrid(d, d))
        keep = dx * dx + dy * dy <= (radius - 0.5) ** 2      # a disc; radius 1 is one pixel
        cols = (px[:, 0, None] + dx[keep]).ravel()
        rows = (px[:, 1, None] + dy[keep]).ravel()
        inside = (cols >= 0) & (cols < img.shape[1]) & (rows >= 0) & (rows < img.shape[0])
        img[rows[inside], cols[inside]] = colour

    def circle(self, img, centre, radius_m: float, colour, thickness: int = 1) -> None:
        """thickness -1 fills."""
        c = tuple(int(v) for v in self._fixed(np.asarray(centre, float)))
        cv2.circle(img, c, max(1, int(round(radius_m * self.ppm * ONE))), colour, thickness, cv2.LINE_AA, SHIFT)

    def polygon(self, img, pts, colour) -> None:
        cv2.fillPoly(img, [self._fixed(np.asarray(pts, float).reshape(-1, 2))], colour, cv2.LINE_AA, SHIFT)

    def arrow(self, img, start, end, colour, thickness: int = 1) -> None:
        p, q = self._fixed(np.array([start, end], dtype=float))
        cv2.arrowedLine(img, tuple(map(int, p)), tuple(map(int, q)), colour, thickness, cv2.LINE_AA, SHIFT, 0.3)

    def label(self, img, xy, text: str, colour, scale: float = 0.4) -> None:
        """Text at a world position."""
        cv2.putText(img, text, self.pixel(xy), FONT, scale, colour, 1, cv2.LINE_AA)

    def header(self, img, lines: list[str], colour) -> None:
        """Text lines in the band above the map (pixel coordinates)."""
        for k, line in enumerate(lines):
            cv2.putText(img, line, (8, 17 + 17 * k), FONT, 0.42, colour, 1, cv2.LINE_AA)


# ---------------------------------------------------------------------------------------------
# The robot's world model
# ---------------------------------------------------------------------------------------------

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


def _zero_to_map(world: WorldModel, anchor: Pose | None = None) -> Pose:
    if world.map_pose is not None:
        return world.map_pose.compose(world.pose.inverse())
    if anchor is not None:
        return anchor
    gmap = world.global_map
    if gmap is not None and gmap.start_area is not None:
        c = np.asarray(gmap.start_area).mean(axis=0)
        return Pose(float(c[0]), float(c[1]), 0.0)
    return Pose()


def _draw_global_map(img, canvas: Canvas, gmap: Any) -> None:
    """The static part: drawn once per canvas and map, then copied each frame."""
    if gmap.start_area is not None:
        canvas.polyline(img, gmap.start_area, START_GREEN, 1, closed=True)
    canvas.segments(img, gmap.wall_segments(), PURPLE, 2)
    canvas.dashed(img, gmap.door_segments(), ORANGE, 1)
    for i in range(len(gmap.cabinets)):
        poly = gmap.cabinet_polygon(i)
        canvas.polyline(img, poly, CABINET, 1, closed=True)
        canvas.segments(img, gmap.cabinet_front(i), CABINET_FRONT, 3)
        canvas.label(img, poly.mean(axis=0) + (-0.08, -0.08), str(i), CABINET_FRONT, 0.5)


def _template(canvas: Canvas, gmap: Any) -> np.ndarray:
    """Both panels' static parts, cached per canvas and map: one memcpy per frame instead of redrawing
    (and of filling 2 MB with a colour, which alone took ~1.5 ms). Keyed on identity: maps are frozen."""
    if canvas._template is None or canvas._template[0] is not gmap:
        left, right = canvas.blank(BLACK), canvas.blank(WHITE)
        if gmap is not None:
            _draw_global_map(left, canvas, gmap)
            _draw_faint_map(right, canvas, gmap.wall_segments())
        right[:, :2] = GREY                            # a divider between the panels
        canvas._template = (gmap, np.hstack((left, right)))
    return canvas._template[1]


def _draw_doors(img, canvas: Canvas, zero: Pose, local: Any, rejected: Any) -> None:
    """Doors (seen through: yellow), possible doors (orange, thin), the exit's axis
    (magenta arrow) and openings ruled out (dim red crosses), all in the zero frame."""
    for door in getattr(local, "doors", ()) or ():
        ends = zero.transform_points(np.array([door.a, door.b]))
        is_open = bool(getattr(door, "is_open", False))
        canvas.segments(img, ends[None], DOOR_OPEN if is_open else DOOR_POSSIBLE, 3 if is_open else 1)
    exit_ = getattr(local, "exit", None)
    if exit_ is not None:
        start = exit_.entrance
        end = start + exit_.axis * max(exit_.length_seen, 1.0)
        pts = zero.transform_points(np.array([start, end]))
        canvas.arrow(img, pts[0], pts[1], EXIT, 2)
    for centre in rejected or ():
        c = zero.transform_points(np.asarray(centre, float).reshape(1, 2))[0]
        d = 0.08
        canvas.segments(img, np.array([[[c[0] - d, c[1] - d], [c[0] + d, c[1] + d]],
                                       [[c[0] - d, c[1] + d], [c[0] + d, c[1] - d]]]), DOOR_REJECTED, 2)


def _mode(m: Any) -> str:
    return str(getattr(m, "value", m))


def draw_world_model(img: np.ndarray, canvas: Canvas, world: WorldModel, *, map_drawn: bool = False,
                     anchor: Pose | None = None) -> None:
    """What the robot believes, onto `img`; map_drawn: `img` already shows the global map (cached);
    anchor: where to draw the zero frame before the first fit."""
    gmap = world.global_map
    if gmap is not None and not map_drawn:
        _draw_global_map(img, canvas, gmap)
    zero = _zero_to_map(world, anchor)                # zero frame -> map frame
    robot = zero.compose(world.pose)                  # = map_pose once fitted

    # the roadmap the planner uses (the map's own nodes, or one built from the map)
    roadmap = getattr(world, "roadmap", None)
    nodes = getattr(roadmap, "nodes", None) if roadmap is not None else (gmap.nodes if gmap is not None else None)
    links = getattr(roadmap, "links", None) if roadmap is not None else (gmap.nodelinks if gmap is not None else None)
    if nodes is not None:
        n = len(nodes)
        if links is not None and len(links):
            canvas.segments(img, nodes[np.asarray(links)], GREY, 1)
        canvas.points(img, nodes, WHITE, 2)
        broken = [(i, j) for i, j in getattr(world, "broken_links", None) or () if 0 <= i < n and 0 <= j < n]
        if broken:
            canvas.segments(img, nodes[np.array(broken)], RED, 2)

    local = world.local_map
    walls = _wall_array(getattr(local, "walls", ()))
    if len(walls):
        canvas.segments(img, zero.transform_points(walls.reshape(-1, 2)), GREEN, 2)
    by_kind: dict[str, list] = {}
    for corner in getattr(local, "corners", ()) or ():
        pos = getattr(corner, "position", None)
        if pos is not None:
            by_kind.setdefault(_mode(getattr(corner, "kind", "loose")).lower(), []).append(pos)
    for kind, pos in by_kind.items():                  # one call per colour, not per corner
        canvas.points(img, zero.transform_points(np.asarray(pos, float).reshape(-1, 2)),
                      CORNER_COLOURS.get(kind, LOOSE), 4)

    scan = _wall_array(world.current_scan)
    if len(scan):
        canvas.segments(img, robot.transform_points(scan.reshape(-1, 2)), RED, 1)
    canvas.points(img, robot.transform_points(_laser_points(world.laser)), RED, 2)

    _draw_doors(img, canvas, zero, local, getattr(world, "rejected_doors", ()))

    prox = np.asarray(world.proximity, dtype=float).reshape(-1, 2)
    if len(prox):
        radius = getattr(world, "proximity_radius", None) or float(np.linalg.norm(prox, axis=1).max())
        canvas.circle(img, (robot.x, robot.y), radius, ORANGE, 1)
        canvas.points(img, robot.transform_points(prox), ORANGE, 2)
        # the seed's free/blocked directions: a sector is blocked when a point lies in it
        sector = ((np.arctan2(prox[:, 1], prox[:, 0]) + math.pi) / (2 * math.pi) * PROXIMITY_SECTORS).astype(int)
        blocked = np.zeros(PROXIMITY_SECTORS, dtype=bool)
        blocked[np.clip(sector, 0, PROXIMITY_SECTORS - 1)] = True
        angles = -math.pi + (np.arange(PROXIMITY_SECTORS) + 0.5) * 2 * math.pi / PROXIMITY_SECTORS
        marks = robot.transform_points(radius * np.column_stack((np.cos(angles), np.sin(angles))))
        canvas.points(img, marks[~blocked], FREE, 3)
        canvas.points(img, marks[blocked], BLOCKED, 3)

    # targets live in the frame the robot knows itself in: the map once fitted, else the zero frame
    target_frame = Pose() if world.map_pose is not None else zero
    if world.path:
        path = target_frame.transform_points(np.array([(p.x, p.y) for p in world.path]))
        canvas.polyline(img, path, PATH_GREEN, 2)
        canvas.points(img, path, PATH_GREEN, 3)
    if world.next_node is not None:
        canvas.circle(img, target_frame.transform_points(np.array([[world.next_node.x, world.next_node.y]]))[0],
                      0.07, DARK_BLUE, -1)
    if world.destination is not None:
        canvas.circle(img, target_frame.transform_points(np.array([[world.destination.x, world.destination.y]]))[0],
                      0.07, DEST_RED, -1)

    canvas.polyline(img, robot.transform_points(FOOTPRINT), ROBOT, 2, closed=True)
    canvas.arrow(img, (robot.x, robot.y), robot.transform_points(np.array([[0.35, 0.0]]))[0], ROBOT, 2)

    c = world.command
    frame = "map frame" if world.map_pose is not None else "not fitted"
    fit = "-" if world.fit_score is None else f"{world.fit_score:.3f}"
    canvas.header(img, [
        f"robot's world model  t={world.time:.2f} s  [{frame}]",
        f"phase: {world.phase}  fit score: {fit}",
        f"perceptor {_mode(world.perceptor_mode)}/{_mode(world.perceptor_status)}  "
        f"planner {_mode(world.planner_mode)}/{_mode(world.planner_status)}",
        f"drive {_mode(world.drive_mode)}/{_mode(world.drive_status)}  "
        f"cmd vx={c.vx:+.2f} vy={c.vy:+.2f} va={c.va:+.2f}",
    ], WHITE)


# ---------------------------------------------------------------------------------------------
# The simulator's ground truth
# ---------------------------------------------------------------------------------------------

def _draw_faint_map(img, canvas: Canvas, segments: np.ndarray) -> None:
    canvas.segments(img, segments, (235, 200, 235), 3)


def draw_truth(img: np.ndarray, canvas: Canvas, truth: TruthLike, global_map_segments: np.ndarray | None) -> None:
    """The true world on a white panel; the handed map underneath, faint, to show what differs."""
    if global_map_segments is not None:
        _draw_faint_map(img, canvas, global_map_segments)
    canvas.segments(img, truth.segments, BLACK, 1)
    for x, y, r in np.asarray(truth.people, dtype=float).reshape(-1, 3):
        canvas.circle(img, (x, y), r, PERSON, -1)
    canvas.points(img, truth.scan_points, GREY, 1)
    if truth.finish_line is not None:
        canvas.dashed(img, truth.finish_line, FINISH, 2, dash=0.1)
    canvas.polygon(img, truth.footprint, BLUE)
    p = truth.pose
    canvas.arrow(img, (p.x, p.y), (p.x + 0.35 * math.cos(p.a), p.y + 0.35 * math.sin(p.a)), (120, 0, 0), 2)
    canvas.header(img, [f"ground truth t={truth.time:.2f} s",
                        f"pose x={p.x:.2f} y={p.y:.2f} a={p.a:+.2f}"], BLACK)


# ---------------------------------------------------------------------------------------------
# Frames, videos, snapshots
# ---------------------------------------------------------------------------------------------

_canvases: dict[tuple, Canvas] = {}


def _canvas(bounds: Bounds, config: VizConfig) -> Canvas:
    """One canvas (and so one cached background) per bounds and config."""
    key = (tuple(float(b) for b in bounds), config.pixels_per_metre, config.margin_px)
    if key not in _canvases:
        if len(_canvases) > 8:      # a long test session must not hoard backgrounds
            _canvases.clear()
        _canvases[key] = Canvas(bounds, config)
    return _canvases[key]


def frame_size(bounds: Bounds, config: VizConfig) -> tuple[int, int]:
    """(width, height) of `render`'s frames, for opening a Recorder before the first frame."""
    c = _canvas(bounds, config)
    return 2 * c.width, c.height


def render(world: WorldModel, truth: TruthLike | None, bounds: Bounds, config: VizConfig,
           anchor: Pose | None = None) -> np.ndarray:
    """One BGR frame: the world model (left) and the ground truth (right), same scale."""
    canvas = _canvas(bounds, config)
    frame = _template(canvas, world.global_map).copy()
    left, right = frame[:, :canvas.width], frame[:, canvas.width:]
    draw_world_model(left, canvas, world, map_drawn=True, anchor=anchor)
    if truth is None:
        canvas.header(right, ["ground truth: not available"], BLACK)
    else:
        draw_truth(right, canvas, truth, None)         # the faint map is in the template
    return frame


class Recorder:
    """An .mp4 video, one frame per call; frame_size is (width, height) as cv2 has it."""

    def __init__(self, path: str | Path, frame_size: tuple[int, int], fps: float):
        self.path = str(path)
        self.frame_size = (int(frame_size[0]), int(frame_size[1]))
        if not Path(self.path).parent.is_dir():
            raise ValueError(f"cannot record to {self.path}: directory {Path(self.path).parent} does not exist")
        self._writer = cv2.VideoWriter(self.path, cv2.VideoWriter_fourcc(*"mp4v"), float(fps), self.frame_size)
        if not self._writer.isOpened():
            raise ValueError(f"cannot open a video writer for {self.path} "
                             f"(size {self.frame_size}, fps {fps})")
        self.frames = 0

    def write(self, frame: np.ndarray) -> None:
        # cv2.VideoWriter silently drops frames of the wrong size; fail loudly instead
        if frame.shape != (self.frame_size[1], self.frame_size[0], 3) or frame.dtype != np.uint8:
            raise ValueError(f"{self.path}: frame {frame.shape} {frame.dtype} does not match "
                             f"the video's {self.frame_size[0]}x{self.frame_size[1]} BGR uint8")
        self._writer.write(frame)
        self.frames += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def save_png(path: str | Path, frame: np.ndarray) -> None:
    try:
        ok = cv2.imwrite(str(path), frame)
    except cv2.error as exc:
        raise ValueError(f"cannot write {path}: {exc}") from None
    if not ok:
        raise ValueError(f"cannot write {path}")
