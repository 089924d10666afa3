"""A roadmap for any map, built on a raster of its free space (thin walls, thick walls,
furniture; doorways marked or not).

Group 2 placed nodes by hand. A map of a later year has hundreds of wall faces drawn as
the outlines of thick walls, pillars and table legs, so the built roadmap works on the
clearance field of the map instead of on its faces:

- `ClearanceMap`: every face rasterised (`emc.free_space`), OpenCV's distance transform
  gives each cell's distance to the nearest face, and the cells a robot can reach from the
  start area (a flood over cells at least `door_clearance` clear) are the robot's region.
- nodes: the fixed ones (both sides of every doorway, each cabinet's visit spot, the start
  area's centre), then `open_nodes`: the most open cell of every `spread_spacing` block
  that keeps `clearance` (rooms and hallways), then `narrow_nodes`: the narrowest ridge cell
  (a local maximum of clearance across a passage) of every `thin_distance` block whose
  clearance lies between `door_clearance` and `clearance` (doorways and gaps between
  furniture too narrow for a full-clearance node, which is where a grid misses the way);
- links: pairs within `max_link_length` whose straight segment keeps the clearance on the
  raster (`raster_links_clear`), with the same rule near an end that stands closer than
  that to something as `roadmap.links_keep_clearance`; a link to or from a narrow node
  need only keep `door_clearance` (driven facing through, PICO needs its half-width).

Cost: the raster is (W / resolution) x (H / resolution) cells, the distance transform and
the flood linear in it; the links cost their length in samples, about (nodes x links per
node x max_link_length / resolution). Nothing here grows with the number of wall faces
but the rasterising, so a 30 m x 15 m map with 1,000 faces builds as fast as one with 100.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from emc.free_space import Grid, clearance, grid_over, rasterise, reachable, touches_border

SAMPLE_STEP = 0.5      # cells between samples along a link
RIDGE_SLACK = 1e-4     # m: a ridge cell is at least this close to as clear as its neighbours across
_CHUNK = 400_000       # link samples evaluated at once (bounds the temporary arrays)


@dataclass(frozen=True, eq=False)
class ClearanceMap:
    grid: Grid
    clear: np.ndarray          # (rows, columns) float32 metres to the nearest face
    region: np.ndarray         # (rows, columns) bool: where the robot can be

    def at(self, points: np.ndarray) -> np.ndarray:
        """(N,) clearance at points (nearest cell); 0 off the grid."""
        return self.grid.sample(self.clear, points, 0.0)

    def in_region(self, points: np.ndarray) -> np.ndarray:
        return self.grid.sample(self.region, points, False)


def clearance_map(obstacles: np.ndarray, seeds: list[np.ndarray], resolution: float,
                  reach_clearance: float) -> ClearanceMap:
    """The clearance field of obstacle faces (S, 2, 2) and the robot's region: the cells at
    least `reach_clearance` clear, 4-connected to a seed polygon or point ((k, 2) each). With
    no seed, every enclosed component (one not touching the grid's border)."""
    pts = [np.asarray(obstacles, dtype=float).reshape(-1, 2)] + [np.asarray(s, float).reshape(-1, 2) for s in seeds]
    grid = grid_over(np.concatenate(pts), resolution, reach_clearance + 2 * resolution)
    clear = clearance(grid, rasterise(grid, obstacles))
    open_cells = clear >= reach_clearance
    if seeds:
        mask = np.zeros(grid.shape, dtype=bool)
        for s in seeds:
            s = np.asarray(s, dtype=float).reshape(-1, 2)
            if len(s) >= 3:
                mask |= grid.polygon_mask(s)
            i, j, ok = grid.cells(s)
            mask[i[ok], j[ok]] = True
        region = reachable(open_cells, mask)
    else:
        labels, count = ndimage.label(open_cells)
        border = np.unique(np.concatenate((labels[0], labels[-1], labels[:, 0], labels[:, -1])))
        keep = np.setdiff1d(np.arange(1, count + 1), border)
        region = np.isin(labels, keep)
    if seeds and touches_border(region):    # a map open at a side: keep what the walls enclose
        region &= ~reachable(open_cells, _border_mask(grid.shape))
    return ClearanceMap(grid, clear, region)


def _border_mask(shape: tuple[int, int]) -> np.ndarray:
    m = np.zeros(shape, dtype=bool)
    m[0], m[-1], m[:, 0], m[:, -1] = True, True, True, True
    return m


def _block_pick(cmap: ClearanceMap, cells: np.ndarray, block: float, narrowest: bool) -> np.ndarray:
    """(K, 2) map points: of the candidate cells (bool mask), per block of `block` metres,
    the most open one (or the narrowest)."""
    rows, cols = np.nonzero(cells)
    if len(rows) == 0:
        return np.zeros((0, 2))
    per = max(1, int(round(block / cmap.grid.resolution)))
    key = (rows // per) * (cmap.grid.shape[1] // per + 1) + cols // per
    value = cmap.clear[rows, cols]
    order = np.lexsort((value if narrowest else -value, key))
    first = order[np.r_[True, key[order][1:] != key[order][:-1]]]
    return cmap.grid.centres(rows[first], cols[first])


def open_nodes(cmap: ClearanceMap, spacing: float, clearance_m: float) -> np.ndarray:
    """The most open cell of every `spacing` block that keeps `clearance_m` (K, 2)."""
    return _block_pick(cmap, cmap.region & (cmap.clear >= clearance_m), spacing, narrowest=False)


def ridge(clear: np.ndarray) -> np.ndarray:
    """(rows, columns) bool: cells at least as clear as both neighbours along some axis or
    diagonal: the middle of every passage (a discrete medial axis)."""
    c = np.pad(clear, 1, mode="edge")
    mid = c[1:-1, 1:-1] + RIDGE_SLACK
    out = np.zeros(clear.shape, dtype=bool)
    for (a, b), (p, q) in (((0, 1), (2, 1)), ((1, 0), (1, 2)), ((0, 0), (2, 2)), ((0, 2), (2, 0))):
        na = c[a:a + clear.shape[0], b:b + clear.shape[1]]
        nb = c[p:p + clear.shape[0], q:q + clear.shape[1]]
        out |= (mid >= na) & (mid >= nb)
    return out


def narrow_nodes(cmap: ClearanceMap, spacing: float, low: float, high: float) -> np.ndarray:
    """The narrowest ridge cell of every `spacing` block whose clearance is in [low, high):
    a node in every doorway and gap too narrow for a full-clearance node (K, 2)."""
    c = cmap.clear
    cells = cmap.region & (c >= low) & (c < high) & ridge(c)
    return _block_pick(cmap, cells, spacing, narrowest=True)


# m -> np.linspace(0, 1, m), read-only: the links' sample fractions (m is bounded by the longest link's samples)
_UNIT_STEPS: dict[int, np.ndarray] = {}


def _unit_steps(m: int) -> np.ndarray:
    """np.linspace(0.0, 1.0, m), made once per m (its Python wrapper costs more than the
    multiplications along a few dozen links)."""
    steps = _UNIT_STEPS.get(m)
    if steps is None:
        steps = np.linspace(0.0, 1.0, m)
        steps.setflags(write=False)
        _UNIT_STEPS[m] = steps
    return steps


def link_samples(a: np.ndarray, b: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """(E,) lengths of the links a[k]-b[k] ((E, 2) each) and (E,) how many samples
    `raster_links_clear` takes along each: those of its chunk (links of similar sample
    counts, taken together up to _CHUNK samples) are all sampled as often as its longest."""
    ab = np.asarray(b, dtype=float).reshape(-1, 2) - np.asarray(a, dtype=float).reshape(-1, 2)
    length = np.sqrt(np.add.reduce(ab * ab, axis=1))   # np.linalg.norm's own sum, without its wrapper
    count = np.maximum(2, np.ceil(length / (SAMPLE_STEP * resolution)).astype(int) + 1)
    samples = np.empty(len(count), dtype=int)
    order = np.argsort(count, kind="stable")
    sorted_count = count[order].tolist()   # plain ints for the chunking loop
    start, n = 0, len(count)
    while start < n:
        stop = start + 1
        while stop < n and sorted_count[stop] * (stop - start + 1) <= _CHUNK:
            stop += 1
        samples[order[start:stop]] = max(sorted_count[start:stop])
        start = stop
    return length, samples


def raster_links_clear(cmap: ClearanceMap, a: np.ndarray, b: np.ndarray, need: np.ndarray,
                       near: float, end_a: np.ndarray, end_b: np.ndarray,
                       samples: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """(E,) bool: segment a[k]-b[k] keeps clearance need[k] at every sample on the raster,
    except within `near` of an end whose own clearance end_* is less, where it need only
    keep that (a link may come straight at a cabinet's node, not skim along its front).
    `samples`: `link_samples` of these links, if the caller has them (a link's answer
    depends on its own data and its sample count only: a caller may ask for a few links
    of a longer list with their counts in that list)."""
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    n = len(a)
    ok = np.ones(n, dtype=bool)
    if n == 0:
        return ok
    res = cmap.grid.resolution
    length, count = link_samples(a, b, res) if samples is None else samples
    h, w = cmap.clear.shape
    flat_clear = cmap.clear.ravel()
    counts = count.tolist()
    for m in sorted(set(counts)):   # the links sampled m times: one rectangular array, in pieces of _CHUNK
        same = np.flatnonzero(count == m)
        per_piece = max(1, _CHUNK // m)
        for first in range(0, len(same), per_piece):
            idx = same[first:first + per_piece]
            t = _unit_steps(m)[None, :]                                        # (1, M)
            px = a[idx, 0:1] + t * (b[idx, 0:1] - a[idx, 0:1])
            py = a[idx, 1:2] + t * (b[idx, 1:2] - a[idx, 1:2])
            j = np.rint((px - cmap.grid.origin[0]) / res).astype(np.intp)
            i = np.rint((py - cmap.grid.origin[1]) / res).astype(np.intp)
            inside = (i >= 0) & (i < h) & (j >= 0) & (j < w)
            got = np.where(inside, flat_clear[np.where(inside, i * w + j, 0)], 0.0)
            along = t * length[idx, None]                                      # metres from a
            head = along < near
            tail = along > length[idx, None] - near
            need_k = need[idx, None]                   # (K, 1): broadcast by the first np.where
            req = np.where(head, np.minimum(need_k, end_a[idx, None]), need_k)
            req = np.where(tail, np.minimum(req, end_b[idx, None]), req)
            ok[idx] = np.all(got >= req - 0.5 * math.sqrt(2) * res, axis=1)
    return ok


def candidate_links(nodes: np.ndarray, max_length: float) -> np.ndarray:
    """(L, 2) index pairs i < j of nodes at most max_length apart (a k-d tree), in
    lexicographic order (the tree's own order depends on its build)."""
    if len(nodes) < 2:
        return np.zeros((0, 2), dtype=int)
    pairs = np.sort(cKDTree(nodes).query_pairs(max_length, output_type="ndarray").astype(int).reshape(-1, 2), axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
