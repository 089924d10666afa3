"""The distance field of the map, which localisation reads (emc/perceptor/localize.py): the
distance from every grid node to the nearest wall or cabinet edge, rasterised and
`cv2.distanceTransform`ed, exact within a band around the walls; and, cached per field, which
of its nodes are wall material and which are inside the map (`_regions`)."""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

OUTSIDE = 1.0e3  # m: what a lookup outside the grid reads ("far from any wall")


# ---------------------------------------------------------------------------------------------
# The distance field
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class DistanceField:
    """Distance (m) from every grid node to the nearest map wall or cabinet edge.

    Node (row i, column j) is the map point (origin[0] + j * resolution, origin[1] + i *
    resolution): rows run along y, columns along x. Lookups interpolate bilinearly between
    the four nodes around a point; outside the grid they read `OUTSIDE` (gradient zero).
    """
    origin: tuple[float, float]
    resolution: float
    distance: np.ndarray  # (H, W) float32
    segments: np.ndarray | None = None  # (S, 2, 2) the segments it was built from: global_fit
                                        # ray casts them to spot points seen through a wall

    def __post_init__(self):
        # per-field constants of every lookup, made once (each costs a numpy call a lookup)
        h, w = self.distance.shape
        object.__setattr__(self, "_origin", np.array(self.origin, dtype=float))
        object.__setattr__(self, "_flat", self.distance.ravel())
        object.__setattr__(self, "_corner_offsets", np.array((0, 1, w, w + 1)))   # d00, d01, d10, d11
        object.__setattr__(self, "_last_cell", np.array((w - 2.0, h - 2.0)))     # the last cell's corner (j, i)
        object.__setattr__(self, "_cell_end", np.array((w - 1.0, h - 1.0)))      # where the last cell ends
        object.__setattr__(self, "_node_end", np.array((float(w), float(h))))     # one past the last node

    def _grid(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) grid coordinates (u along x, v along y, in cells) of map points (N, 2)."""
        return (np.asarray(points, dtype=float).reshape(-1, 2) - self._origin) / self.resolution

    def _corners(self, uv: np.ndarray):
        """The four nodes around each point at grid coordinates uv (N, 2) and where in that
        cell it lies: the corner distances d00, d01, d10, d11, the fractions fu (along x)
        and fv (along y), and whether the point is on the grid. Both axes at once: the
        calls cost more than the points."""
        on_grid = (uv >= 0.0) & (uv < self._cell_end)
        inside = on_grid[:, 0] & on_grid[:, 1]
        # non-finite points read OUTSIDE below; any cell will do for them meanwhile (fmax and
        # fmin drop a NaN; finite coordinates get the cell np.clip would give them)
        cell = np.fmin(np.fmax(uv, 0.0), self._last_cell).astype(np.intp)
        corners = self._flat[(cell[:, 1] * self.distance.shape[1] + cell[:, 0])[:, None] + self._corner_offsets]
        fraction = uv - cell
        return corners[:, 0], corners[:, 1], corners[:, 2], corners[:, 3], fraction[:, 0], fraction[:, 1], inside

    def _sample(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bilinear distance (N,) and its gradient (N, 2) at map points (N, 2)."""
        return self._sample_grid(self._grid(points))

    def _sample_grid(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`_sample` at grid coordinates (N, 2) (`_grid`)."""
        d00, d01, d10, d11, fu, fv, inside = self._corners(uv)
        along_top, along_bottom = d01 - d00, d11 - d10
        top = d00 + fu * along_top          # along x at row i0
        bottom = d10 + fu * along_bottom    # along x at row i0 + 1
        across = bottom - top
        grad = np.empty((len(fu), 2))
        grad[:, 0] = ((1.0 - fv) * along_top + fv * along_bottom) / self.resolution
        grad[:, 1] = across / self.resolution
        dist = top + fv * across
        if not inside.all():
            dist[~inside] = OUTSIDE
            grad[~inside] = 0.0
        return dist, grad

    def lookup(self, points: np.ndarray) -> np.ndarray:
        """(N,) distance at map points (N, 2), bilinear; outside the grid: `OUTSIDE`. The same
        numbers as `_sample`'s, without the gradient."""
        d00, d01, d10, d11, fu, fv, inside = self._corners(self._grid(points))
        top = d00 + fu * (d01 - d00)
        dist = top + fv * (d10 + fu * (d11 - d10) - top)
        if not inside.all():
            dist[~inside] = OUTSIDE
        return dist

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) d distance / d (x, y) of the bilinear interpolant (zero outside the grid)."""
        return self._sample(points)[1]


def _segment_distance(px: np.ndarray, py: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points (arrays of any shape) to the segment ab."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    length2 = ex * ex + ey * ey
    t = np.clip(((px - a[0]) * ex + (py - a[1]) * ey) / length2, 0.0, 1.0)
    return np.hypot(px - a[0] - t * ex, py - a[1] - t * ey)


def build_distance_field(segments: np.ndarray, resolution: float, margin: float) -> DistanceField:
    """The distance field of segments (S, 2, 2) over their bounds plus `margin`.

    The segments are rasterised (cv2.line with sub-pixel end points) onto a grid whose
    origin is a multiple of `resolution` (walls on round coordinates then fall on nodes),
    and `cv2.distanceTransform` (L2, precise) gives the distance to the nearest wall
    pixel. Rasterising rounds a wall to the nearest node, up to half a cell; within a band
    of a few cells around the walls, where the fit and the alignment read the field, the
    exact point-to-segment distance replaces it.
    """
    segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    if len(segs) == 0:
        raise ValueError("build_distance_field: no segments")
    if not resolution > 0:
        raise ValueError(f"build_distance_field: resolution must be positive, got {resolution}")
    flat = segs.reshape(-1, 2)
    origin = np.floor((flat.min(axis=0) - margin) / resolution) * resolution
    top = flat.max(axis=0) + margin
    w, h = (np.ceil((top - origin) / resolution).astype(int) + 1)
    grid = np.full((h, w), 255, dtype=np.uint8)
    shift = 8
    cells = np.round((segs - origin) / resolution * (1 << shift)).astype(np.int64)
    for (x1, y1), (x2, y2) in cells:
        cv2.line(grid, (int(x1), int(y1)), (int(x2), int(y2)), 0, thickness=1, lineType=cv2.LINE_8,
                 shift=shift)
    dist = cv2.distanceTransform(grid, cv2.DIST_L2, cv2.DIST_MASK_PRECISE).astype(np.float64) * resolution

    # exact near the walls: each segment against the nodes of its bounding box plus the band
    band = max(0.1, 4.0 * resolution)
    exact = np.full((h, w), np.inf)
    reach = int(math.ceil(band / resolution)) + 1
    for a, b in segs:
        lo = np.floor((np.minimum(a, b) - origin) / resolution).astype(int) - reach
        hi = np.ceil((np.maximum(a, b) - origin) / resolution).astype(int) + reach + 1
        j0, i0 = max(lo[0], 0), max(lo[1], 0)
        j1, i1 = min(hi[0], w), min(hi[1], h)
        if j0 >= j1 or i0 >= i1:
            continue
        xs = origin[0] + np.arange(j0, j1) * resolution
        ys = origin[1] + np.arange(i0, i1) * resolution
        d = _segment_distance(xs[None, :], ys[:, None], a, b)
        np.minimum(exact[i0:i1, j0:j1], d, out=exact[i0:i1, j0:j1])
    near = exact < band
    dist[near] = exact[near]
    return DistanceField((float(origin[0]), float(origin[1])), float(resolution), dist.astype(np.float32),
                         segs.copy())


def map_segments(gmap) -> np.ndarray:
    """(S, 2, 2): the map's wall faces and every cabinet's outline. Doorways are left open:
    a door may be shut, but points on it are then rejected as not on the map."""
    return gmap.solid_faces()


_REGIONS: "weakref.WeakKeyDictionary[DistanceField, tuple[float, np.ndarray, np.ndarray]]" = \
    weakref.WeakKeyDictionary()


def _regions(field: DistanceField, open_clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """(material, inside), (H, W) bool each, computed once per field.

    The nodes off the walls fall into 4-connected regions (rasterised walls are 8-connected
    lines, which 4-connected regions cannot cross). An enclosed region no point of which is
    `open_clearance` from its walls is material, the inside of a thick wall or a cabinet,
    where no beam can go. `inside`: the other enclosed regions, where the robot may be. If
    there are any, the walls form a closed outline and all outside it (connected to the
    grid's border) is material too; if not (an outline with a gap), the robot may be at any
    open node and only the enclosed thin regions are material."""
    cached = _REGIONS.get(field)
    if cached is not None and cached[0] == open_clearance:
        return cached[1], cached[2]
    off = field.distance > 0.6 * field.resolution
    labels, count = ndimage.label(off)
    border = np.unique(np.concatenate((labels[0], labels[-1], labels[:, 0], labels[:, -1])))
    # a region is material when its widest point is narrower than open_clearance: when none of
    # its nodes is that far from a wall (the regions holding such a node, found at once; a
    # per-region maximum by np.maximum.at takes ten times as long on a hospital's grid)
    wide = np.zeros(count + 1, dtype=bool)
    wide[labels[field.distance >= open_clearance]] = True   # (a NaN node is no region's: not > 0.6 res)
    kind_material = ~wide
    kind_material[0] = False
    kind_material[border] = False
    kind_inside = ~kind_material
    kind_inside[0] = False
    kind_inside[border] = False
    if kind_inside.any():  # a closed outline: no beam from inside ever gets out
        kind_material[border] = True
        kind_material[0] = False
    material = kind_material[labels]
    inside = kind_inside[labels]
    if not inside.any():
        inside = off & ~material
    material.setflags(write=False)
    inside.setflags(write=False)
    _REGIONS[field] = (open_clearance, material, inside)
    return material, inside


def _cells(field: DistanceField, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat index of the nearest grid node of each point (N, 2), and whether it is on the grid."""
    return _cells_grid(field, field._grid(points))


def _cells_grid(field: DistanceField, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`_cells` at grid coordinates (N, 2) (`DistanceField._grid`), both axes at once."""
    node = np.rint(uv)
    on_grid = (node >= 0) & (node < field._node_end)
    ok = on_grid[:, 0] & on_grid[:, 1]
    return np.where(ok, node[:, 1] * field.distance.shape[1] + node[:, 0], 0).astype(np.intp), ok


def _in_mask(field: DistanceField, mask: np.ndarray, points: np.ndarray) -> np.ndarray:
    return _in_mask_grid(field, mask, field._grid(points))


def _in_mask_grid(field: DistanceField, mask: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Whether the nearest node of each point at grid coordinates uv (N, 2) is in `mask` (H, W)."""
    flat, ok = _cells_grid(field, uv)
    return ok & mask.ravel()[flat]
