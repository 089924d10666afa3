"""The hospital roadmap: where the path planner's nodes sit and which pairs are linked.

Group 2 (EMC 2019) put nodes "in front of doors (both sides), in front of cabinets, in the
start area, spread over rooms" and planned over them with Dijkstra. `build_roadmap` does
the same from the global map:

- A map with its own `nodes`/`nodelinks` (Group 2's 2019 map) is used as given: the links
  are trusted, except that a link whose straight line crosses a wall or cabinet is dropped.
  Every cabinet must have a node inside its visit square; where none is, one is added and
  linked to every node it can see with `clearance`.
- Otherwise the roadmap is built: a node on both sides of every doorway (the map's `doors`,
  or wall gaps found by `detect_doorways` when it has none), one in every cabinet's visit
  square, one at the start area's centre, and a grid over the free space, thinned. Nodes
  are linked when they are at most `max_link_length` apart and the straight segment keeps
  `clearance` from every wall and cabinet edge.

Doors are NOT obstacles here: any doorway may turn out shut at run time, and the graph then
breaks the links through it (`Roadmap.door_links` says which those are).

The clearance rule for links, `links_keep_clearance`: a link keeps `clearance` everywhere,
except near an end node that itself stands closer than that to something (a cabinet node
stands front_length/2 = 0.2 m from its cabinet, less than PICO's half-diagonal): within
`clearance` of such a node the link need only keep the node's own distance. So a link may
come straight at a cabinet node, but not skim along the cabinet's front.

Pure numpy; nothing here imports the simulator (ARCHITECTURE.md: sim/ is never imported by
the robot's stack), so the few vectorised segment distances below are the robot's own.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from scipy.spatial import cKDTree

from emc.config import RoadmapConfig
from emc.planner.free_roadmap import (ClearanceMap, candidate_links, clearance_map, narrow_nodes, open_nodes,
                                      raster_links_clear)
from emc.segments import min_point_distance, segment_distance
from emc.global_map import GlobalMap

TOL = 1e-9           # rounding slack on "keeps clearance"
TOUCH = 1e-9         # segments closer than this touch (a link "crosses" a wall or a door)
_CHUNK = 200_000     # segment pairs evaluated at once (bounds the temporary arrays)
DOOR_PUSH_STEP = 0.05  # m: a door-side node not clear at door_side_distance moves out by this
SAME_POINT = 1e-6    # m: wall ends closer than this are the same point


# ---------------------------------------------------------------------------------------------
# The roadmap
# ---------------------------------------------------------------------------------------------

@dataclass(eq=False)
class Roadmap:
    nodes: np.ndarray                      # (N, 2) float, map frame
    links: np.ndarray                      # (L, 2) int, index pairs (i < j) into nodes
    cabinet_nodes: dict[int, int]          # cabinet id -> the node to visit it from (inside its visit square)
    cabinet_headings: dict[int, float]     # cabinet id -> heading at that node facing the front's midpoint
    door_links: dict[int, list[int]]       # door id -> indices into links of the links through that doorway
    source: str                            # "map" (the file's own nodes/nodelinks) or "built"
    doors: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    # (D, 2, 2): the doorway segments the door ids refer to: the map's `doors`, or the gaps
    # detect_doorways found when it has none
    door_nodes: dict[int, tuple[int, int]] = field(default_factory=dict)
    # built roadmaps: door id -> (node on one side, node on the other)
    start_node: int | None = None          # built roadmaps: the node at the start area's centre
    kinds: tuple[str, ...] = ()            # per node: "map", "door", "cabinet", "start", "spread" or "narrow"
    clearance: ClearanceMap | None = None  # the map's clearance raster: the planner checks shortcuts on it

    def link_lengths(self) -> np.ndarray:
        return np.linalg.norm(self.nodes[self.links[:, 1]] - self.nodes[self.links[:, 0]], axis=1)


# ---------------------------------------------------------------------------------------------
# Vectorised geometry
# ---------------------------------------------------------------------------------------------

def min_segment_distance(a: np.ndarray, b: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(E,): the distance from each segment a[k]-b[k] ((E, 2) each) to the nearest of `segments`
    (K, 2, 2); +inf when there are none."""
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    out = np.full(len(a), np.inf)
    if len(segments) == 0 or len(a) == 0:
        return out
    q1, q2 = segments[None, :, 0], segments[None, :, 1]
    step = max(1, _CHUNK // len(segments))
    for k in range(0, len(a), step):
        sl = slice(k, k + step)
        out[sl] = segment_distance(a[sl, None, :], b[sl, None, :], q1, q2).min(axis=1)
    return out


def links_keep_clearance(a: np.ndarray, b: np.ndarray, obstacles: np.ndarray, clearance: float,
                         end_clear_a: np.ndarray | None = None,
                         end_clear_b: np.ndarray | None = None) -> np.ndarray:
    """(E,) bool: segment a[k]-b[k] keeps `clearance` from every obstacle segment, except
    that within `clearance` of an end whose own clearance (end_clear_*, default: the full
    clearance) is less, it need only keep that end's own clearance."""
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    n = len(a)
    if n == 0 or len(obstacles) == 0:
        return np.ones(n, dtype=bool)
    ca = np.full(n, clearance) if end_clear_a is None else np.minimum(np.asarray(end_clear_a, float), clearance)
    cb = np.full(n, clearance) if end_clear_b is None else np.minimum(np.asarray(end_clear_b, float), clearance)
    length = np.linalg.norm(b - a, axis=1)
    u = (b - a) / np.maximum(length, 1e-300)[:, None]
    head = np.where(ca < clearance - TOL, np.minimum(clearance, length), 0.0)
    tail = np.where(cb < clearance - TOL, np.minimum(clearance, length - head), 0.0)
    h = a + u * head[:, None]
    t = b - u * tail[:, None]
    ok = np.ones(n, dtype=bool)
    mid = length - head - tail > 1e-12
    if np.any(mid):
        ok[mid] = min_segment_distance(h[mid], t[mid], obstacles) >= clearance - TOL
    for part, start, end, need in ((head, a, h, ca), (tail, t, b, cb)):
        sel = ok & (part > 0)
        if np.any(sel):
            ok[sel] = min_segment_distance(start[sel], end[sel], obstacles) >= need[sel] - TOL
    return ok


def map_obstacles(gmap: GlobalMap) -> np.ndarray:
    """(K, 2, 2): every static face of the map: walls and cabinet edges (doors are not)."""
    return gmap.solid_faces()


def _polygon_centroid(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2.0
    if abs(area) < 1e-12:
        return poly.mean(axis=0)
    return np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6.0 * area)


def in_visit_square(points: np.ndarray, square: np.ndarray) -> np.ndarray:
    """(N,) bool: inside the visit square (edges count as inside, as the judge counts them)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    p0, p1, _, p3 = square
    basis = np.column_stack([p1 - p0, p3 - p0])
    uv = np.linalg.solve(basis, (points - p0).T).T
    return np.all((uv >= -1e-9) & (uv <= 1 + 1e-9), axis=1)


def cabinet_visit_pose(gmap: GlobalMap, i: int, depth: float) -> tuple[np.ndarray, float]:
    """The node in cabinet i's visit square `depth` (a share of the square's depth, which is the
    front's length) in front of the front's midpoint, and the heading there facing that midpoint."""
    front = gmap.cabinet_front(i).astype(float)
    square = gmap.cabinet_visit_square(i)
    mid = front.mean(axis=0)
    out = square[3] - square[0]          # from the front into the square, as long as the front
    node = mid + depth * out
    return node, math.atan2(mid[1] - node[1], mid[0] - node[0])


# ---------------------------------------------------------------------------------------------
# Doorways in a map that lists none
# ---------------------------------------------------------------------------------------------

def detect_doorways(gmap: GlobalMap, config: RoadmapConfig, cmap: ClearanceMap | None = None) -> np.ndarray:
    """(D, 2, 2): doorways found as gaps between wall ends, for maps without `doors`.

    A gap is a pair of wall ends gap_min_width to gap_max_width apart, not the two ends of one
    wall, whose connecting segment touches no wall or cabinet (but at its ends), whose
    midpoint is inside the map, and each of whose ends continues the line of a wall that ends
    there (within gap_in_line_deg): a door sits in a wall, a diagonal across a room corner
    does not. A thick wall gives several gaps per doorway (both faces, the diagonals): gaps
    whose midpoints lie within gap_merge_distance are one doorway, the average of its
    shortest gaps."""
    walls = gmap.wall_segments().astype(float)
    obstacles = map_obstacles(gmap)
    # wall ends, one entry per distinct position (two walls meeting share one)
    _, first, inverse = np.unique(np.round(walls.reshape(-1, 2) / SAME_POINT).astype(np.int64), axis=0,
                                  return_index=True, return_inverse=True)
    ends_xy = walls.reshape(-1, 2)[first]
    wall_ends = inverse.reshape(-1, 2)
    same_wall = {(min(i, j), max(i, j)) for i, j in wall_ends}
    # unit directions along every wall, away from each of its ends
    directions: list[list[np.ndarray]] = [[] for _ in range(len(ends_xy))]
    for (i, j), seg in zip(wall_ends, walls):
        d = seg[1] - seg[0]
        n = np.linalg.norm(d)
        if n > 0 and i != j:
            directions[i].append(d / n)
            directions[j].append(-d / n)

    pairs = candidate_links(ends_xy, config.gap_max_width)
    i, j = pairs[:, 0], pairs[:, 1]
    gap = np.linalg.norm(ends_xy[j] - ends_xy[i], axis=1)
    keep = (gap >= config.gap_min_width) & (gap <= config.gap_max_width)
    keep &= np.array([(a, b) not in same_wall for a, b in zip(i, j)], dtype=bool)
    i, j, gap = i[keep], j[keep], gap[keep]
    if len(i) == 0:
        return np.zeros((0, 2, 2))
    a, b = ends_xy[i], ends_xy[j]
    u = (b - a) / gap[:, None]
    shrink = np.minimum(1e-3, 0.01 * gap)[:, None]
    free = min_segment_distance(a + shrink * u, b - shrink * u, obstacles) > 1e-6
    free &= cmap.in_region((a + b) / 2)
    cos_tol = math.cos(math.radians(config.gap_in_line_deg))

    def in_line(end: int, away: np.ndarray) -> bool:   # a wall leaves `end` opposite the gap
        return any(float(np.dot(w, away)) >= cos_tol for w in directions[end])

    cands = [k for k in np.flatnonzero(free) if in_line(i[k], -u[k]) and in_line(j[k], u[k])]
    if not cands:
        return np.zeros((0, 2, 2))
    # one doorway per cluster of nearby gap midpoints (single linkage)
    mids = (a[cands] + b[cands]) / 2
    label = list(range(len(cands)))

    def root(k: int) -> int:
        while label[k] != k:
            label[k] = label[label[k]]
            k = label[k]
        return k

    close = np.linalg.norm(mids[:, None] - mids[None, :], axis=-1) <= config.gap_merge_distance
    for p, q in zip(*np.nonzero(np.triu(close, k=1))):
        label[root(p)] = root(q)
    roots = [root(k) for k in range(len(cands))]
    doors = []
    for r in dict.fromkeys(roots):                 # clusters in order of first appearance
        members = [cands[k] for k in range(len(cands)) if roots[k] == r]
        shortest = min(gap[m] for m in members)
        best = [m for m in members if gap[m] <= shortest + 1e-6]
        ref = u[best[0]]
        starts, stops = [], []
        for m in best:
            s, e = (a[m], b[m]) if np.dot(u[m], ref) >= 0 else (b[m], a[m])
            starts.append(s)
            stops.append(e)
        doors.append([np.mean(starts, axis=0), np.mean(stops, axis=0)])
    return np.array(doors, dtype=float).reshape(-1, 2, 2)


# ---------------------------------------------------------------------------------------------
# Building
# ---------------------------------------------------------------------------------------------

def _check(config: RoadmapConfig) -> None:
    positive = ("clearance", "door_clearance", "door_side_distance", "spread_spacing", "max_link_length",
                "gap_min_width", "gap_max_width", "resolution")
    for key in positive:
        if not getattr(config, key) > 0:
            raise ValueError(f"roadmap.{key}: must be positive, got {getattr(config, key)}")
    if not 0 < config.cabinet_node_depth <= 1:
        raise ValueError(f"roadmap.cabinet_node_depth: must be in (0, 1], got {config.cabinet_node_depth}")
    if config.gap_max_width < config.gap_min_width:
        raise ValueError("roadmap.gap_max_width: must not be below gap_min_width")


def _door_links(nodes: np.ndarray, links: np.ndarray, doors: np.ndarray) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {}
    for k, door in enumerate(doors):
        if len(links) == 0:
            out[k] = []
            continue
        d = segment_distance(nodes[links[:, 0]], nodes[links[:, 1]], door[0], door[1])
        out[k] = [int(x) for x in np.flatnonzero(d <= TOUCH)]
    return out


def _unique_links(links: np.ndarray) -> np.ndarray:
    links = np.asarray(links, dtype=int).reshape(-1, 2)
    links = np.sort(links, axis=1)
    links = links[links[:, 0] != links[:, 1]]
    if len(links) == 0:
        return np.zeros((0, 2), dtype=int)
    return np.unique(links, axis=0)


def build_roadmap(gmap: GlobalMap, config: RoadmapConfig) -> Roadmap:
    """The roadmap for `gmap`: the file's own nodes/nodelinks when it has them, else built."""
    _check(config)
    cmap = _clearance_map(gmap, config)
    doors = (gmap.door_segments().astype(float) if len(gmap.doors)
             else detect_doorways(gmap, config, cmap))
    if gmap.nodes is not None and gmap.nodelinks is not None:
        return dataclasses.replace(_from_map(gmap, config, doors), clearance=cmap)
    return dataclasses.replace(_built(gmap, config, doors, cmap), clearance=cmap)


def _cabinet_node(gmap: GlobalMap, nodes: np.ndarray, i: int, depth: float) -> int | None:
    """The node inside cabinet i's visit square nearest its ideal spot, or None."""
    inside = np.flatnonzero(in_visit_square(nodes, gmap.cabinet_visit_square(i)))
    if len(inside) == 0:
        return None
    ideal, _ = cabinet_visit_pose(gmap, i, depth)
    return int(inside[np.argmin(np.linalg.norm(nodes[inside] - ideal, axis=1))])


def _heading(gmap: GlobalMap, i: int, node: np.ndarray) -> float:
    mid = gmap.cabinet_front(i).astype(float).mean(axis=0)
    return math.atan2(mid[1] - node[1], mid[0] - node[0])


def _from_map(gmap: GlobalMap, config: RoadmapConfig, doors: np.ndarray) -> Roadmap:
    obstacles = map_obstacles(gmap)
    nodes = np.array(gmap.nodes, dtype=float)
    links = _unique_links(gmap.nodelinks)
    if len(links):
        crossing = min_segment_distance(nodes[links[:, 0]], nodes[links[:, 1]], obstacles) <= TOUCH
        links = links[~crossing]
    kinds = ["map"] * len(nodes)
    cabinet_nodes, headings = {}, {}
    for i in range(len(gmap.cabinets)):
        k = _cabinet_node(gmap, nodes, i, config.cabinet_node_depth)
        if k is None:                 # add one and link it to every node it can see
            spot, _ = cabinet_visit_pose(gmap, i, config.cabinet_node_depth)
            k = len(nodes)
            own = min(config.clearance, float(min_point_distance(spot, obstacles)[0]))
            others = np.arange(len(nodes))
            clear = np.minimum(min_point_distance(nodes, obstacles), config.clearance)
            ok = links_keep_clearance(np.repeat(spot[None], len(nodes), axis=0), nodes, obstacles,
                                      config.clearance, np.full(len(nodes), own), clear)
            nodes = np.vstack([nodes, spot])
            kinds.append("cabinet")
            new = np.column_stack([others[ok], np.full(int(ok.sum()), k)])
            links = _unique_links(np.vstack([links, new]))
        cabinet_nodes[i] = k
        headings[i] = _heading(gmap, i, nodes[k])
    return Roadmap(nodes=nodes, links=links, cabinet_nodes=cabinet_nodes, cabinet_headings=headings,
                   door_links=_door_links(nodes, links, doors), source="map", doors=doors,
                   kinds=tuple(kinds))


def _door_side_nodes(door: np.ndarray, config: RoadmapConfig, obstacles: np.ndarray,
                     cmap: ClearanceMap) -> list[np.ndarray | None]:
    """A node on each side of the doorway, door_side_distance from its line along the normal
    (moved further out when that spot is not clear; None when that side is not in the
    robot's region: outside the map, or inside a wall)."""
    p0, p1 = door
    mid = (p0 + p1) / 2
    along = (p1 - p0) / np.linalg.norm(p1 - p0)
    normal = np.array([-along[1], along[0]])
    d0 = config.door_side_distance
    dists = d0 + DOOR_PUSH_STEP * np.arange(int(round(d0 / DOOR_PUSH_STEP)) + 1)
    out: list[np.ndarray | None] = []
    for side in (1.0, -1.0):
        spots = mid + side * dists[:, None] * normal
        inside = cmap.in_region(spots)
        if not inside.any():
            out.append(None)
            continue
        clear = inside & (min_point_distance(spots, obstacles) >= config.clearance - TOL)
        out.append(spots[int(np.argmax(clear))] if np.any(clear) else spots[int(np.argmax(inside))])
    return out


def _clearance_map(gmap: GlobalMap, config: RoadmapConfig) -> ClearanceMap:
    seeds = [np.asarray(gmap.start_area, dtype=float)] if gmap.start_area is not None else []
    return clearance_map(map_obstacles(gmap), seeds, config.resolution, config.door_clearance)


def _built(gmap: GlobalMap, config: RoadmapConfig, doors: np.ndarray, cmap: ClearanceMap) -> Roadmap:
    """Nodes and links on the clearance raster (emc.planner.free_roadmap); see the module doc."""
    obstacles = map_obstacles(gmap)
    nodes: list[np.ndarray] = []
    kinds: list[str] = []
    door_nodes: dict[int, tuple[int, int]] = {}
    for k, door in enumerate(doors):
        index = []
        for p in _door_side_nodes(door, config, obstacles, cmap):
            if p is not None:
                index.append(len(nodes))
                nodes.append(p)
                kinds.append("door")
        if len(index) == 2:
            door_nodes[k] = (index[0], index[1])
    cabinet_nodes, headings = {}, {}
    for i in range(len(gmap.cabinets)):
        spot, heading = cabinet_visit_pose(gmap, i, config.cabinet_node_depth)
        cabinet_nodes[i] = len(nodes)
        headings[i] = heading
        nodes.append(spot)
        kinds.append("cabinet")
    start_node = None
    if gmap.start_area is not None:
        start_node = len(nodes)
        nodes.append(_polygon_centroid(np.asarray(gmap.start_area, dtype=float)))
        kinds.append("start")
    fixed = np.array(nodes, dtype=float).reshape(-1, 2)
    fixed_own = min_point_distance(fixed, obstacles)
    spread = open_nodes(cmap, config.spread_spacing, config.clearance)
    narrow = narrow_nodes(cmap, config.thin_distance, config.door_clearance, config.clearance)
    if len(fixed):   # a free node this close to a door, cabinet or start node adds nothing
        tree = cKDTree(fixed)
        spread = spread[tree.query(spread, k=1)[0] >= config.thin_distance] if len(spread) else spread
        narrow = narrow[tree.query(narrow, k=1)[0] >= config.thin_distance] if len(narrow) else narrow
    all_nodes = np.vstack([fixed, spread, narrow])
    kinds += ["spread"] * len(spread) + ["narrow"] * len(narrow)
    kind_arr = np.array(kinds)
    own = np.minimum(np.concatenate([fixed_own, cmap.at(np.vstack([spread, narrow]))]), config.clearance)

    # Links: every pair within max_link_length that keeps `clearance`; failing that, a
    # doorway's own pair, or a link to a narrow node, that keeps door_clearance.
    pairs = candidate_links(all_nodes, config.max_link_length)
    i, j = pairs[:, 0], pairs[:, 1]
    need = np.full(len(pairs), config.clearance)
    ok = raster_links_clear(cmap, all_nodes[i], all_nodes[j], need, config.clearance, own[i], own[j])
    door_pairs = {(min(a, b), max(a, b)) for a, b in door_nodes.values()}
    narrow_end = (kind_arr[i] == "narrow") | (kind_arr[j] == "narrow")
    is_door_pair = np.array([(int(a), int(b)) in door_pairs for a, b in zip(i, j)], dtype=bool)
    retry = ~ok & (narrow_end | is_door_pair)
    if np.any(retry):
        c = config.door_clearance
        ok[retry] = raster_links_clear(cmap, all_nodes[i[retry]], all_nodes[j[retry]], np.full(int(retry.sum()), c),
                                       c, np.minimum(own[i[retry]], c), np.minimum(own[j[retry]], c))
    links = {(int(a), int(b)) for a, b in zip(i[ok], j[ok])}
    for a, b in door_pairs - links:   # a doorway's pair farther apart than max_link_length
        c = config.door_clearance
        if raster_links_clear(cmap, all_nodes[[a]], all_nodes[[b]], np.array([c]), c,
                              np.minimum(own[[a]], c), np.minimum(own[[b]], c))[0]:
            links.add((a, b))
    links_arr = _unique_links(np.array(sorted(links), dtype=int))

    # Drop free nodes that link to nothing (they help nobody), renumbering the rest.
    degree = np.bincount(links_arr.ravel(), minlength=len(all_nodes))
    keep = np.array([kd not in ("spread", "narrow") or degree[n] > 0 for n, kd in enumerate(kinds)], dtype=bool)
    remap = np.cumsum(keep) - 1
    all_nodes = all_nodes[keep]
    kinds = [kd for kd, k in zip(kinds, keep) if k]
    links_arr = remap[links_arr] if len(links_arr) else links_arr
    return Roadmap(nodes=all_nodes, links=links_arr.reshape(-1, 2), cabinet_nodes=cabinet_nodes,
                   cabinet_headings=headings, door_links=_door_links(all_nodes, links_arr.reshape(-1, 2), doors),
                   source="built", doors=doors, door_nodes=door_nodes, start_node=start_node,
                   kinds=tuple(kinds))
