"""The outline of a union of grid cells, traced as closed polygons.

The hospital generator draws its thick walls (and the rectilinear furniture standing
against them) as solid cells of a grid; the world file wants their union as wall faces.
`trace_outlines` returns the boundary of the solid cells as closed loops of grid corners,
so that walls meeting in a T-junction or a box pushed against a wall leave no internal
faces: every face separates solid from free.

Conventions: `solid[iy, ix]` is the cell [ix, ix + 1] x [iy, iy + 1] (y up, no image flip).
Each loop keeps the solid on its left (outer outlines counter-clockwise, the outlines of
holes clockwise), and consecutive faces always turn: a face is a maximal straight run of
cell edges. Where two solid cells touch only at a corner (a pinch), the loop turns left
there, so each of the two blocks keeps its own simple outline.
"""
from __future__ import annotations

import numpy as np


def _runs(flags: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Maximal runs of True along axis 1 of a 2-D bool array: (line, first, end) with the
    run covering [first, end) of its line."""
    padded = np.zeros((flags.shape[0], flags.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = flags
    step = np.diff(padded, axis=1)
    line, first = np.nonzero(step == 1)
    _, end = np.nonzero(step == -1)   # row-major order pairs every end with its start
    return line, first, end


def boundary_faces(solid: np.ndarray) -> np.ndarray:
    """(F, 2, 2) int: every face of the cells' outline, directed with the solid on its left,
    [[x0, y0], [x1, y1]] in grid corners."""
    solid = np.asarray(solid, dtype=bool)
    rows, cols = solid.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = solid
    # Horizontal edges on line y = j (between cell rows j - 1 and j), x from i to i + 1.
    above, below = pad[1:, 1:-1], pad[:-1, 1:-1]
    # Vertical edges on line x = i (between cell columns i - 1 and i), y from j to j + 1,
    # arranged with x as the first axis so that runs go along y.
    left, right = pad[1:-1, :-1].T, pad[1:-1, 1:].T
    faces = []
    j, a, b = _runs(above & ~below)       # solid above: walk +x
    faces.append(np.stack([np.stack([a, j], 1), np.stack([b, j], 1)], 1))
    j, a, b = _runs(below & ~above)       # solid below: walk -x
    faces.append(np.stack([np.stack([b, j], 1), np.stack([a, j], 1)], 1))
    i, a, b = _runs(left & ~right)        # solid on the left (-x side): walk +y
    faces.append(np.stack([np.stack([i, a], 1), np.stack([i, b], 1)], 1))
    i, a, b = _runs(right & ~left)        # solid on the right: walk -y
    faces.append(np.stack([np.stack([i, b], 1), np.stack([i, a], 1)], 1))
    return np.concatenate(faces).astype(np.int64)


def trace_outlines(solid: np.ndarray) -> list[np.ndarray]:
    """The outline of the solid cells as closed loops, each a (k, 2) int array of grid
    corners in order (the last corner joins the first): one loop per outline or hole."""
    faces = boundary_faces(solid)
    starts: dict[tuple[int, int], list[int]] = {}
    for k, (x, y) in enumerate(faces[:, 0].tolist()):
        starts.setdefault((x, y), []).append(k)
    direction = np.sign(faces[:, 1] - faces[:, 0])
    used = np.zeros(len(faces), dtype=bool)
    loops = []
    for first in range(len(faces)):
        if used[first]:
            continue
        loop, k = [], first
        while not used[k]:
            used[k] = True
            loop.append(faces[k, 0])
            candidates = [c for c in starts[tuple(faces[k, 1].tolist())] if not used[c]]
            if not candidates:
                break
            if len(candidates) > 1:   # a pinch: take the left turn
                dx, dy = direction[k]
                candidates.sort(key=lambda c: -(dx * direction[c][1] - dy * direction[c][0]))
            k = candidates[0]
        loops.append(np.array(loop, dtype=np.int64))
    return loops
