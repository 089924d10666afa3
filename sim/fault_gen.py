"""Random faults for a hospital world: `random_faults(world, order, seed)` draws a
`scenario.faults` object (shared/reference/world-format.md), each fault one a robot must
survive, the same object for the same (world, order, seed).

The kinds (ALL_KINDS):

- `invalid`: 5 % of the beams of every scan invalid (laser_invalid 0.05);
- `dropout`: one 1 s laser dropout while the robot drives (t0 in [5, 0.6 x the expected run]);
- `odometry_jump`: the odometry jumps 0.3 m (random direction) and 0.3 rad (random sign) mid-run;
- `door_shuts`: an open doorway (neither closed nor a request door) shuts, preferably one the
  physical bound's route (sim/hospital_bound.py) passes through, shortly before the robot
  would get there;
- `box`: a 0.3-0.4 m square box appears on (or near) the route between two cabinets and stays;
- `person_in_doorway`: a person (an octagon of radius 0.2 m) stands in a doorway for 20 s.

A door or a box is only placed where it keeps every requested cabinet's visit square reachable
from the start area (`unreachable`: a disc flooded on a raster of the walls, cabinets, scenario
objects, every closed door and the fault, request doors open: emc/free_space.py) and cuts no
floor off (the robot can never be shut in); only when no door qualifies may a door off the
route shut a dead end that holds no requested cabinet. The disc is the contract's (0.1 m,
emc.global_map) and, when the world without faults allows it, also the generator's 0.25 m one
(sim/hospital_check.py): a box that left a 0.2 m gap would pass the first, not PICO.
A box or a person keeps STOP_CLEAR from the start and from every visit square: the simulator
adds a block as soon as it would not touch the robot, so one placed where the robot stops and
turns could appear a few cm behind it, in the laser's blind spot, inside its turning circle.

"The expected run" is priced from the bound: FIRST_FIT_S + RATIO x route length / top speed
(RATIO: the stack's typical time / bound). The faults object also carries `_kinds` (what was
placed), `_described` (one line per fault) and `_starts` (when each begins), which the loader
ignores.
"""
from __future__ import annotations

import math

import numpy as np

from emc.free_space import FreeRegion, clearance, free_region, rasterise
from emc.global_map import FREE_RADIUS, FREE_RESOLUTION, convex_contains
from sim.bound import PICO_TOP_SPEED
from sim.hospital_bound import hospital_bound
from sim.hospital_check import DISC_RADIUS as STRICT_RADIUS
from sim.world import World, parse_world

ALL_KINDS = ("invalid", "dropout", "odometry_jump", "door_shuts", "box", "person_in_doorway")
INVALID_SHARE = 0.05
DROPOUT_S = 1.0
JUMP_M, JUMP_RAD = 0.3, 0.3
BOX_SIDE = (0.3, 0.4)          # m
BOX_TRIES = 60
PERSON_RADIUS, PERSON_S = 0.2, 20.0
RATIO = 1.6                    # the stack's typical time / bound (README: 1.39 generated, ~1.9 on 2019)
FIRST_FIT_S = 5.0              # s before the robot drives (its first pose fit)
CUT_OFF_MARGIN = 0.15          # m: lost cells nearer the fault than radius + this are its own footprint
STOP_CLEAR = 0.8               # m a box or person keeps from the start and every visit square


def _edges(poly: np.ndarray) -> np.ndarray:
    poly = np.asarray(poly, dtype=float)
    return np.stack([poly, np.roll(poly, -1, axis=0)], axis=1)


def _without_faults(world: dict) -> dict:
    scenario = {k: v for k, v in world.get("scenario", {}).items() if k != "faults"}
    return {**world, "scenario": scenario}


def base_obstacles(w: World) -> np.ndarray:
    """(S, 2, 2): walls, cabinet edges, closed doors and scenario objects (request doors open)."""
    segs = [w.map.solid_faces()]
    if len(w.scenario.closed_doors):
        segs.append(w.map.door_segments()[list(w.scenario.closed_doors)].astype(float))
    segs += [_edges(p) for p in w.scenario.objects]
    return np.concatenate(segs).reshape(-1, 2, 2)


