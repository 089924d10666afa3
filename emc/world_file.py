"""World files: one JSON file per world, checked against the contract before anything moves.

The top level is the EMC 2019 global-map format (`points`, `walls`, `cabinets`, ...), so
the course's own `finalmap_2019.json` loads unchanged; what only the simulator may know
sits under `scenario`. The robot is handed `World.robot_view` (the file without
`scenario`) and nothing else. See `shared/reference/world-format.md` for the contract.

Every rejection is a `WorldFileError` whose message names the file, the key and the
index, e.g. ``maps/x.json: walls[3]: index 72 out of range (61 points)``.
"""
from __future__ import annotations

import copy
import json
import math
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from emc.free_space import FreeRegion, free_region
from emc.geometry import Pose
from emc.segments import segment_distance

CHALLENGES = ("escape", "hospital")
MAP_KEYS = ("points", "walls", "cabinets", "doors", "start_area", "start", "nodes", "nodelinks", "scenario")
SCENARIO_KEYS = ("start", "closed_doors", "request_doors", "objects", "people", "finish_line", "laser", "odometry",
                 "time_limit", "faults", "footprint")
FAULT_KEYS = ("laser_dropout", "laser_invalid", "odometry_jump", "close_door", "block")
DEFAULT_TIME_LIMIT = {"escape": 300.0, "hospital": 600.0}
# The PICO outline as the 2019 simulator drew it (robot frame, x forward).
DEFAULT_FOOTPRINT = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])
FREE_RADIUS = 0.1        # m: the disc whose reach is the free region (half the footprint's short side)
FREE_RESOLUTION = 0.025  # m: the raster it is flooded on (the course's heightmap pixel)


class WorldFileError(ValueError):
    """A world file that breaks the contract; the message names the file, the key and the index."""


def _frozen(a: np.ndarray) -> np.ndarray:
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
        out = right if _signed_area(self.cabinet_polygon(i)) > 0 else -right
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
# What only the simulator knows
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class LaserSpec:
    beams: int = 1000
    angle_min: float = -2.0
    angle_max: float = 2.0
    range_min: float = 0.01
    range_max: float = 10.0
    noise: float = 0.01


@dataclass(frozen=True)
class OdometrySpec:
    drift: float = 0.002
    offset: Pose | None = None          # None: drawn from the seed


@dataclass(frozen=True, eq=False)
class Person:
    path: np.ndarray                    # (k, 2), k >= 1
    speed: float = 0.4
    radius: float = 0.2


@dataclass(frozen=True)
class OdometryJump:
    t: float
    dx: float
    dy: float
    da: float


@dataclass(frozen=True)
class DoorClosing:
    t: float
    door: int


@dataclass(frozen=True, eq=False)
class Block:
    t0: float
    t1: float
    polygon: np.ndarray                 # (k, 2) convex


@dataclass(frozen=True)
class Faults:
    laser_dropout: tuple[tuple[float, float], ...] = ()
    laser_invalid: float = 0.0
    odometry_jump: tuple[OdometryJump, ...] = ()
    close_door: tuple[DoorClosing, ...] = ()
    block: tuple[Block, ...] = ()


@dataclass(frozen=True, eq=False)
class Scenario:
    start: Pose
    closed_doors: tuple[int, ...]
    request_doors: tuple[int, ...]      # shut at the start; open when asked from in front
    objects: tuple[np.ndarray, ...]     # convex polygons (k, 2), either winding
    people: tuple[Person, ...]
    finish_line: np.ndarray | None      # (2, 2)
    laser: LaserSpec
    odometry: OdometrySpec
    time_limit: float
    faults: Faults
    footprint: np.ndarray               # (k, 2) convex polygon in the robot frame


@dataclass(frozen=True, eq=False)
class World:
    path: str
    challenge: str                      # "escape" or "hospital"
    map: GlobalMap
    scenario: Scenario
    robot_view: dict                    # the raw JSON without "scenario": all the robot is handed


# ---------------------------------------------------------------------------------------------
# Geometry helpers
# ---------------------------------------------------------------------------------------------

def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _centroid(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    a = cross.sum() / 2.0
    return np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6.0 * a)


