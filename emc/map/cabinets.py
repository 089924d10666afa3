"""Cabinets and a start area for a heightmap, which marks neither.

A cabinet is a 0.4 m square whose FIRST side is its front (the contract's rule: the visit
square lies on the front, outside the cabinet). It is either given (centre and the heading
its front faces), or found: a free-standing black block whose outline is a 0.3-0.5 m square,
its front the side facing the most open floor. A given cabinet standing on such a block takes
the block's outline. Polygons are returned counter-clockwise in the world frame, front first.

The start area is a square, clear of every obstacle by START_CLEARANCE, at a given spot or at
the floor's most open spot (the maximum of the distance transform).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from emc.map.heightmap import TRACE_UPSAMPLE, Heightmap, MapImportError, Outline, PixelFrame

CABINET_SIDE = 0.4                 # m: the course's cabinets (2019 JSON map and later hospitals)
SQUARE_MIN, SQUARE_MAX = 0.3, 0.5  # m: a black block this size across is taken for a cabinet
SQUARE_SIZE_TOL_PX = 1.0           # a traced block may miss its size by a pixel
SQUARE_SIDE_RATIO = 0.9            # a square's short side is at least this share of its long one
SQUARE_CORNER_TOL_PX = 1.5         # and each corner of its rectangle lies this close to the outline
                                   # (a round plant or an octagon of that size has its corners cut)
OPEN_PROBE = 1.0                   # m: how far out from a side its openness is looked for
START_SIDE = 1.0                   # m: the start area's side before shrinking
START_MIN_SIDE = 0.2               # m: the smallest start area accepted
START_CLEARANCE = 0.25             # m from every obstacle: PICO's half-diagonal (0.224) and a margin
FILL_SHIFT = 4                     # fixed-point bits for cv2.fillPoly at sub-pixel precision


@dataclass(frozen=True, eq=False)
class Cabinet:
    polygon: np.ndarray            # (4, 2) world, counter-clockwise, polygon[0] -> polygon[1] the front
    outline: int | None            # index of the traced block it replaces, None for a drawn square

    @property
    def centre(self) -> np.ndarray:
        return self.polygon.mean(axis=0)

    @property
    def heading(self) -> float:
        """The direction the front faces (its outward normal)."""
        mid = self.polygon[:2].mean(axis=0) - self.centre
        return math.atan2(mid[1], mid[0])


# ---------------------------------------------------------------------------------------------
# Rasters
# ---------------------------------------------------------------------------------------------

def polygon_mask(frame: PixelFrame, polygon: np.ndarray) -> np.ndarray:
    """(rows, cols) bool: the pixels a world polygon covers (boundary pixels included)."""
    mask = np.zeros((frame.rows, frame.cols), np.uint8)
    uv = frame.to_pixel(polygon) - 0.5                # cv2 puts pixel centres on integers
    cv2.fillPoly(mask, [np.round(uv * (1 << FILL_SHIFT)).astype(np.int32)], 1, cv2.LINE_8, FILL_SHIFT)
    return mask.astype(bool)


def distance_to_obstacles(frame: PixelFrame, free: np.ndarray) -> np.ndarray:
    """(rows, cols) metres from each pixel's centre to the nearest non-free pixel's edge; the
    image's border counts as an obstacle (beyond it nothing is known)."""
    padded = cv2.copyMakeBorder(free.astype(np.uint8), 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    dist = cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    return np.maximum(dist - 0.5, 0.0) * frame.resolution


def _ccw(polygon: np.ndarray) -> np.ndarray:
    x, y = polygon[:, 0], polygon[:, 1]
    area = float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    return polygon if area > 0 else polygon[::-1].copy()


def _front_first(polygon: np.ndarray, side: int) -> np.ndarray:
    return np.roll(polygon, -side, axis=0)


def _side_normals(polygon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Midpoints and outward unit normals of a counter-clockwise polygon's sides."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.column_stack((edges[:, 1], -edges[:, 0]))      # right of the edge: outside
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return polygon + edges / 2, normals


# ---------------------------------------------------------------------------------------------
# Square blocks
# ---------------------------------------------------------------------------------------------

def square_blocks(outlines: list[Outline], frame: PixelFrame) -> dict[int, np.ndarray]:
    """Free-standing blocks (outer outlines without holes) that are 0.3-0.5 m squares (their
    outline is their minimum-area rectangle, within a pixel or so): outline index -> the block's
    square (4, 2), world, counter-clockwise. The traced outline sits
    0.5 / TRACE_UPSAMPLE px inside the block's edge: the square is grown back by that."""
    res = frame.resolution
    tol = SQUARE_SIZE_TOL_PX * res
    out = {}
    for k, o in enumerate(outlines):
        if not o.outer or o.has_holes:
            continue
        outline = o.uv.astype(np.float32)
        rect = cv2.minAreaRect(outline)
        (w, h) = rect[1]
        if min(w, h) <= 0:
            continue
        grown = (rect[0], (w + 1.0 / TRACE_UPSAMPLE, h + 1.0 / TRACE_UPSAMPLE), rect[2])
        sides = np.array(grown[1]) * res
        if not (SQUARE_MIN - tol <= sides.min() and sides.max() <= SQUARE_MAX + tol):
            continue
        if sides.min() < SQUARE_SIDE_RATIO * sides.max():
            continue
        corner_gap = max(abs(cv2.pointPolygonTest(outline, (float(u), float(v)), True))
                         for u, v in cv2.boxPoints(rect))
        if corner_gap > SQUARE_CORNER_TOL_PX:
            continue
        out[k] = _ccw(frame.to_world(cv2.boxPoints(grown).astype(float)))
    return out


def _openness(frame: PixelFrame, free: np.ndarray, clearance: np.ndarray, start: np.ndarray,
              normal: np.ndarray) -> float:
    """The largest clearance met walking out along `normal` from `start`, up to OPEN_PROBE or
    the first non-free pixel: how open the floor a side faces is."""
    steps = np.arange(1, int(OPEN_PROBE / frame.resolution) + 1) * frame.resolution
    best = 0.0
    for p in start + steps[:, None] * normal:
        col, row = frame.pixel_of(p)
        if not frame.inside(col, row) or not free[row, col]:
            break
        best = max(best, float(clearance[row, col]))
    return best


def cabinets_from_squares(hm: Heightmap, outlines: list[Outline], clearance: np.ndarray) -> list[Cabinet]:
    """Every square block a cabinet, its front the side facing the most open floor."""
    cabinets = []
    free = hm.free
    for k, square in square_blocks(outlines, hm.frame).items():
        mids, normals = _side_normals(square)
        openness = [_openness(hm.frame, free, clearance, m, n) for m, n in zip(mids, normals)]
        cabinets.append(Cabinet(_front_first(square, int(np.argmax(openness))), k))
    return cabinets


def cabinet_at(hm: Heightmap, outlines: list[Outline], x: float, y: float, heading: float,
               name: str) -> Cabinet:
    """A given cabinet: the square block under (x, y) if there is one (its front the side nearest
    `heading`), else a CABINET_SIDE square there on free floor (its front facing `heading`)."""
    frame = hm.frame
    centre = np.array([x, y], dtype=float)
    facing = np.array([math.cos(heading), math.sin(heading)])
    uv = frame.to_pixel(centre)
    for k, square in square_blocks(outlines, frame).items():
        if cv2.pointPolygonTest(outlines[k].uv.astype(np.float32), (float(uv[0]), float(uv[1])), False) >= 0:
            _, normals = _side_normals(square)
            return Cabinet(_front_first(square, int(np.argmax(normals @ facing))), k)
    col, row = frame.pixel_of(centre)
    if not frame.inside(col, row):
        raise MapImportError(f"{name}: ({x:g}, {y:g}) lies outside the map's image")
    if hm.solid[row, col]:
        raise MapImportError(f"{name}: ({x:g}, {y:g}) is in a wall (and no 0.3-0.5 m square block is there)")
    half = CABINET_SIDE / 2
    across = np.array([-facing[1], facing[0]])
    square = centre + np.array([[half, -half], [half, half], [-half, half], [-half, -half]]) @ np.stack((facing, across))
    inner = centre + (square - centre) * (half - frame.resolution) / half   # a pixel's slack
    corners = frame.to_pixel(inner)
    if np.any(corners < 0) or np.any(corners[:, 0] > frame.cols) or np.any(corners[:, 1] > frame.rows):
        raise MapImportError(f"{name}: the {CABINET_SIDE:g} m square at ({x:g}, {y:g}) runs off the map's image")
    if np.any(polygon_mask(frame, inner) & ~hm.free):
        raise MapImportError(f"{name}: the {CABINET_SIDE:g} m square at ({x:g}, {y:g}) overlaps a wall or door")
    return Cabinet(square, None)


def order_cabinets(cabinets: list[Cabinet]) -> list[Cabinet]:
    """By y, then x, of their centres (to the millimetre): ids stable under pixel noise."""
    return sorted(cabinets, key=lambda c: (round(float(c.centre[1]), 3), round(float(c.centre[0]), 3)))


# ---------------------------------------------------------------------------------------------
# Start area
# ---------------------------------------------------------------------------------------------

def start_area_at(frame: PixelFrame, clearance: np.ndarray, centre: np.ndarray) -> np.ndarray | None:
    """(4, 2) world square around `centre`, START_SIDE shrunk a pixel at a time until every pixel
    it covers is START_CLEARANCE from every obstacle; None when not even START_MIN_SIDE fits."""
    unit = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)   # counter-clockwise
    half = START_SIDE / 2
    while half >= START_MIN_SIDE / 2 - 1e-9:
        square = centre + half * unit
        uv = frame.to_pixel(square)
        inside = np.all(uv >= 0) and np.all(uv[:, 0] <= frame.cols) and np.all(uv[:, 1] <= frame.rows)
        if inside:
            covered = polygon_mask(frame, square)
            if np.any(covered) and clearance[covered].min() >= START_CLEARANCE:
                return square
        half -= frame.resolution
    return None


def largest_open_spot(frame: PixelFrame, clearance: np.ndarray, region: np.ndarray) -> np.ndarray | None:
    """World centre of the region's pixel farthest from every obstacle (the first in raster order
    among equals); None when no pixel of it is START_CLEARANCE clear."""
    masked = np.where(region, clearance, -1.0)
    row, col = np.unravel_index(int(np.argmax(masked)), masked.shape)
    if masked[row, col] < START_CLEARANCE:
        return None
    return frame.to_world(np.array([col + 0.5, row + 0.5]))