def flood(w: World, extra: np.ndarray | None = None, radius: float = FREE_RADIUS) -> FreeRegion:
    """Where a disc of `radius` reaches from the start area with `extra` faces (K, 2, 2) added."""
    obstacles = base_obstacles(w)
    if extra is not None and len(extra):
        obstacles = np.concatenate([obstacles, np.asarray(extra, dtype=float).reshape(-1, 2, 2)])
    return free_region(obstacles, w.map.start_area, radius, FREE_RESOLUTION)


def fault_faces(w: World, shut_doors=(), boxes=()) -> np.ndarray:
    segs = [w.map.door_segments()[[int(d)]].astype(float) for d in shut_doors] + [_edges(b) for b in boxes]
    return np.concatenate(segs).reshape(-1, 2, 2) if segs else np.zeros((0, 2, 2))


def unreachable(w: World, order, shut_doors=(), boxes=(), radius: float = FREE_RADIUS) -> list[int]:
    """The requested cabinets whose visit square a disc of `radius` cannot reach from the start
    area with `shut_doors` (indices into doors) and `boxes` (polygons) added to the obstacles."""
    region = flood(w, fault_faces(w, shut_doors, boxes), radius)
    return [c for c in dict.fromkeys(int(c) for c in order) if not region.meets(w.map.cabinet_visit_square(c))]


def cuts_off(w: World, faces: np.ndarray, radius: float = FREE_RADIUS, before: FreeRegion | None = None) -> bool:
    """Adding `faces` cuts reachable floor (farther than radius + CUT_OFF_MARGIN from them) off the start."""
    before = flood(w, None, radius) if before is None else before
    after = flood(w, faces, radius)
    rows, cols = np.nonzero(before.region)
    lost = ~after.contains(before.grid.centres(rows, cols))
    if not lost.any():
        return False
    near = clearance(before.grid, rasterise(before.grid, faces))
    return bool((near[rows[lost], cols[lost]] > radius + CUT_OFF_MARGIN).any())


def _cross(a, b, c, d) -> bool:
    """Segments ab and cd intersect (touching counts)."""
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    return o1 * o2 <= 0 and o3 * o4 <= 0