def _convex_contains(poly: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N,) bool: points (N, 2) inside or on the convex polygon (k, 2), either winding."""
    edges = np.roll(poly, -1, axis=0) - poly
    side = edges[None, :, 0] * (points[:, None, 1] - poly[None, :, 1]) \
        - edges[None, :, 1] * (points[:, None, 0] - poly[None, :, 0])
    return np.all(side >= -1e-12, axis=1) | np.all(side <= 1e-12, axis=1)


# ---------------------------------------------------------------------------------------------
# Reading and checking values; every failure names source, key and index
# ---------------------------------------------------------------------------------------------

class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, message: str) -> NoReturn:
        raise WorldFileError(f"{self.source}: {where}: {message}")

    def number(self, value: Any, where: str, *, lo: float | None = None, hi: float | None = None,
               lo_open: bool = False) -> float:
        # bool is an int in Python but never a number in a world file
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"expected a number, got {value!r}")
        if not math.isfinite(value):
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
            out.append([self.number(p["x"], f"{where}[{k}].x"), self.number(p["y"], f"{where}[{k}].y")])
        return np.array(out, dtype=float).reshape(-1, 2)

    def xy(self, value: Any, where: str) -> list[float]:
        if not isinstance(value, list) or len(value) != 2:
            self.fail(where, f"expected [x, y], got {value!r}")
        return [self.number(value[0], f"{where}[0]"), self.number(value[1], f"{where}[1]")]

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
        if abs(_signed_area(coords[segs[:, 0]])) < 1e-12:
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
        if abs(_signed_area(poly)) < tol:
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
    r = _Reader(source)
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
    walls = r.segments(data["walls"], "walls", points, min_len=1)

    if challenge == "hospital" and not data.get("cabinets"):
        r.fail("cabinets", "a hospital map needs at least one cabinet")
    cabinets = tuple(_frozen(r.closed_chain(c, f"cabinets[{k}]", points))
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

    gmap = GlobalMap(points=_frozen(points), walls=_frozen(walls), cabinets=cabinets, doors=_frozen(doors),
                     start_area=None if start_area is None else _frozen(start_area),
                     nodes=None if nodes is None else _frozen(nodes),
                     nodelinks=None if nodelinks is None else _frozen(nodelinks))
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


def _check_free_region(r: _Reader, key: str, gmap: GlobalMap) -> None:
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


# ---------------------------------------------------------------------------------------------
# The scenario
# ---------------------------------------------------------------------------------------------

def _parse_scenario(r: _Reader, raw: Any, gmap: GlobalMap, challenge: str) -> Scenario:
    s = r.object(raw if raw is not None else {}, "scenario", SCENARIO_KEYS)

    if "start" in s:
        start = r.pose(s["start"], "scenario.start")
    elif gmap.start_area is not None:
        c = _centroid(gmap.start_area)
        start = Pose(float(c[0]), float(c[1]), 0.0)
    else:
        r.fail("scenario.start", "required when the map has no start_area")

    n_doors = len(gmap.doors)
    closed = tuple(r.index(d, f"scenario.closed_doors[{k}]", n_doors, "door")
                   for k, d in enumerate(r.items(s.get("closed_doors", []), "scenario.closed_doors")))

    requested = tuple(r.index(d, f"scenario.request_doors[{k}]", n_doors, "door")
                      for k, d in enumerate(r.items(s.get("request_doors", []), "scenario.request_doors")))
    for k, d in enumerate(requested):
        if d in closed:
            r.fail(f"scenario.request_doors[{k}]", f"door {d} is in closed_doors too (a door is one or the other)")

    objects = []
    for k, o in enumerate(r.items(s.get("objects", []), "scenario.objects")):
        w = f"scenario.objects[{k}]"
        o = r.object(o, w, ("polygon",), required=("polygon",))
        objects.append(_frozen(r.convex_polygon(o["polygon"], f"{w}.polygon")))

    people = []
    for k, p in enumerate(r.items(s.get("people", []), "scenario.people")):
        w = f"scenario.people[{k}]"
        p = r.object(p, w, ("path", "speed", "radius"), required=("path",))
        people.append(Person(path=_frozen(r.xy_list(p["path"], f"{w}.path", min_len=1)),
                             speed=r.number(p.get("speed", 0.4), f"{w}.speed", lo=0.0, lo_open=True),
                             radius=r.number(p.get("radius", 0.2), f"{w}.radius", lo=0.0, lo_open=True)))

    finish_line = None
    if s.get("finish_line") is not None:
        finish_line = r.xy_list(s["finish_line"], "scenario.finish_line", min_len=2)
        if len(finish_line) != 2:
            r.fail("scenario.finish_line", f"expected [[x1, y1], [x2, y2]], got {len(finish_line)} points")
        if np.array_equal(finish_line[0], finish_line[1]):
            r.fail("scenario.finish_line", "its two ends coincide")
        finish_line = _frozen(finish_line)
    elif challenge == "escape":
        r.fail("scenario.finish_line", "an escape world needs a finish line")

    time_limit = r.number(s.get("time_limit", DEFAULT_TIME_LIMIT[challenge]), "scenario.time_limit",
                          lo=0.0, lo_open=True)
    footprint = (r.convex_polygon(s["footprint"], "scenario.footprint") if "footprint" in s
                 else DEFAULT_FOOTPRINT.copy())
    _check_start(r, start, footprint, gmap, closed + requested, objects, people,
                 "start" in s and challenge == "hospital")

    return Scenario(start=start, closed_doors=closed, request_doors=requested, objects=tuple(objects), people=tuple(people),
                    finish_line=finish_line, laser=_parse_laser(r, s.get("laser", {})),
                    odometry=_parse_odometry(r, s.get("odometry", {})), time_limit=time_limit,
                    faults=_parse_faults(r, s.get("faults", {}), n_doors), footprint=_frozen(footprint))


def _check_start(r: _Reader, start: Pose, footprint: np.ndarray, gmap: GlobalMap, shut: tuple[int, ...],
                 objects: list[np.ndarray], people: list[Person], in_region: bool) -> None:
    """The robot's footprint at scenario.start overlaps nothing (walls, cabinets, shut doors,
    objects, people where they start), and, when `in_region`, its centre lies in the start
    area's free region: a start inside a thick wall or outside the map is refused."""
    body = start.transform_points(footprint)
    edges = np.stack((body, np.roll(body, -1, axis=0)), axis=1)
    solids = [gmap.solid_faces(), gmap.door_segments()[list(shut)].reshape(-1, 2, 2),
              *(np.stack((o, np.roll(o, -1, axis=0)), axis=1) for o in objects)]
    faces = np.concatenate(solids).astype(float).reshape(-1, 2, 2)
    where = "scenario.start"
    if len(faces):
        gap = segment_distance(edges[:, None, 0], edges[:, None, 1], faces[None, :, 0], faces[None, :, 1])
        inside = _convex_contains(body, faces.reshape(-1, 2))
        if gap.min() <= 0.0 or inside.any():
            k = int(np.argmin(gap.min(axis=0))) if gap.min() <= 0.0 else int(np.flatnonzero(inside)[0]) // 2
            r.fail(where, f"the robot's footprint there overlaps a face at ({faces[k, 0, 0]:g}, {faces[k, 0, 1]:g})-"
                          f"({faces[k, 1, 0]:g}, {faces[k, 1, 1]:g})")
        for o in objects:
            if _convex_contains(o, body).any():
                r.fail(where, "the robot's footprint there overlaps a scenario object")
    for k, person in enumerate(people):
        centre = person.path[0]
        d = segment_distance(edges[:, 0], edges[:, 1], centre, centre).min()
        if d < person.radius or _convex_contains(body, centre[None])[0]:
            r.fail(where, f"the robot's footprint there overlaps scenario.people[{k}] where they start")
    if in_region and gmap.start_area is not None:
        if not map_free_region(gmap, gmap.start_area).contains(np.array([[start.x, start.y]]))[0]:
            r.fail(where, f"({start.x:g}, {start.y:g}) lies outside the start area's free region")


