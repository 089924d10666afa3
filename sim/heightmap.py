"""World dicts as rasters: the course simulator's heightmap form, and the solid cells the
hospital generator's checks flood.

Walls are taken as closed outlines (thick walls, as the hospital generator draws them): a
cell is solid when its centre lies inside an odd number of outlines (even-odd), so a
room's floor (a hole in the wall block) is free and a plant standing in it is solid again.
A wall file of open lines (the 2019 map's thin walls) has no inside; it is refused here.

The heightmap follows shared/reference/course_maps/README.md exactly: pixel (col, row) is
at world ((col - 1) * res, (rows - row - 1) * res), read here as the pixel's cell being
the square [X, X + res] x [Y, Y + res] from that point. The bottom-left pixel's cell then
starts at (-res, 0), which is what a map_server YAML's `origin` names (the lower-left
corner of the lower-left pixel), so the YAML written beside the image says
origin [-res, 0.0, 0.0] and both conventions put every pixel at the same place. With
coordinates on a 0.05 m grid and res dividing 0.05, every cell is wholly inside or wholly
outside every axis-aligned wall: the raster of such a map is exact.
"""
from __future__ import annotations

import math

import numpy as np

RESOLUTION = 0.025                 # m per pixel, the course's heightmaps
MARGIN = 0.5                       # m of white right of and above the map
WALL_THICKNESS = 0.2               # m: a doorway's gap is this deep, its segment in the middle
BLACK, GREY, WHITE = 0, 127, 255
MAP_SERVER = {"negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
CLOSE = 1e-9                       # m: points closer than this are one point


def world_points(world: dict) -> np.ndarray:
    return np.array([[p["x"], p["y"]] for p in world["points"]], dtype=float).reshape(-1, 2)


def index_segments(world: dict, key: str) -> np.ndarray:
    """(S, 2, 2) world coordinates of a list of [i, j] pairs (`walls`, `doors`)."""
    pairs = np.array(world.get(key, []), dtype=int).reshape(-1, 2)
    return world_points(world)[pairs].reshape(-1, 2, 2)


def polygon_segments(poly: np.ndarray) -> np.ndarray:
    poly = np.asarray(poly, dtype=float)
    return np.stack([poly, np.roll(poly, -1, axis=0)], axis=1)


def cabinet_segments(world: dict) -> list[np.ndarray]:
    pts = world_points(world)
    return [pts[np.array(c, dtype=int)].reshape(-1, 2, 2) for c in world.get("cabinets", [])]


def check_closed_outlines(world: dict) -> None:
    """ValueError naming a wall whose end no other wall continues: the walls are not closed outlines."""
    segs = index_segments(world, "walls")
    ends = segs.reshape(-1, 2)
    keys = np.round(ends / CLOSE).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    odd = np.flatnonzero(counts[inverse.ravel()] % 2)
    if len(odd):
        k = int(odd[0] // 2)
        x, y = ends[odd[0]]
        raise ValueError(f"walls[{k}]: its end ({x:g}, {y:g}) is not continued by another wall; "
                         f"a raster needs the walls drawn as closed outlines")


def door_gap(segment: np.ndarray, thickness: float = WALL_THICKNESS) -> np.ndarray:
    """(4, 2): a doorway's gap, its segment swept half the wall's thickness to each side."""
    a, b = np.asarray(segment, dtype=float)
    d = (b - a) / np.linalg.norm(b - a)
    n = np.array([-d[1], d[0]]) * thickness / 2
    return np.array([a - n, b - n, b + n, a + n])


class Grid:
    """A raster: `cols` x `rows` cells of `res`, cell (iy, ix) the square from
    (x0 + ix * res, y0 + iy * res); arrays are [iy, ix] with y up (no image flip)."""

    def __init__(self, x0: float, y0: float, res: float, rows: int, cols: int):
        self.x0, self.y0, self.res, self.rows, self.cols = x0, y0, res, rows, cols

    @classmethod
    def around(cls, world: dict, res: float, margin: float) -> "Grid":
        pts = world_points(world)
        lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
        lo = np.floor(lo / res) * res
        cols, rows = (int(v) for v in np.ceil((hi - lo) / res - 1e-9))
        return cls(float(lo[0]), float(lo[1]), res, rows, cols)

    def cell(self, xy) -> tuple[int, int]:
        """(iy, ix) of the cell holding world point xy."""
        return (int(math.floor((xy[1] - self.y0) / self.res)), int(math.floor((xy[0] - self.x0) / self.res)))

    def centre(self, iy, ix) -> np.ndarray:
        return np.stack([self.x0 + (np.asarray(ix) + 0.5) * self.res, self.y0 + (np.asarray(iy) + 0.5) * self.res], -1)

    def fill(self, segments: np.ndarray) -> np.ndarray:
        """(rows, cols) bool: cells whose centre an even-odd count of the closed loops
        `segments` (S, 2, 2) encloses."""
        segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
        mask = np.zeros((self.rows, self.cols), dtype=bool)
        if len(segs) == 0:
            return mask
        # only the loops' bounding box can be inside them: fill that window
        lo, hi = segs.reshape(-1, 2).min(axis=0), segs.reshape(-1, 2).max(axis=0)
        c0, r0 = (max(int(v), 0) for v in np.floor((lo - (self.x0, self.y0)) / self.res))
        c1, r1 = np.ceil((hi - (self.x0, self.y0)) / self.res).astype(int) + 1
        c1, r1 = min(int(c1), self.cols), min(int(r1), self.rows)
        if c0 >= c1 or r0 >= r1:
            return mask
        window = Grid(self.x0 + c0 * self.res, self.y0 + r0 * self.res, self.res, r1 - r0, c1 - c0)
        mask[r0:r1, c0:c1] = window._fill_window(segs)
        return mask

    def _fill_window(self, segs: np.ndarray) -> np.ndarray:
        """Scanline crossings, all at once: each crossing toggles the parity from the first
        cell centre right of it (cells left of the grid are outside every loop)."""
        toggles = np.zeros((self.rows, self.cols + 1), dtype=np.int32)
        (x1, y1), (x2, y2) = segs[:, 0].T, segs[:, 1].T
        # cell-centre rows with lo <= yc < hi (half-open: a vertex is counted once)
        first = np.ceil((np.minimum(y1, y2) - self.y0) / self.res - 0.5).astype(np.int64)
        stop = np.ceil((np.maximum(y1, y2) - self.y0) / self.res - 0.5).astype(np.int64)
        first, stop = np.clip(first, 0, self.rows), np.clip(stop, 0, self.rows)
        count = np.maximum(stop - first, 0)
        seg = np.repeat(np.arange(len(segs)), count)
        iy = first[seg] + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
        yc = self.y0 + (iy + 0.5) * self.res
        x = x1[seg] + (yc - y1[seg]) * (x2[seg] - x1[seg]) / (y2[seg] - y1[seg])
        ix = np.clip(np.ceil((x - self.x0) / self.res - 0.5).astype(np.int64), 0, self.cols)
        np.add.at(toggles, (iy, ix), 1)
        return (np.cumsum(toggles, axis=1)[:, : self.cols] % 2).astype(bool)

    def fill_each(self, polygons) -> np.ndarray:
        """Cells inside any of the polygons (each filled on its own, so overlaps stay solid)."""
        mask = np.zeros((self.rows, self.cols), dtype=bool)
        for poly in polygons:
            mask |= self.fill(polygon_segments(poly) if np.asarray(poly).ndim == 2 else poly)
        return mask


def scenario_doors(world: dict) -> tuple[list[int], list[int]]:
    sc = world.get("scenario", {})
    return list(sc.get("closed_doors", [])), list(sc.get("request_doors", []))


def render_heightmap(world: dict, resolution: float = RESOLUTION, *,
                     image: str = "heightmap.png") -> tuple[np.ndarray, dict]:
    """The course simulator's heightmap of a world (uint8 rows x cols, top row first): walls,
    furniture, cabinets and closed doors BLACK, request doors' gaps (the whole wall
    thickness) GREY, the rest WHITE; MARGIN of white right and above. And its map_server
    YAML as a dict (`image` names the PNG). The world must lie at x, y >= 0 (the
    convention's image starts there); ValueError otherwise or for open walls."""
    if not (isinstance(resolution, (int, float)) and math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution must be a positive number of metres, got {resolution!r}")
    check_closed_outlines(world)
    pts = world_points(world)
    if pts.min() < 0:
        k = int(np.argmin(pts.min(axis=1)))
        raise ValueError(f"points[{k}] ({pts[k, 0]:g}, {pts[k, 1]:g}): the heightmap convention starts the "
                         f"image at (-res, 0), so a world must lie at x, y >= 0")
    top = pts.max(axis=0) + MARGIN
    cols = int(math.ceil(top[0] / resolution - 1e-9)) + 1
    rows = int(math.ceil(top[1] / resolution - 1e-9))
    grid = Grid(-resolution, 0.0, resolution, rows, cols)
    closed, requests = scenario_doors(world)
    doors = index_segments(world, "doors")
    solid = grid.fill(index_segments(world, "walls"))
    solid |= grid.fill_each(cabinet_segments(world))
    solid |= grid.fill_each([door_gap(doors[k]) for k in closed])
    grey = grid.fill_each([door_gap(doors[k]) for k in requests])
    img = np.full((rows, cols), WHITE, dtype=np.uint8)
    img[grey] = GREY
    img[solid] = BLACK
    meta = {"image": image, "resolution": float(resolution), "origin": [-float(resolution), 0.0, 0.0], **MAP_SERVER}
    return np.ascontiguousarray(img[::-1]), meta