def _overlaps(poly_a: np.ndarray, poly_b: np.ndarray) -> bool:
    """Two convex polygons overlap (separating axis test)."""
    for poly in (poly_a, poly_b):
        for p, q in _edges(poly):
            n = np.array([q[1] - p[1], p[0] - q[0]])
            pa, pb = poly_a @ n, poly_b @ n
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def path_legs(path) -> np.ndarray:
    """(K, 2, 2) the legs of a person's walked path (a path of one point: that point, as a leg
    of length 0)."""
    pts = np.asarray(path, dtype=float).reshape(-1, 2)
    if len(pts) == 1:
        pts = np.vstack((pts, pts))
    return np.stack((pts[:-1], pts[1:]), axis=1)


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = 0.0 if not ab.any() else float(np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _distance(poly_a: np.ndarray, poly_b: np.ndarray) -> float:
    """Distance between two convex polygons (0 when they overlap)."""
    if _overlaps(poly_a, poly_b):
        return 0.0
    return min(_point_segment_distance(p, a, b) for one, other in ((poly_a, poly_b), (poly_b, poly_a))
               for p in one for a, b in _edges(other))


class _Site:
    """One world as the generator sees it: parsed, its route, its reachability discs."""

    def __init__(self, world: dict, order, bound: dict | None):
        self.w = parse_world(_without_faults(world), "<fault_gen>", "hospital")
        self.order = [int(c) for c in order]
        self.bound = hospital_bound(self.w, self.order) if bound is None else bound
        path = np.array(self.bound["path"], dtype=float).reshape(-1, 2)
        self.path = path
        self.cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]) \
            if len(path) else np.zeros(1)
        self.expected = self.eta(float(self.cum[-1]))
        self.visit_s = self._visit_arcs()
        sc = self.w.scenario
        self.start = np.array([sc.start.x, sc.start.y])
        self.squares = [self.w.map.cabinet_visit_square(i) for i in range(len(self.w.map.cabinets))]
        self.doors = self.w.map.door_segments().astype(float)
        self.shut = set(sc.closed_doors) | set(sc.request_doors)
        self.radii = [FREE_RADIUS] + ([STRICT_RADIUS] if not unreachable(self.w, self.order, radius=STRICT_RADIUS)
                                      else [])
        self._before: dict[float, FreeRegion] = {}
        self.placed_doors: list[int] = []
        self.placed_boxes: list[np.ndarray] = []

    def before(self, radius: float) -> FreeRegion:
        """The free region with the faults placed so far (kept)."""
        if radius not in self._before:
            self._before[radius] = flood(self.w, fault_faces(self.w, self.placed_doors, self.placed_boxes), radius)
        return self._before[radius]

    def eta(self, s: float) -> float:
        return FIRST_FIT_S + RATIO * s / PICO_TOP_SPEED

    def _visit_arcs(self) -> list[float]:
        out, k = [], 0
        for v in self.bound["visits"]:
            while k < len(self.path) and not np.allclose(self.path[k], v):
                k += 1
            out.append(float(self.cum[min(k, len(self.cum) - 1)]))
        return out

    def at(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """The route's point at arc length s and its unit direction there."""
        k = int(np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self.path) - 2))
        d = self.path[k + 1] - self.path[k]
        n = float(np.linalg.norm(d)) or 1.0
        return self.path[k] + d * (s - self.cum[k]) / n, d / n

    def crossings(self, door: int) -> list[float]:
        """Arc lengths at which the route passes through doorway `door`."""
        a, b = self.doors[door]
        out = []
        for k in range(len(self.path) - 1):
            p, q = self.path[k], self.path[k + 1]
            if _cross(p, q, a, b):
                mid = (a + b) / 2
                t = float(np.clip((mid - p) @ (q - p) / max((q - p) @ (q - p), 1e-12), 0.0, 1.0))
                out.append(float(self.cum[k] + t * (self.cum[k + 1] - self.cum[k])))
        return out

    def keeps_solvable(self, shut_doors=(), boxes=(), dead_end: bool = False) -> bool:
        """With the faults placed so far and these, every requested cabinet stays reachable
        and (unless `dead_end`) no floor that was reachable is cut off."""
        doors, boxes = self.placed_doors + list(shut_doors), self.placed_boxes + list(boxes)
        faces = fault_faces(self.w, doors, boxes)
        for r in self.radii:
            if unreachable(self.w, self.order, doors, boxes, r):
                return False
            if not dead_end and cuts_off(self.w, faces, r, self.before(r)):
                return False
        return True

    def place(self, shut_doors=(), boxes=()) -> None:
        """Faults that stand from now on: later checks count them, and floor they cut off."""
        self.placed_doors += [int(d) for d in shut_doors]
        self.placed_boxes += [np.asarray(b, dtype=float) for b in boxes]
        self._before.clear()

    def clear_spot(self, poly: np.ndarray) -> bool:
        """STOP_CLEAR from the start and from every visit square: where the robot stands and
        turns, an obstacle appearing (the simulator only waits until it would not touch the
        robot) could appear in the laser's blind spot, within the robot's turning circle."""
        return all(_distance(poly, other) >= STOP_CLEAR for other in [self.start[None]] + self.squares)

    def clearance_from_stops(self, points: np.ndarray) -> np.ndarray:
        """(N,): each point's distance to the start and to the nearest visit square (0 inside one)."""
        out = np.linalg.norm(points - self.start, axis=1)
        for sq in self.squares:
            a, b = sq, np.roll(sq, -1, axis=0)
            d = b - a
            t = np.clip(np.einsum("nkj,kj->nk", points[:, None] - a, d) / (d * d).sum(axis=1), 0.0, 1.0)
            edge = np.linalg.norm(points[:, None] - (a + t[..., None] * d), axis=2).min(axis=1)
            out = np.minimum(out, np.where(convex_contains(sq, points), 0.0, edge))
        return out

    def random_time(self, rng: np.random.Generator, lo: float = 0.0, hi: float = 0.6) -> float:
        return float(rng.uniform(max(5.0, lo * self.expected), max(6.0, hi * self.expected)))

    def before_arrival(self, rng: np.random.Generator, s: float) -> float:
        """A time shortly before the robot would be at arc length s."""
        return max(3.0, float(rng.uniform(0.5, 1.0)) * self.eta(s))


