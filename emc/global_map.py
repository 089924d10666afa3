"""The global map: the map keys of a world file, checked against the contract.

The top level of a world file is the EMC 2019 global-map format (`points`, `walls`,
`cabinets`, ...), so the course's own `finalmap_2019.json` loads unchanged. This is all the
robot may know; what only the simulator knows sits under `scenario` and is parsed by
`sim.scenario`, never here. See docs/world-format.md for the contract.

Every rejection is a `WorldFileError` whose message names the file, the key and the
index, e.g. ``maps/x.json: walls[3]: index 72 out of range (61 points)``.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any, NoReturn

import numpy as np

from emc.free_space import FreeRegion, free_region
from emc.geometry import Pose

CHALLENGES = ("escape", "hospital")
MAP_KEYS = ("points", "walls", "cabinets", "doors", "start_area", "start", "nodes", "nodelinks", "scenario")
FREE_RADIUS = 0.1        # m: the disc whose reach is the free region (half the footprint's short side)
FREE_RESOLUTION = 0.025  # m: the raster it is flooded on (the course's heightmap pixel)
MAX_COORDINATE = 1e4     # m: any coordinate beyond is a typo, not a building
MAX_EXTENT = 200.0       # m across, either way: the rasters of a bigger map would not fit in memory
                         # (the course's hospitals are 7-30 m)


class WorldFileError(ValueError):
    """A world file that breaks the contract; the message names the file, the key and the index."""


def frozen(a: np.ndarray) -> np.ndarray:
    """Maps are shared by every block: make accidental in-place edits fail loudly."""
    a.setflags(write=False)
    return a


# ---------------------------------------------------------------------------------------------
# What the robot may know
# ---------------------------------------------------------------------------------------------

# eq=False: the fields are numpy arrays, for which a generated __eq__ would be ambiguous.
@dataclass(frozen=True, eq=False)
class GlobalMap:
    points: np.ndarray                  # (N, 2) float
    walls: np.ndarray                   # (W, 2) int, index pairs into points
    cabinets: tuple[np.ndarray, ...]    # each (k, 2) int segments; the first one is the FRONT
    doors: np.ndarray                   # (D, 2) int; (0, 2) when absent
    start_area: np.ndarray | None       # (k, 2) float polygon vertices in order
    nodes: np.ndarray | None            # (n, 2) float
    nodelinks: np.ndarray | None        # (L, 2) int, index pairs into nodes

    def wall_segments(self) -> np.ndarray:
        """(W, 2, 2): [[x1, y1], [x2, y2]] per wall face."""
        return self.points[self.walls].reshape(-1, 2, 2)

    def door_segments(self) -> np.ndarray:
        return self.points[self.doors].reshape(-1, 2, 2)

    def cabinet_polygon(self, i: int) -> np.ndarray:
        """(k, 2) vertices in file order: the start point of each segment."""
        return self.points[self.cabinets[i][:, 0]]

    def cabinet_front(self, i: int) -> np.ndarray:
        return self.points[self.cabinets[i][0]]

    def cabinet_visit_square(self, i: int) -> np.ndarray:
        """(4, 2): the square on the front segment, on the side away from the cabinet.

        The outside is found from the polygon's winding (interior on the left of each edge
        of a counter-clockwise polygon), which holds for any simple cabinet shape.
        """
        p0, p1 = self.cabinet_front(i)
        d = p1 - p0
        right = np.array([d[1], -d[0]])  # right-hand normal, as long as the front
        out = right if signed_area(self.cabinet_polygon(i)) > 0 else -right
        return np.array([p0, p1, p1 + out, p0 + out])

    def solid_faces(self) -> np.ndarray:
        """(S, 2, 2) float: every static face of the map, the walls and each cabinet's edges
        (doorways are not: any may be open)."""
        parts = [self.wall_segments()] + [self.points[c].reshape(-1, 2, 2) for c in self.cabinets]
        return np.concatenate(parts).astype(float).reshape(-1, 2, 2)

    def bounds(self) -> tuple[float, float, float, float]:
        """xmin, ymin, xmax, ymax over all points."""
        lo, hi = self.points.min(axis=0), self.points.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


# ---------------------------------------------------------------------------------------------
# Geometry helpers
# ---------------------------------------------------------------------------------------------

def signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    a = cross.sum() / 2.0
    return np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6.0 * a)


def convex_contains(poly: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N,) bool: points (N, 2) inside or on the convex polygon (k, 2), either winding."""
    edges = np.roll(poly, -1, axis=0) - poly
    side = edges[None, :, 0] * (points[:, None, 1] - poly[None, :, 1]) \
        - edges[None, :, 1] * (points[:, None, 0] - poly[None, :, 0])
    return np.all(side >= -1e-12, axis=1) | np.all(side <= 1e-12, axis=1)


