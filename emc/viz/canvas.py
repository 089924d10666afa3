"""One panel's world-metres-to-pixels drawing: x right, y up, a header band above the map and
an optional footer band (the legend) below it; and `Mark`, the record of what was drawn where.

All drawing is vectorised: one cv2 call per kind of mark, fixed-point coordinates for
anti-aliased sub-pixel lines, numpy indexing for many dots.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import cv2
import numpy as np

from emc.config import VizConfig
from emc.viz.style import BGR, Style

Bounds = tuple[float, float, float, float]
SHIFT = 2                    # cv2 fixed-point bits: quarter-pixel precision for AA lines
ONE = 1 << SHIFT
HEADER_PX = 76               # text band above the map of a panel drawn alone: four header lines
MIN_PANEL_W = 360            # a panel drawn alone: its header must stay readable on small maps
FIXED_LIMIT = 2 ** 28        # fixed-point coordinates are clipped here: a wild belief cannot overflow int32
ARROW_TIP = 0.3              # cv2 arrowedLine's tip length, as a share of the arrow
TRAIL_TOLERANCE_PX = 0.5     # a trail's drawn line leaves out points this close to it: invisible


@dataclass(frozen=True)
class Mark:
    """Something drawn that a reader (or a test) looks for: its kind, its text (a cabinet's
    number, a legend entry's label, a scale bar's length), where it is in the panel (pixels),
    its colour and its size in pixels (a scale bar's length, a legend swatch's width)."""
    kind: str
    text: str
    px: tuple[int, int]
    colour: BGR
    size: float = 0.0

    def moved(self, du: int, dv: int) -> "Mark":
        return Mark(self.kind, self.text, (self.px[0] + du, self.px[1] + dv), self.colour, self.size)


class Canvas:
    """World metres -> pixels for fixed bounds, with `header_px` of text above the map and
    `footer_px` below it; the map is centred across the panel's width."""

    def __init__(self, bounds: Bounds, config: VizConfig, *, pixels_per_metre: float | None = None,
                 header_px: int = HEADER_PX, footer_px: int = 0, width: int | None = None,
                 style: Style | None = None):
        self.xmin, self.ymin, self.xmax, self.ymax = map(float, bounds)
        self.ppm = float(config.pixels_per_metre if pixels_per_metre is None else pixels_per_metre)
        self.margin = int(config.margin_px)
        self.header_px, self.footer_px = int(header_px), int(footer_px)
        self.style = Style.of(config) if style is None else style
        map_w = math.ceil((self.xmax - self.xmin) * self.ppm)
        self.map_h = math.ceil((self.ymax - self.ymin) * self.ppm) + 2 * self.margin
        w = max(map_w + 2 * self.margin, MIN_PANEL_W) if width is None else int(width)
        h = self.header_px + self.map_h + self.footer_px
        self.width, self.height = w + w % 2, h + h % 2   # even: video encoders want even sizes
        self.left = (self.width - map_w) // 2              # the map's left edge (px)

    @property
    def footer_top(self) -> int:
        """The first pixel row below the map's area (the legend band starts here)."""
        return self.header_px + self.map_h

    def blank(self, colour: BGR) -> np.ndarray:
        img = np.empty((self.height, self.width, 3), np.uint8)
        img[:] = colour
        return img

    def to_px(self, pts: np.ndarray) -> np.ndarray:
        """(..., 2) metres -> float pixel coordinates (column, row)."""
        pts = np.asarray(pts, dtype=float)
        u = self.left + (pts[..., 0] - self.xmin) * self.ppm
        v = self.header_px + self.margin + (self.ymax - pts[..., 1]) * self.ppm
        return np.stack((u, v), axis=-1)

    def _fixed(self, pts: np.ndarray) -> np.ndarray:
        px = np.nan_to_num(np.round(self.to_px(pts) * ONE), nan=-FIXED_LIMIT)
        return np.clip(px, -FIXED_LIMIT, FIXED_LIMIT).astype(np.int32)

    def pixel(self, xy: Iterable[float]) -> tuple[int, int]:
        u, v = self.to_px(np.asarray(xy, dtype=float))
        return int(round(u)), int(round(v))

    def segments(self, img: np.ndarray, segs: np.ndarray, colour: BGR, thickness: int = 1) -> None:
        segs = np.asarray(segs, dtype=float).reshape(-1, 2, 2)
        if len(segs):
            cv2.polylines(img, self._fixed(segs), False, colour, thickness, cv2.LINE_AA, SHIFT)

    def polyline(self, img: np.ndarray, pts: np.ndarray, colour: BGR, thickness: int = 1, closed: bool = False) -> None:
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        if len(pts) >= 2:
            cv2.polylines(img, [self._fixed(pts)], closed, colour, thickness, cv2.LINE_AA, SHIFT)

    def trail(self, img: np.ndarray, pts: np.ndarray, colour: BGR, thickness: int = 1) -> None:
        """A long open polyline, first thinned to the points that bend it by more than
        TRAIL_TOLERANCE_PX (Douglas-Peucker): a thick anti-aliased line costs per segment, and a
        trail has one every 2 cm."""
        fixed = self._fixed(np.asarray(pts, dtype=float).reshape(-1, 2))
        if len(fixed) >= 2:
            thinned = cv2.approxPolyDP(fixed.reshape(-1, 1, 2), TRAIL_TOLERANCE_PX * ONE, False)
            cv2.polylines(img, [thinned], False, colour, thickness, cv2.LINE_AA, SHIFT)

    def polylines(self, img: np.ndarray, polygons: Iterable[np.ndarray], colour: BGR, thickness: int = 1,
                  closed: bool = True) -> None:
        """Many outlines in one call."""
        fixed = [self._fixed(np.asarray(p, float).reshape(-1, 2)) for p in polygons]
        if fixed:
            cv2.polylines(img, fixed, closed, colour, thickness, cv2.LINE_AA, SHIFT)

    def dashed(self, img: np.ndarray, segs: np.ndarray, colour: BGR, thickness: int = 1,
               dash: float | None = None) -> None:
        """Each segment as dashes `dash` metres long (the style's by default) with equal gaps."""
        self.segments(img, dashes(segs, self.style.dash_m if dash is None else dash), colour, thickness)

    def points(self, img: np.ndarray, pts: np.ndarray, colour: BGR, radius: int = 1) -> None:
        """Many small dots by numpy indexing: one cv2.circle call per point costs ~1 ms per 500."""
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if not len(pts):
            return
        px = np.round(np.clip(self.to_px(pts), -FIXED_LIMIT, FIXED_LIMIT)).astype(np.int64)
        d = np.arange(-radius + 1, radius)
        dx, dy = (a.ravel() for a in np.meshgrid(d, d))
        keep = dx * dx + dy * dy <= (radius - 0.5) ** 2      # a disc; radius 1 is one pixel
        cols = (px[:, 0, None] + dx[keep]).ravel()
        rows = (px[:, 1, None] + dy[keep]).ravel()
        inside = (cols >= 0) & (cols < img.shape[1]) & (rows >= 0) & (rows < img.shape[0])
        img[rows[inside], cols[inside]] = colour

    def circle(self, img: np.ndarray, centre, radius_m: float, colour: BGR, thickness: int = 1) -> None:
        """thickness -1 fills."""
        c = tuple(int(v) for v in self._fixed(np.asarray(centre, float)))
        cv2.circle(img, c, max(1, int(round(radius_m * self.ppm * ONE))), colour, thickness, cv2.LINE_AA, SHIFT)

    def polygon(self, img: np.ndarray, pts: np.ndarray, colour: BGR) -> None:
        cv2.fillPoly(img, [self._fixed(np.asarray(pts, float).reshape(-1, 2))], colour, cv2.LINE_AA, SHIFT)

    def polygons(self, img: np.ndarray, polygons: Iterable[np.ndarray], colour: BGR) -> None:
        """Many filled polygons in one call."""
        fixed = [self._fixed(np.asarray(p, float).reshape(-1, 2)) for p in polygons]
        if fixed:
            cv2.fillPoly(img, fixed, colour, cv2.LINE_AA, SHIFT)

    def arrow(self, img: np.ndarray, start, end, colour: BGR, thickness: int = 1) -> None:
        p, q = self._fixed(np.array([start, end], dtype=float))
        cv2.arrowedLine(img, tuple(map(int, p)), tuple(map(int, q)), colour, thickness, cv2.LINE_AA, SHIFT, ARROW_TIP)

    def label(self, img: np.ndarray, xy, text: str, colour: BGR) -> tuple[int, int]:
        """Text centred at a world position; returns that position in pixels."""
        u, v = self.pixel(xy)
        self.style.text.put_centred(img, text, (u, v), colour)
        return u, v

    def header(self, img: np.ndarray, lines: list[str], colour: BGR) -> None:
        """Text lines in the band above the map (pixel coordinates)."""
        text = self.style.text
        pad = text.line - text.height
        for k, line in enumerate(lines):
            text.put(img, line, (pad, pad + text.height + k * text.line), colour)