def _doors_by_preference(site: _Site, rng: np.random.Generator, allowed) -> list[tuple[int, list[float]]]:
    """Allowed doors, those the route passes through first, each group in random order."""
    doors = [int(d) for d in allowed]
    rng.shuffle(doors)
    routed = [(d, site.crossings(d)) for d in doors]
    return [x for x in routed if x[1]] + [x for x in routed if not x[1]]


def _door_shuts(site: _Site, rng):
    """Preference: a door on the route whose shutting cuts nothing off (the robot must go round),
    then one off the route, then (failing those) one off the route that shuts a dead end
    holding no requested cabinet (where the robot has no business)."""
    routed = _doors_by_preference(site, rng, [d for d in range(len(site.doors)) if d not in site.shut])
    choice = next(((d, c, "") for d, c in routed if site.keeps_solvable(shut_doors=[d])), None)
    if choice is None:
        choice = next(((d, c, ", shuts a dead end") for d, c in routed
                       if not c and site.keeps_solvable(shut_doors=[d], dead_end=True)), None)
    if choice is None:
        return None
    door, cross, note = choice
    site.place(shut_doors=[door])
    t = site.before_arrival(rng, cross[int(rng.integers(len(cross)))]) if cross else site.random_time(rng)
    mid = site.doors[door].mean(axis=0)
    where = "on the route" if cross else "off the route"
    return ({"close_door": [{"t": round(t, 2), "door": door}]},
            f"door_shuts: door {door} at ({mid[0]:.2f}, {mid[1]:.2f}) shuts at t={t:.1f} s ({where}{note})", t)