def _parse_laser(r: _Reader, raw: Any) -> LaserSpec:
    w = "scenario.laser"
    d = r.object(raw, w, tuple(LaserSpec.__dataclass_fields__))
    base = LaserSpec()
    beams = d.get("beams", base.beams)
    if isinstance(beams, bool) or not isinstance(beams, int) or beams < 2:
        r.fail(f"{w}.beams", f"expected an integer >= 2, got {beams!r}")
    amin = r.number(d.get("angle_min", base.angle_min), f"{w}.angle_min")
    amax = r.number(d.get("angle_max", base.angle_max), f"{w}.angle_max")
    if not amin < amax:
        r.fail(f"{w}.angle_max", f"must be greater than angle_min ({amin:g}), got {amax:g}")
    rmin = r.number(d.get("range_min", base.range_min), f"{w}.range_min", lo=0.0)
    rmax = r.number(d.get("range_max", base.range_max), f"{w}.range_max")
    if not rmin < rmax:
        r.fail(f"{w}.range_max", f"must be greater than range_min ({rmin:g}), got {rmax:g}")
    noise = r.number(d.get("noise", base.noise), f"{w}.noise", lo=0.0)
    return LaserSpec(beams, amin, amax, rmin, rmax, noise)


def _parse_odometry(r: _Reader, raw: Any) -> OdometrySpec:
    d = r.object(raw, "scenario.odometry", ("drift", "offset"))
    drift = r.number(d.get("drift", OdometrySpec.drift), "scenario.odometry.drift", lo=0.0)
    offset = d.get("offset")
    return OdometrySpec(drift, None if offset is None else r.pose(offset, "scenario.odometry.offset"))