# ---------------------------------------------------------------------------------------------
# Reading and checking values; every failure names source, key and index
# ---------------------------------------------------------------------------------------------

class Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, message: str) -> NoReturn:
        raise WorldFileError(f"{self.source}: {where}: {message}")

    def number(self, value: Any, where: str, *, lo: float | None = None, hi: float | None = None,
               lo_open: bool = False) -> float:
        # bool is an int in Python but never a number in a world file
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"expected a number, got {value!r}")
        try:
            finite = math.isfinite(value)
        except OverflowError:   # an integer beyond any float
            finite = False
        if not finite:
            self.fail(where, f"expected a finite number, got {value!r}")
        if lo is not None and (value <= lo if lo_open else value < lo):
            self.fail(where, f"must be {'>' if lo_open else '>='} {lo:g}, got {value!r}")
        if hi is not None and value > hi:
            self.fail(where, f"must be <= {hi:g}, got {value!r}")
        return float(value)

    def index(self, value: Any, where: str, count: int, what: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(where, f"expected an integer index, got {value!r}")
        if not 0 <= value < count:
            self.fail(where, f"{what} {value} does not exist ({count} {what}s)")
        return value

    def items(self, value: Any, where: str, min_len: int = 0) -> list:
        if not isinstance(value, list):
            self.fail(where, f"expected a list, got {value!r}")
        if len(value) < min_len:
            self.fail(where, f"needs at least {min_len} entries, got {len(value)}")
        return value

    def object(self, value: Any, where: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()) -> dict:
        """A JSON object with only known keys ("_comment"-style keys are always allowed)."""
        if not isinstance(value, dict):
            self.fail(where, f"expected an object, got {value!r}")
        for key in value:
            if not key.startswith("_") and key not in allowed:
                self.fail(f"{where}.{key}", f"unknown key (known: {', '.join(allowed)})")
        for key in required:
            if key not in value:
                self.fail(where, f"missing key {key!r}")
        return value

    def xy_objects(self, value: Any, where: str) -> np.ndarray:
        """`points` / `nodes`: a list of {"x", "y"}; any other key is ignored."""
        out = []
        for k, p in enumerate(self.items(value, where, min_len=1)):
            if not isinstance(p, dict):
                self.fail(f"{where}[{k}]", f"expected an object with x and y, got {p!r}")
            for c in ("x", "y"):
                if c not in p:
                    self.fail(f"{where}[{k}]", f"missing key {c!r}")
            out.append([self.number(p[c], f"{where}[{k}].{c}", lo=-MAX_COORDINATE, hi=MAX_COORDINATE)
                        for c in ("x", "y")])
        return np.array(out, dtype=float).reshape(-1, 2)

    def xy(self, value: Any, where: str) -> list[float]:
        if not isinstance(value, list) or len(value) != 2:
            self.fail(where, f"expected [x, y], got {value!r}")
        return [self.number(value[0], f"{where}[0]", lo=-MAX_COORDINATE, hi=MAX_COORDINATE),
                self.number(value[1], f"{where}[1]", lo=-MAX_COORDINATE, hi=MAX_COORDINATE)]

    def xy_list(self, value: Any, where: str, min_len: int) -> np.ndarray:
        pts = [self.xy(p, f"{where}[{k}]") for k, p in enumerate(self.items(value, where, min_len))]
        return np.array(pts, dtype=float).reshape(-1, 2)

    def segments(self, value: Any, where: str, coords: np.ndarray, what: str = "points",
                 min_len: int = 0) -> np.ndarray:
        """A list of [i, j] index pairs into coords: in range and not zero-length."""
        out = []
        for k, seg in enumerate(self.items(value, where, min_len)):
            w = f"{where}[{k}]"
            if not isinstance(seg, list) or len(seg) != 2:
                self.fail(w, f"expected an index pair [i, j], got {seg!r}")
            for i in seg:
                if isinstance(i, bool) or not isinstance(i, int):
                    self.fail(w, f"expected an integer index, got {i!r}")
                if not 0 <= i < len(coords):
                    self.fail(w, f"index {i} out of range ({len(coords)} {what})")
            i, j = seg
            if np.array_equal(coords[i], coords[j]):
                self.fail(w, f"zero-length segment ({what} {i} and {j} are both at "
                             f"({coords[i][0]:g}, {coords[i][1]:g}))")
            out.append([i, j])
        return np.array(out, dtype=int).reshape(-1, 2)

    def closed_chain(self, value: Any, where: str, coords: np.ndarray) -> np.ndarray:
        """A closed polygon as segments: each one ends where the next one starts, the last at the first."""
        segs = self.segments(value, where, coords)
        if len(segs) < 3:
            self.fail(where, f"a closed polygon needs at least 3 segments, got {len(segs)}")
        for k in range(len(segs)):
            nxt = (k + 1) % len(segs)
            if segs[k, 1] != segs[nxt, 0]:
                self.fail(where, f"not closed (segment {k} ends at point {segs[k, 1]}, "
                                 f"segment {nxt} starts at {segs[nxt, 0]})")
        if abs(signed_area(coords[segs[:, 0]])) < 1e-12:
            self.fail(where, "encloses no area")
        return segs

    def convex_polygon(self, value: Any, where: str) -> np.ndarray:
        """At least 3 vertices, either winding, convex (a star's turns all agree too: check the total)."""
        poly = self.xy_list(value, where, min_len=3)
        edges = np.roll(poly, -1, axis=0) - poly
        if np.any(np.all(edges == 0, axis=1)):
            self.fail(where, "two consecutive vertices coincide")
        nxt = np.roll(edges, -1, axis=0)
        cross = edges[:, 0] * nxt[:, 1] - edges[:, 1] * nxt[:, 0]
        dot = (edges * nxt).sum(axis=1)
        turning = float(np.arctan2(cross, dot).sum())
        tol = 1e-9 * float(np.abs(poly).max() + 1.0) ** 2
        if abs(signed_area(poly)) < tol:
            self.fail(where, "encloses no area")
        if (np.any(cross > tol) and np.any(cross < -tol)) or abs(abs(turning) - 2 * math.pi) > 1e-6:
            self.fail(where, "not a convex polygon")
        return poly

    def pose(self, value: Any, where: str) -> Pose:
        d = self.object(value, where, ("x", "y", "a"), required=("x", "y", "a"))
        return Pose(*(self.number(d[c], f"{where}.{c}") for c in ("x", "y", "a")))

    def span(self, value: Any, where: str) -> tuple[float, float]:
        """[t0, t1] with 0 <= t0 < t1."""
        if not isinstance(value, list) or len(value) != 2:
            self.fail(where, f"expected [t0, t1], got {value!r}")
        t0 = self.number(value[0], f"{where}[0]", lo=0.0)
        t1 = self.number(value[1], f"{where}[1]")
        if not t0 < t1:
            self.fail(where, f"t0 must be before t1, got [{t0:g}, {t1:g}]")
        return t0, t1


# ---------------------------------------------------------------------------------------------
# The map
# ---------------------------------------------------------------------------------------------

def parse_map(data: dict, source: str = "<map>", challenge: str = "hospital") -> GlobalMap:
    """The map keys of a world file (any `scenario` key is skipped), checked."""
    r = Reader(source)
    if challenge not in CHALLENGES:
        raise WorldFileError(f"{source}: unknown challenge {challenge!r} (known: {', '.join(CHALLENGES)})")
    if not isinstance(data, dict):
        raise WorldFileError(f"{source}: expected a JSON object at the top level, got {type(data).__name__}")
    for key in data:
        if not key.startswith("_") and key not in MAP_KEYS:
            r.fail(key, f"unknown top-level key (known: {', '.join(MAP_KEYS)})")
    for key in ("points", "walls"):
        if key not in data:
            r.fail(key, "required key is missing")

    points = r.xy_objects(data["points"], "points")
    extent = points.max(axis=0) - points.min(axis=0)
    if extent.max() > MAX_EXTENT:
        r.fail("points", f"the map spans {extent[0]:g} m x {extent[1]:g} m; at most {MAX_EXTENT:g} m either way")
    walls = r.segments(data["walls"], "walls", points, min_len=1)

    if challenge == "hospital" and not data.get("cabinets"):
        r.fail("cabinets", "a hospital map needs at least one cabinet")
    cabinets = tuple(frozen(r.closed_chain(c, f"cabinets[{k}]", points))
                     for k, c in enumerate(r.items(data.get("cabinets", []), "cabinets")))

    doors = r.segments(data.get("doors", []), "doors", points)

    start_area = None
    if "start_area" in data and "start" in data:
        r.fail("start", "give start_area or start (the same thing), not both")
    if "start_area" in data or "start" in data:
        if "start_area" in data:
            key, segs = "start_area", r.closed_chain(data["start_area"], "start_area", points)
        else:  # Group 2's name: a list holding one polygon
            key = "start"
            if not isinstance(data["start"], list) or len(data["start"]) != 1:
                r.fail("start", f"expected a list holding one polygon, got {data['start']!r}")
            segs = r.closed_chain(data["start"][0], "start[0]", points)
        start_area = points[segs[:, 0]]

    nodes = nodelinks = None
    if ("nodes" in data) != ("nodelinks" in data):
        missing = "nodelinks" if "nodes" in data else "nodes"
        r.fail(missing, "nodes and nodelinks come together: give both or neither")
    if "nodes" in data:
        nodes = r.xy_objects(data["nodes"], "nodes")
        nodelinks = r.segments(data["nodelinks"], "nodelinks", nodes, what="nodes")

    gmap = GlobalMap(points=frozen(points), walls=frozen(walls), cabinets=cabinets, doors=frozen(doors),
                     start_area=None if start_area is None else frozen(start_area),
                     nodes=None if nodes is None else frozen(nodes),
                     nodelinks=None if nodelinks is None else frozen(nodelinks))
    if challenge == "hospital" and start_area is not None:
        _check_free_region(r, key, gmap)
    return gmap


_FREE_REGIONS: "weakref.WeakKeyDictionary[GlobalMap, tuple[bytes, FreeRegion]]" = weakref.WeakKeyDictionary()


def map_free_region(gmap: GlobalMap, area: np.ndarray) -> FreeRegion:
    """Where a disc of radius FREE_RADIUS (half the footprint's short side) can go from
    `area` among the map's walls and cabinets, doorways counted open (the contract's
    "Thin and thick walls"). Kept per map for the last area asked: the map's check and the
    start's check flood the same region."""
    key = np.asarray(area, dtype=float).tobytes()
    cached = _FREE_REGIONS.get(gmap)
    if cached is not None and cached[0] == key:
        return cached[1]
    region = free_region(gmap.solid_faces(), area, FREE_RADIUS, FREE_RESOLUTION)
    _FREE_REGIONS[gmap] = (key, region)
    return region


def _check_free_region(r: Reader, key: str, gmap: GlobalMap) -> None:
    """A hospital's start area must be enclosed, and every cabinet's visit square reachable
    from it, by reachability on a raster (ray parity is wrong for thick walls)."""
    region = map_free_region(gmap, gmap.start_area)
    if not region.region.any():
        r.fail(key, f"no place in it is {FREE_RADIUS:g} m clear of the walls (it lies inside a wall or outside the map)")
    if region.leaks:
        r.fail(key, "its free region is not enclosed: it leaks out past the walls")
    for i in range(len(gmap.cabinets)):
        if not region.meets(gmap.cabinet_visit_square(i)):
            r.fail(f"cabinets[{i}]", f"visit square not reachable from {key}")