def _box(site: _Site, rng):
    """On the route between two cabinets (else anywhere on it), STOP_CLEAR from where the robot stops."""
    vs = site.visit_s
    along = np.arange(0.0, float(site.cum[-1]), 0.05)
    far = site.clearance_from_stops(np.array([site.at(s)[0] for s in along]).reshape(-1, 2)) \
        >= STOP_CLEAR + BOX_SIDE[1] / math.sqrt(2)
    between = far & (along >= (vs[0] if vs else 0.0))
    spots = along[between] if between.any() else along[far]
    if not len(spots):
        return None
    people = [p.path for p in site.w.scenario.people]
    base = site.before(FREE_RADIUS)
    for attempt in range(BOX_TRIES):
        s = float(spots[int(rng.integers(len(spots)))])
        p, d = site.at(s)
        reach = (0.3, 0.6, 0.0)[3 * attempt // BOX_TRIES]    # m off the route: on it, beside it (people)
        centre = p + np.array([-d[1], d[0]]) * float(rng.uniform(-reach, reach))
        side, a = float(rng.uniform(*BOX_SIDE)), float(rng.uniform(0.0, math.pi / 2))
        corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * side / 2
        rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        box = np.round(centre + corners @ rot.T, 4)
        cells = base.grid.polygon_mask(box)
        if not cells.any() or (cells & ~base.region).any() or not site.clear_spot(box):
            continue
        if any(_point_segment_distance(centre, q0, q1) < side / 2 + 0.3 for path in people
               for q0, q1 in path_legs(path)):
            continue
        if not site.keeps_solvable(boxes=[box]):
            continue
        site.place(boxes=[box])
        t0 = site.before_arrival(rng, s)
        t1 = max(site.w.scenario.time_limit, t0 + 1.0)
        return ({"block": [{"t0": round(t0, 2), "t1": round(t1, 2), "polygon": box.tolist()}]},
                f"box: {side:.2f} m box at ({centre[0]:.2f}, {centre[1]:.2f}) from t={t0:.1f} s on", t0)
    return None


def _person_in_doorway(site: _Site, rng):
    """In an open doorway (a request door failing that), the route's first, not one that shuts."""
    closed = set(site.w.scenario.closed_doors) | set(site.placed_doors)
    ordinary = [d for d in range(len(site.doors)) if d not in site.shut | closed]
    requests = [d for d in range(len(site.doors)) if d in site.shut and d not in closed]
    for door, cross in _doors_by_preference(site, rng, ordinary) + _doors_by_preference(site, rng, requests):
        mid = site.doors[door].mean(axis=0)
        k = np.arange(8) * math.pi / 4 + math.pi / 8
        octagon = np.round(mid + PERSON_RADIUS * np.column_stack([np.cos(k), np.sin(k)]), 4)
        if not site.clear_spot(octagon):
            continue
        t0 = site.before_arrival(rng, cross[int(rng.integers(len(cross)))]) if cross else site.random_time(rng)
        where = "on the route" if cross else "off the route"
        return ({"block": [{"t0": round(t0, 2), "t1": round(t0 + PERSON_S, 2), "polygon": octagon.tolist()}]},
                f"person_in_doorway: door {door} at ({mid[0]:.2f}, {mid[1]:.2f}), "
                f"t={t0:.1f}-{t0 + PERSON_S:.1f} s ({where})", t0)
    return None


def _invalid(site: _Site, rng):
    return {"laser_invalid": INVALID_SHARE}, f"invalid: {INVALID_SHARE:.0%} of the beams invalid", 0.0


def _dropout(site: _Site, rng):
    t0 = site.random_time(rng)
    return ({"laser_dropout": [[round(t0, 2), round(t0 + DROPOUT_S, 2)]]},
            f"dropout: no scans t={t0:.1f}-{t0 + DROPOUT_S:.1f} s", t0)


def _odometry_jump(site: _Site, rng):
    t = site.random_time(rng, 0.3, 0.6)
    phi = float(rng.uniform(0.0, 2 * math.pi))
    da = JUMP_RAD * (1.0 if rng.random() < 0.5 else -1.0)
    dx, dy = JUMP_M * math.cos(phi), JUMP_M * math.sin(phi)
    return ({"odometry_jump": [{"t": round(t, 2), "dx": round(dx, 4), "dy": round(dy, 4), "da": da}]},
            f"odometry_jump: ({dx:+.2f}, {dy:+.2f}) m, {da:+.2f} rad at t={t:.1f} s", t)


_MAKERS = {"invalid": _invalid, "dropout": _dropout, "odometry_jump": _odometry_jump,
           "door_shuts": _door_shuts, "box": _box, "person_in_doorway": _person_in_doorway}


def random_faults(world: dict, order, seed: int, kinds=ALL_KINDS, count: int | None = None,
                  bound: dict | None = None) -> dict:
    """A `scenario.faults` object for `world` (a hospital world dict; any faults it has are
    ignored) and the cabinet `order`: one fault of each of `kinds`, or, with `count`, of that
    many kinds drawn from them (a kind that finds no place gives way to the next drawn).
    `bound`: hospital_bound(world, order) when the caller has it. Keys `_kinds`, `_described`
    and `_starts` list what was placed, and when each fault begins. Deterministic in (world, order, seed)."""
    unknown = [k for k in kinds if k not in _MAKERS]
    if unknown:
        raise ValueError(f"unknown fault kinds {unknown} (known: {', '.join(ALL_KINDS)})")
    site = _Site(world, order, bound)
    todo = [k for k in ALL_KINDS if k in kinds]
    if count is not None:
        todo = [todo[i] for i in np.random.default_rng([seed, len(ALL_KINDS)]).permutation(len(todo))]
    faults: dict = {"_kinds": [], "_described": [], "_starts": []}
    for kind in todo:
        if count is not None and len(faults["_kinds"]) >= count:
            break
        made = _MAKERS[kind](site, np.random.default_rng([seed, ALL_KINDS.index(kind)]))
        if made is None:
            continue
        for key, value in made[0].items():
            faults[key] = faults.get(key, []) + value if isinstance(value, list) else value
        faults["_kinds"].append(kind)
        faults["_described"].append(made[1])
        faults["_starts"].append(round(made[2], 2))
    return faults


def with_faults(world: dict, faults: dict) -> dict:
    """A copy of the world dict with scenario.faults set."""
    return {**world, "scenario": {**world.get("scenario", {}), "faults": faults}}
