"""Dijkstra over the roadmap, with Group 2's "break link" and "reset links".

`Graph.plan` links a temporary start node (the robot's position) to every roadmap node it
can see with `clearance` and runs scipy's Dijkstra (distance cost) to the goal node, leaving
out broken links. A link is broken by hand (`break_link`) or because something seen at run
time crosses it (`break_links_crossing`: a shut door, an obstacle's extent); such segments are
also remembered as obstacles for the temporary start's links, so a plan from right in front
of a shut door does not lead straight through it. `shut_doorway` does both for a doorway of
the roadmap seen shut. `reset_links` forgets all of it.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from emc.planner.roadmap import TOUCH, Roadmap, links_keep_clearance, min_segment_distance
from emc.segments import faces_near, min_point_distance, segment_distance

FALLBACK_SHARES = (0.5, 0.0)  # when nothing is visible with `clearance`: these shares of it in turn
FALLBACK_NODES = 3            # and then link only the nearest few nodes visible at that clearance
MIN_WEIGHT = 1e-12            # a sparse matrix drops zero weights: a start on a node costs this


def _pair(i: int, j: int) -> tuple[int, int]:
    return (int(i), int(j)) if i <= j else (int(j), int(i))


class Graph:
    def __init__(self, roadmap: Roadmap, wall_segments: np.ndarray, clearance: float, reach: float = math.inf):
        """`wall_segments` (K, 2, 2): every static face the temporary start's links must keep
        `clearance` from: the walls and the cabinet edges (roadmap.map_obstacles(gmap)).
        `reach`: the temporary start links to nodes this close first (the roadmap's
        max_link_length), to all only when none of those can be reached."""
        self.reach = float(reach)
        self.roadmap = roadmap
        self.nodes = np.asarray(roadmap.nodes, dtype=float).reshape(-1, 2)
        self.links = np.asarray(roadmap.links, dtype=int).reshape(-1, 2)
        self.walls = np.asarray(wall_segments, dtype=float).reshape(-1, 2, 2)
        self.clearance = float(clearance)
        self.broken: set[tuple[int, int]] = set()
        self.blocked: list[np.ndarray] = []        # segments seen crossing links, (2, 2) each
        self.shut: set[int] = set()                # roadmap doorways seen shut since the last reset
        self.toll: dict[int, float] = {}           # doorway -> extra metres a plan through it costs
        self._pairs = {_pair(i, j): k for k, (i, j) in enumerate(self.links)}
        self._length = np.linalg.norm(self.nodes[self.links[:, 1]] - self.nodes[self.links[:, 0]], axis=1)

    # ------------------------------------------------------------------ planning

    def obstacles(self) -> np.ndarray:
        """The walls plus every segment break_links_crossing was given and every doorway seen
        shut since the last reset."""
        seen = self.blocked + [self.roadmap.doors[d] for d in sorted(self.shut)]
        if not seen:
            return self.walls
        return np.concatenate([self.walls, np.array(seen, dtype=float).reshape(-1, 2, 2)])

    def start_links(self, start_xy: np.ndarray) -> tuple[np.ndarray, float]:
        """The nodes the temporary start at start_xy links to, and the clearance that took.

        All nodes visible with `clearance` (near the start, only the start's own clearance,
        as for any link); if there are none, the FALLBACK_NODES nearest nodes visible with a
        smaller clearance; an empty array when not even a wall-free line reaches any node."""
        start = np.asarray(start_xy, dtype=float).reshape(2)
        if len(self.nodes) == 0:
            return np.zeros(0, dtype=int), self.clearance
        # the nodes within one link's reach, and the faces that could come between: on a map of
        # a thousand faces this is what keeps a plan cheap; all of them only if none is seen
        near = np.flatnonzero(np.linalg.norm(self.nodes - start, axis=1) <= self.reach)
        if len(near):
            found, c = self._start_links(start, near, faces_near(self.obstacles(), start, self.reach + self.clearance))
            if len(found):
                return found, c
        return self._start_links(start, np.arange(len(self.nodes)), self.obstacles())

    def _start_links(self, start: np.ndarray, candidates: np.ndarray, obstacles: np.ndarray) -> tuple[np.ndarray, float]:
        nodes = self.nodes[candidates]
        n = len(nodes)
        own_start = float(min_point_distance(start, obstacles)[0])
        own_nodes = min_point_distance(nodes, obstacles)
        starts = np.repeat(start[None], n, axis=0)
        ok = links_keep_clearance(starts, nodes, obstacles, self.clearance,
                                  np.full(n, own_start), own_nodes)
        if np.any(ok):
            return candidates[ok], self.clearance
        distance = np.linalg.norm(nodes - start, axis=1)
        for share in FALLBACK_SHARES:
            c = self.clearance * share
            if c > 0:
                ok = links_keep_clearance(starts, nodes, obstacles, c, np.full(n, min(own_start, c)),
                                          np.minimum(own_nodes, c))
            else:  # merely not through anything
                ok = min_segment_distance(starts, nodes, obstacles) > TOUCH
            if np.any(ok):
                visible = np.flatnonzero(ok)
                return candidates[visible[np.argsort(distance[visible], kind="stable")[:FALLBACK_NODES]]], c
        return np.zeros(0, dtype=int), 0.0

    def plan(self, start_xy: np.ndarray, goal_node: int) -> list[int] | None:
        """Node indices from the first node to drive to (the temporary start is not in it) to
        goal_node, shortest by distance over links that are not broken; None when there is no
        path."""
        n = len(self.nodes)
        if not 0 <= int(goal_node) < n:
            raise IndexError(f"goal node {goal_node} does not exist ({n} nodes)")
        start = np.asarray(start_xy, dtype=float).reshape(2)
        first, _ = self.start_links(start)
        if len(first) == 0:
            return None
        use, length = self._usable()
        s = n                                             # the temporary start's index
        rows = np.concatenate([self.links[use, 0], np.full(len(first), s)])
        cols = np.concatenate([self.links[use, 1], first])
        w = np.concatenate([length[use], np.linalg.norm(self.nodes[first] - start, axis=1)])
        graph = coo_matrix((np.maximum(w, MIN_WEIGHT), (rows, cols)), shape=(n + 1, n + 1)).tocsr()
        dist, pred = dijkstra(graph, directed=False, indices=s, return_predecessors=True)
        if not np.isfinite(dist[goal_node]):
            return None
        path = []
        k = int(goal_node)
        while k != s:
            path.append(k)
            k = int(pred[k])
        return path[::-1]

    def _usable(self, without_doors: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
        """Which links a plan may use (not broken, not through `without_doors`) and every
        link's cost: its length plus its doorway's toll."""
        use = np.array([_pair(i, j) not in self.broken for i, j in self.links], dtype=bool) \
            if self.broken else np.ones(len(self.links), dtype=bool)
        for door in without_doors:
            use[self.roadmap.door_links.get(int(door), [])] = False
        length = self._length
        if self.toll:
            length = length.copy()
            for door, extra in self.toll.items():
                length[self.roadmap.door_links.get(door, [])] += extra
        return use, length

    def distances_to(self, goal_node: int, without_doors: tuple[int, ...] = ()) -> np.ndarray:
        """Every node's cost (metres, tolls included) to goal_node over the usable links, with
        the links through `without_doors` left out too; inf where there is no way."""
        n = len(self.nodes)
        if not 0 <= int(goal_node) < n:
            raise IndexError(f"goal node {goal_node} does not exist ({n} nodes)")
        use, length = self._usable(without_doors)
        graph = coo_matrix((np.maximum(length[use], MIN_WEIGHT), (self.links[use, 0], self.links[use, 1])),
                           shape=(n, n)).tocsr()
        return dijkstra(graph, directed=False, indices=int(goal_node))

    def path_length(self, path: list[int] | None, start_xy: np.ndarray) -> float:
        """Metres from start_xy through the path's nodes; inf for no path."""
        if path is None:
            return math.inf
        pts = np.vstack([np.asarray(start_xy, dtype=float).reshape(1, 2), self.nodes[list(path)]])
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())

    # ------------------------------------------------------------------ breaking links

    def break_link(self, i: int, j: int) -> None:
        """Leave the link between nodes i and j out of every plan until reset_links."""
        pair = _pair(i, j)
        if pair not in self._pairs:
            raise ValueError(f"nodes {i} and {j} are not linked")
        self.broken.add(pair)

    def shut_doorway(self, door: int) -> None:
        """A doorway of the roadmap (an index into roadmap.doors) is shut: break the links
        through it and keep the temporary start's links out of it, until reset_links."""
        if not 0 <= int(door) < len(self.roadmap.doors):
            raise IndexError(f"doorway {door} does not exist ({len(self.roadmap.doors)} doorways)")
        for link in self.roadmap.door_links.get(int(door), []):
            self.broken.add(_pair(*self.links[link]))
        self.shut.add(int(door))

    def set_toll(self, door: int, extra: float | None) -> None:
        """Plans through doorway `door` cost `extra` metres more (None: no more): a doorway seen
        shut that may still open when asked is worth the walk only if going round costs more
        than stopping there to ask and wait."""
        if extra is None:
            self.toll.pop(int(door), None)
        else:
            self.toll[int(door)] = float(extra)

    def open_doorway(self, door: int) -> None:
        """A doorway seen shut is seen open again (it was asked to open, or someone opened it):
        its links are usable again."""
        if int(door) not in self.shut:
            return
        self.shut.discard(int(door))
        for link in self.roadmap.door_links.get(int(door), []):
            self.broken.discard(_pair(*self.links[link]))

    def break_links_crossing(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> list[tuple[int, int]]:
        """Break every link whose segment crosses (or comes within `margin` of) segment ab: a
        shut door seen by the laser, or an obstacle's extent. Returns the links this broke that
        were not broken yet, as (min, max) node pairs in link order. Segment ab is remembered
        as an obstacle for the temporary start's links until reset_links."""
        a = np.asarray(a, dtype=float).reshape(2)
        b = np.asarray(b, dtype=float).reshape(2)
        self.blocked.append(np.array([a, b]))
        if len(self.links) == 0:
            return []
        d = segment_distance(self.nodes[self.links[:, 0]], self.nodes[self.links[:, 1]], a, b)
        out = []
        for k in np.flatnonzero(d <= max(margin, TOUCH)):
            pair = _pair(*self.links[k])
            if pair not in self.broken:
                self.broken.add(pair)
                out.append(pair)
        return out

    def reset_links(self) -> None:
        """Every link usable again; the remembered blocking segments are forgotten."""
        self.broken.clear()
        self.blocked.clear()
        self.shut.clear()