def _parse_faults(r: _Reader, raw: Any, n_doors: int) -> Faults:
    w = "scenario.faults"
    f = r.object(raw, w, FAULT_KEYS)
    dropout = tuple(r.span(x, f"{w}.laser_dropout[{k}]")
                    for k, x in enumerate(r.items(f.get("laser_dropout", []), f"{w}.laser_dropout")))
    invalid = r.number(f.get("laser_invalid", 0.0), f"{w}.laser_invalid", lo=0.0, hi=1.0)

    jumps = []
    for k, j in enumerate(r.items(f.get("odometry_jump", []), f"{w}.odometry_jump")):
        wj = f"{w}.odometry_jump[{k}]"
        j = r.object(j, wj, ("t", "dx", "dy", "da"), required=("t", "dx", "dy", "da"))
        jumps.append(OdometryJump(r.number(j["t"], f"{wj}.t", lo=0.0),
                                  *(r.number(j[c], f"{wj}.{c}") for c in ("dx", "dy", "da"))))

    closings = []
    for k, c in enumerate(r.items(f.get("close_door", []), f"{w}.close_door")):
        wc = f"{w}.close_door[{k}]"
        c = r.object(c, wc, ("t", "door"), required=("t", "door"))
        closings.append(DoorClosing(r.number(c["t"], f"{wc}.t", lo=0.0),
                                    r.index(c["door"], f"{wc}.door", n_doors, "door")))

    blocks = []
    for k, b in enumerate(r.items(f.get("block", []), f"{w}.block")):
        wb = f"{w}.block[{k}]"
        b = r.object(b, wb, ("t0", "t1", "polygon"), required=("t0", "t1", "polygon"))
        t0, t1 = r.span([b["t0"], b["t1"]], wb)
        blocks.append(Block(t0, t1, _frozen(r.convex_polygon(b["polygon"], f"{wb}.polygon"))))

    return Faults(dropout, invalid, tuple(jumps), tuple(closings), tuple(blocks))


# ---------------------------------------------------------------------------------------------
# Whole worlds
# ---------------------------------------------------------------------------------------------

def parse_world(data: dict, source: str, challenge: str) -> World:
    gmap = parse_map(data, source, challenge)
    scenario = _parse_scenario(_Reader(source), data.get("scenario"), gmap, challenge)
    robot_view = copy.deepcopy({k: v for k, v in data.items() if k != "scenario"})
    return World(path=source, challenge=challenge, map=gmap, scenario=scenario, robot_view=robot_view)


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict:
    # json would silently keep the last of two equal keys; a hand-edited map should not
    seen: dict = {}
    for key, value in pairs:
        if key in seen:
            raise ValueError(f"duplicate key {key!r}")
        seen[key] = value
    return seen


def load_world(path: str | Path, challenge: str) -> World:
    """Read and check a world file; any problem (also a missing file or bad JSON) is a WorldFileError.
    (A course heightmap with its sidecar: `emc.map.world.load_any_world`.)"""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise WorldFileError(f"{source}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise WorldFileError(f"{source}: cannot read: {e}") from None
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicate_keys)
    except json.JSONDecodeError as e:
        raise WorldFileError(f"{source}: invalid JSON at line {e.lineno} column {e.colno}: {e.msg}") from None
    except ValueError as e:
        raise WorldFileError(f"{source}: invalid JSON: {e}") from None
    return parse_world(data, source, challenge)
