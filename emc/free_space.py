"""Free space by reachability on a raster of the walls: thin walls and thick ones alike.

A map may draw a wall as one line (the 2019 map) or as the closed outline of a solid block
(a 0.2 m wall, a pillar, a table leg: the course's later maps). Ray parity cannot tell the
inside of such an outline from a room, but a flood can: rasterise every face, keep the
cells farther than a disc's radius from any of them, and the free region of a place is
what a disc there can reach. The loader (`emc.global_map`) refuses maps on it, and the
roadmap (`emc.planner.roadmap`) places its nodes and checks its links on the same grid.

Pure numpy/OpenCV/scipy; nothing here knows the simulator.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

SUBPIXEL_BITS = 8      # cv2.line end points in 1/256 of a cell: walls land where they are
BORDER_CELLS = 2       # free cells kept round the walls' bounding box, so a leak can reach the edge


@dataclass(frozen=True, eq=False)
class Grid:
    """A raster over the map: cell (row i, column j) is centred at origin + (j, i) * resolution
    (rows along y, columns along x), as in `emc.perceptor.localize.DistanceField`."""
    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]          # (rows, columns)

    def cells(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row, column (int) of the cell nearest each point (N, 2), and whether it is on the grid."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        j = np.rint((pts[:, 0] - self.origin[0]) / self.resolution)
        i = np.rint((pts[:, 1] - self.origin[1]) / self.resolution)
        ok = np.isfinite(i) & np.isfinite(j) & (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
        return np.where(ok, i, 0).astype(np.intp), np.where(ok, j, 0).astype(np.intp), ok

    def centres(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """(N, 2) map points of cells."""
        return np.column_stack((self.origin[0] + np.asarray(cols) * self.resolution,
                                self.origin[1] + np.asarray(rows) * self.resolution))

    def sample(self, values: np.ndarray, points: np.ndarray, outside) -> np.ndarray:
        """values (rows, columns) at the cell nearest each point; `outside` off the grid."""
        i, j, ok = self.cells(points)
        return np.where(ok, values[i, j], outside)

    def polygon_mask(self, polygon: np.ndarray) -> np.ndarray:
        """(rows, columns) bool: the cells whose centres a polygon (k, 2) covers."""
        mask = np.zeros(self.shape, dtype=np.uint8)
        pix = np.round((np.asarray(polygon, dtype=float) - self.origin) / self.resolution * (1 << SUBPIXEL_BITS))
        cv2.fillPoly(mask, [pix.astype(np.int32).reshape(-1, 1, 2)], 1, lineType=cv2.LINE_8, shift=SUBPIXEL_BITS)
        return mask.astype(bool)


def grid_over(segments: np.ndarray, resolution: float, margin: float) -> Grid:
    """A grid over the segments' bounding box grown by `margin` (and two cells), its
    origin on a multiple of the resolution so walls on round coordinates fall on cells."""
    if not resolution > 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    flat = np.asarray(segments, dtype=float).reshape(-1, 2)
    pad = margin + BORDER_CELLS * resolution
    origin = np.floor((flat.min(axis=0) - pad) / resolution) * resolution
    top = flat.max(axis=0) + pad
    cols, rows = (np.ceil((top - origin) / resolution).astype(int) + 1)
    return Grid((float(origin[0]), float(origin[1])), float(resolution), (int(rows), int(cols)))


def rasterise(grid: Grid, segments: np.ndarray) -> np.ndarray:
    """(rows, columns) bool: the cells each segment (S, 2, 2) passes through (8-connected
    lines, which no 4-connected region can cross)."""
    img = np.zeros(grid.shape, dtype=np.uint8)
    segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    if len(segs):
        pix = np.round((segs - grid.origin) / grid.resolution * (1 << SUBPIXEL_BITS)).astype(np.int64)
        lines = pix.reshape(-1, 2, 1, 2).astype(np.int32)
        cv2.polylines(img, list(lines), False, 1, lineType=cv2.LINE_8, shift=SUBPIXEL_BITS)
    return img.astype(bool)


def clearance(grid: Grid, solid: np.ndarray) -> np.ndarray:
    """(rows, columns) float32: metres from each cell centre to the nearest solid cell
    (cv2.distanceTransform, L2 precise); solid cells read 0."""
    free = np.where(solid, 0, 255).astype(np.uint8)
    return cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * np.float32(grid.resolution)


def reachable(open_cells: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """(rows, columns) bool: the open cells 4-connected to an open seed cell."""
    labels, _ = ndimage.label(open_cells)
    hit = np.unique(labels[seeds & open_cells])
    hit = hit[hit > 0]
    return np.isin(labels, hit)


def touches_border(region: np.ndarray) -> bool:
    return bool(region[0].any() or region[-1].any() or region[:, 0].any() or region[:, -1].any())


@dataclass(frozen=True, eq=False)
class FreeRegion:
    """Where a disc of `radius` can go from a start area: `region` on `grid`."""
    grid: Grid
    region: np.ndarray            # (rows, columns) bool
    leaks: bool                   # the region reaches the grid's border: the walls do not enclose it

    def contains(self, points: np.ndarray) -> np.ndarray:
        return self.grid.sample(self.region, points, False)

    def meets(self, polygon: np.ndarray) -> bool:
        """Some cell of the region lies in the polygon (k, 2)."""
        return bool((self.region & self.grid.polygon_mask(polygon)).any())


def free_region(obstacles: np.ndarray, area: np.ndarray, radius: float, resolution: float) -> FreeRegion:
    """The free region of `area` (a polygon (k, 2)) among obstacle faces (S, 2, 2): the cells
    more than `radius` from every face, 4-connected to a cell of the area that is too.
    A point inside a thick wall's outline is reached by no flood from a room, and one
    outside all walls by none from inside them."""
    pts = np.concatenate((np.asarray(obstacles, dtype=float).reshape(-1, 2),
                          np.asarray(area, dtype=float).reshape(-1, 2)))
    grid = grid_over(pts, resolution, radius + math.sqrt(2) * resolution)
    solid = rasterise(grid, obstacles)
    # a cell is open when the nearest rasterised face is more than radius away: the inside
    # of a wall exactly twice the radius thick stays shut, a gap must be wider than the disc
    open_cells = clearance(grid, solid) > radius
    region = reachable(open_cells, grid.polygon_mask(area))
    return FreeRegion(grid, region, touches_border(region))