def dashes(segs: np.ndarray, dash: float) -> np.ndarray:
    """(M, 2, 2): every segment of `segs` cut into dashes `dash` long, every other one kept."""
    segs = np.asarray(segs, dtype=float).reshape(-1, 2, 2)
    if not len(segs):
        return segs
    pieces = []
    for a, b in segs:
        n = max(1, int(np.linalg.norm(b - a) / dash))
        t = np.linspace(0.0, 1.0, n + 1)
        ends = a + t[:, None] * (b - a)
        pieces.append(np.stack((ends[:-1], ends[1:]), axis=1)[::2])
    return np.concatenate(pieces)


def closed_edges(polygon: np.ndarray) -> np.ndarray:
    """(k, 2, 2): the edges of a polygon, the last back to the first vertex."""
    polygon = np.asarray(polygon, dtype=float).reshape(-1, 2)
    return np.stack((polygon, np.roll(polygon, -1, axis=0)), axis=1)


def draw_cabinets(img: np.ndarray, canvas: Canvas, polygons: list[np.ndarray], fronts: np.ndarray,
                  squares: np.ndarray, body: BGR, front: BGR, number: BGR, edge: BGR | None = None) -> list[Mark]:
    """Cabinets numbered by their index: the body (filled and edged in `edge` when given, else
    outlined), the front (its first segment) thick, the visit square on the front dashed, the
    number at the body's centre. Returns a "cabinet" Mark per number."""
    style = canvas.style
    if not polygons:
        return []
    if edge is not None:
        canvas.polygons(img, polygons, body)
        canvas.polylines(img, polygons, edge, style.thin)
    else:
        canvas.polylines(img, polygons, body, style.thin)
    canvas.dashed(img, np.concatenate([closed_edges(sq)[1:] for sq in squares]), front, style.thin)
    canvas.segments(img, fronts, front, style.thick)
    marks = []
    for i, poly in enumerate(polygons):
        px = canvas.label(img, np.asarray(poly, float).mean(axis=0), str(i), number)
        marks.append(Mark("cabinet", str(i), px, number))
    return marks
