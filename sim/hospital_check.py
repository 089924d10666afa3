"""Is a hospital world solvable? A raster check of a world dict (walls as closed outlines,
sim/heightmap.py), run by the generator on every world it draws.

On a RESOLUTION raster of the walls (furniture included), cabinets, scenario objects and
every shut doorway (its gap across the whole wall thickness), cv2.distanceTransform gives
each free cell's distance to the nearest blocked cell. A disc of `radius` fits at a cell
when that distance is at least radius + half a cell (the blocked cell's edge is half a
cell nearer than its centre). The cells where it fits, flooded from the start (4-connected,
the cautious choice), are the places the disc can reach. The world is solvable when:

- the disc fits at the start and its region stays inside the walls (never reaches the
  raster's border, MARGIN beyond the walls' bounding box);
- the region reaches into every cabinet's visit square: some centre in the square. (The
  square's own centre is only 0.2 m from the cabinet's front, nearer than a 0.25 m disc
  can come; PICO, facing the cabinet, needs 0.1 m there, and the square is checked free.)
  Every visit square holds no blocked cell;
- no place where the disc fits is cut off from the start: every room's floor is one.

By default the doorways in scenario.closed_doors are shut and all others open (request
doors are opened by the robot); DISC_RADIUS is the stack's planner clearance rounded down.
"""
from __future__ import annotations

import cv2
import numpy as np

from sim.heightmap import (Grid, cabinet_segments, check_closed_outlines, door_gap, index_segments,
                           scenario_doors)

RESOLUTION = 0.025                 # m per cell
DISC_RADIUS = 0.25                 # m: the planner keeps 0.27 m on its links
MARGIN = 0.5                       # m of raster beyond the walls' bounding box


def visit_square(world: dict, k: int) -> np.ndarray:
    """(4, 2): cabinet k's visit square, on its front (first segment), away from the cabinet
    (outside found from the cabinet's winding, as emc.global_map does)."""
    segs = cabinet_segments(world)[k]
    poly = segs[:, 0]
    p0, p1 = segs[0]
    d = p1 - p0
    right = np.array([d[1], -d[0]])
    x, y = poly[:, 0], poly[:, 1]
    ccw = np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) > 0
    out = right if ccw else -right
    return np.array([p0, p1, p1 + out, p0 + out])


def blocked_cells(world: dict, grid: Grid, open_doors) -> np.ndarray:
    """(rows, cols) bool: walls, cabinets, scenario objects and every doorway not in open_doors."""
    check_closed_outlines(world)
    doors = index_segments(world, "doors")
    shut = [door_gap(doors[k]) for k in range(len(doors)) if k not in set(open_doors)]
    objects = [np.array(o["polygon"], dtype=float) for o in world.get("scenario", {}).get("objects", [])]
    blocked = grid.fill(index_segments(world, "walls"))
    return blocked | grid.fill_each(cabinet_segments(world)) | grid.fill_each(shut) | grid.fill_each(objects)


def solvability_problems(world: dict, radius: float = DISC_RADIUS, open_doors=None,
                         resolution: float = RESOLUTION) -> list[str]:
    """What keeps a disc of `radius` from doing the run, one line each (empty: solvable).
    `open_doors`: indices into doors counted open (default: every doorway not in
    scenario.closed_doors)."""
    closed, _ = scenario_doors(world)
    n_doors = len(world.get("doors", []))
    if open_doors is None:
        open_doors = [k for k in range(n_doors) if k not in closed]
    grid = Grid.around(world, resolution, MARGIN)
    blocked = blocked_cells(world, grid, open_doors)
    distance = cv2.distanceTransform((~blocked).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    fits = (distance >= radius / resolution + 0.5).astype(np.uint8)
    _, labels = cv2.connectedComponents(fits, connectivity=4)

    start = world.get("scenario", {}).get("start")
    if start is None:
        area = index_segments(world, "start_area")[:, 0]
        start = {"x": float(area[:, 0].mean()), "y": float(area[:, 1].mean())}
    iy, ix = grid.cell((start["x"], start["y"]))
    own = labels[iy, ix] if 0 <= iy < grid.rows and 0 <= ix < grid.cols else 0
    if own == 0:
        return [f"start ({start['x']:g}, {start['y']:g}): no room for a disc of {radius:g} m"]
    problems = []
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    if own in border:
        problems.append("the start's free region leaks out of the walls")
    reached = labels == own
    for k in range(len(world.get("cabinets", []))):
        square = grid.fill_each([visit_square(world, k)])
        if np.any(square & blocked):
            problems.append(f"cabinets[{k}]: visit square not free")
        if not np.any(square & reached):
            problems.append(f"cabinets[{k}]: visit square not reachable from the start by a disc of {radius:g} m")
    cut_off = (labels > 0) & ~reached & ~np.isin(labels, border)
    if np.any(cut_off):
        cy, cx = np.argwhere(cut_off)[0]
        x, y = grid.centre(cy, cx)
        problems.append(f"floor at ({x:.2f}, {y:.2f}) cut off from the start "
                        f"({int(cut_off.sum())} cells where a disc of {radius:g} m fits)")
    return problems
