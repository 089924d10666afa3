"""Identify: corners (convex or concave as seen from the robot), doors, possible doors and
the exit, from the local map and the current scan.

The original detector needed two convex corners, or two loose ends facing each other,
and so missed the 2019 exit. Here any free wall end (loose, or a convex corner) pairs
with another free end *or with the nearest point of another wall* (a corridor flush with
a room corner), as long as the opening lies roughly in line with the wall it ends. Each
opening is then checked against the laser: a door is an opening the robot has seen
through, with the beams going on well past it.
"""
from __future__ import annotations

import math

import numpy as np

from emc.config import FeaturesConfig
from emc.geometry import Pose
from emc.perceptor.types import Corner, CornerKind, Door, Exit, LocalMap, Wall


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _closest_on_walls(p: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point of every wall (starts, ends: (K, 2)) nearest to p, and its parameter along
    the wall (0..1)."""
    ab = ends - starts
    t = np.clip(np.einsum("ij,ij->i", p - starts, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
    return starts + t[:, None] * ab, t


def find_corners(walls: list[Wall], robot_xy: np.ndarray, config: FeaturesConfig) -> list[Corner]:
    """Wall ends joined to another wall end within `corner_radius` form corners; the rest
    are loose ends, unless they touch the middle of another wall (a T: an overshooting
    room corner), which makes them neither."""
    corners: list[Corner] = []
    if not walls:
        return corners
    ends = np.array([[w.start, w.end] for w in walls]).reshape(-1, 2)      # row 2i+e: wall i end e
    owner = np.repeat(np.arange(len(walls)), 2)
    dist = np.hypot(*(ends[:, None, :] - ends[None, :, :]).transpose(2, 0, 1))
    dist[owner[:, None] == owner[None, :]] = np.inf
    used = np.zeros(len(ends), dtype=bool)
    for k in np.argsort(dist.min(axis=1)):
        if used[k]:
            continue
        j = int(np.argmin(np.where(used, np.inf, dist[k])))
        wi, ei = divmod(int(k), 2)
        if dist[k, j] <= config.corner_radius:
            wj, ej = divmod(j, 2)
            used[k] = used[j] = True
            corner = (ends[k] + ends[j]) / 2.0
            d1 = ends[k ^ 1] - ends[k]
            d2 = ends[j ^ 1] - ends[j]
            d1, d2 = d1 / np.hypot(*d1), d2 / np.hypot(*d2)
            if np.dot(d1, d2) < -math.cos(math.radians(config.straight_angle_deg)):
                continue  # two pieces of one straight wall: no corner
            v = robot_xy - corner
            inside = np.sign(_cross(d1, v)) == np.sign(_cross(d1, d2)) and np.sign(_cross(v, d2)) == np.sign(_cross(d1, d2))
            kind = CornerKind.CONCAVE if inside else CornerKind.CONVEX
            corners.append(Corner(corner, kind, (wi, wj), (ei, ej)))
        else:
            used[k] = True
            if not _touches_other_wall(ends[k], wi, walls, config.corner_radius):
                corners.append(Corner(ends[k].copy(), CornerKind.LOOSE, (wi,), (ei,)))
    return corners


def _touches_other_wall(point: np.ndarray, own: int, walls: list[Wall], radius: float) -> bool:
    starts = np.array([w.start for w in walls])
    ends = np.array([w.end for w in walls])
    nearest, _ = _closest_on_walls(point, starts, ends)
    dist = np.hypot(*(nearest - point).T)
    dist[own] = np.inf
    return bool(np.any(dist <= radius))


def find_openings(walls: list[Wall], corners: list[Corner], robot_xy: np.ndarray,
                  config: FeaturesConfig) -> list[Door]:
    """Doors and possible doors: free ends paired with free ends or with walls."""
    free = [c for c in corners if c.kind is not CornerKind.CONCAVE]
    if not free:
        return []
    starts = np.array([w.start for w in walls])
    ends = np.array([w.end for w in walls])
    free_xy = np.array([c.position for c in free])
    cos_in_line = math.cos(math.radians(config.in_line_deg))
    found: list[Door] = []
    for c in free:
        # partners: the other free ends not on c's walls, and the nearest inner point of every other wall
        others = [k for k, o in enumerate(free) if o is not c and not set(o.walls) & set(c.walls)]
        nearest, t = _closest_on_walls(c.position, starts, ends)
        on_wall = [i for i in np.flatnonzero((t > 0.0) & (t < 1.0)) if i not in c.walls]
        partners = np.concatenate((free_xy[others], nearest[on_wall])) if others or on_wall else np.empty((0, 2))
        kinds = [free[k].kind.value for k in others] + ["wall"] * len(on_wall)
        if not len(partners):
            continue
        gaps = partners - c.position
        widths = np.hypot(gaps[:, 0], gaps[:, 1])
        fits = (widths >= config.min_door_width) & (widths <= config.max_door_width)
        # a convex corner joins two walls: the opening may continue either one's line
        for wi, ei in (zip(c.walls, c.ends) if c.kind is CornerKind.CONVEX else [(c.walls[0], c.ends[0])]):
            outward = walls[wi].direction if ei == 1 else -walls[wi].direction
            in_line = fits & ((gaps @ outward) >= cos_in_line * np.maximum(widths, 1e-12))
            for k in np.flatnonzero(in_line):
                evidence = f"{c.kind.value}+{kinds[k]}"
                door = Door(c.position.copy(), partners[k].copy(), evidence == "convex+convex", evidence)
                normal = np.array((-gaps[k, 1], gaps[k, 0])) / widths[k]
                if np.dot(normal, robot_xy - door.centre) > 0:
                    normal = -normal                       # out of the room: away from the robot
                door.axis = normal
                found.append(door)
    return _dedupe(found, config.door_match_distance)


def _dedupe(doors: list[Door], distance: float) -> list[Door]:
    """One door per opening: keep the best evidence (certain first, then narrowest)."""
    doors = sorted(doors, key=lambda d: (not d.certain, d.width))
    kept: list[Door] = []
    for door in doors:
        if all(np.hypot(*(door.centre - k.centre)) > distance for k in kept):
            kept.append(door)
    return kept


def see_through(door: Door, scan_angles: np.ndarray, scan_ranges: np.ndarray, pose: Pose,
                config: FeaturesConfig) -> bool | None:
    """Look through the opening with this scan: True when most beams aimed through it go
    on well past it, False when most stop at it, None when too few beams aim through it."""
    inv = pose.inverse()
    a, b = inv.transform_points(np.array([door.a, door.b]))
    bearing_a, bearing_b = math.atan2(a[1], a[0]), math.atan2(b[1], b[0])
    span = (bearing_b - bearing_a + math.pi) % (2 * math.pi) - math.pi
    lo = bearing_a if span > 0 else bearing_b
    width = abs(span)
    shrink = width * config.see_through_margin
    rel = (scan_angles - lo - shrink + math.pi) % (2 * math.pi) - math.pi
    inside = (rel >= 0) & (rel <= width - 2 * shrink)
    if np.count_nonzero(inside) < config.see_through_min_beams:
        return None
    # distance along each beam to the opening's line
    e = b - a
    angles = scan_angles[inside]
    denom = np.cos(angles) * e[1] - np.sin(angles) * e[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t_line = (a[0] * e[1] - a[1] * e[0]) / denom
    # usable: a positive reading, or +inf (no return: the beam went on out of range); NaN,
    # -inf and 0 are no reading at all
    ranges = np.where((np.isfinite(scan_ranges[inside]) & (scan_ranges[inside] > 0)) | (scan_ranges[inside] == np.inf),
                      scan_ranges[inside], np.nan)
    valid = np.isfinite(t_line) & (t_line > 0) & ~np.isnan(ranges)
    if np.count_nonzero(valid) < config.see_through_min_beams:
        return None
    # open: the beams go on past the opening (into a corridor they soon meet its side
    # walls, so the depth asked for is small); shut: they stop on the opening's line
    count = np.count_nonzero(valid)
    beyond = ranges[valid] > t_line[valid] + config.see_through_depth
    stopped = np.abs(ranges[valid] - t_line[valid]) < config.shut_tolerance
    if np.count_nonzero(beyond) >= config.see_through_share * count:
        return True
    if np.count_nonzero(stopped) >= config.see_through_share * count:
        return False
    return None


GEOMETRY_SLACK = 0.03   # m: a pairing this much wider than the door kept is the same pairing, seen anew
GEOMETRY_STALE = 2.0    # s: a door's geometry not seen again for this long gives way to whatever pairs now


def track_doors(previous: list[Door], current: list[Door], votes: dict[int, bool | None], time: float,
                config: FeaturesConfig) -> list[Door]:
    """Carry doors and their votes over time, matching openings by their centres.

    A door takes the newest geometry when it is as narrow as the one it has (within
    GEOMETRY_SLACK; the same jambs seen again) or that one has not been seen for
    GEOMETRY_STALE (`last_seen` is when the geometry was last confirmed): one opening pairs
    its jamb with other ends or wall points too, wider and slanted, as walls come and go
    from scan to scan, and a narrow corridor's axis must not swing with them."""
    tracked = [d for d in previous]
    for k, door in enumerate(current):
        match = next((t for t in tracked if np.hypot(*(t.centre - door.centre)) <= config.door_match_distance), None)
        if match is None:
            match = door
            tracked.append(match)
            match.last_seen = time
        elif (door.width <= match.width + GEOMETRY_SLACK or (door.certain and not match.certain)
              or time - match.last_seen >= GEOMETRY_STALE):
            # the newest geometry, on the side of the room it was first seen from
            side = match.axis
            match.a, match.b, match.certain, match.evidence = door.a, door.b, door.certain or match.certain, door.evidence
            match.axis = door.axis if np.dot(door.axis, side) >= 0 else -door.axis
            match.last_seen = time
        vote = votes.get(k)
        if vote is True:
            match.open_votes += 1
        elif vote is False:
            match.closed_votes += 1
    return tracked


def find_exit(door: Door, walls: list[Wall], config: FeaturesConfig, prior: Exit | None = None) -> Exit:
    """The corridor behind a door: its walls run along the door's axis on either side of
    its centre. Their lateral offsets and directions refine the axis; how far they reach
    says how much of the corridor has been seen.

    `prior` is the exit found a moment ago: when the door's own geometry finds no corridor
    walls on both sides (one jamb paired with a point further along slants the door, and
    a slanted door misses a narrow corridor's walls) but the prior was found from them and
    lies at this door, the walls are looked for along the prior's axis instead, and the
    prior is kept if they are not found there either."""
    found = _corridor(door.centre, door.axis, door.width, walls, config)
    if found.open_end or prior is None or not prior.open_end \
            or np.hypot(*(prior.entrance - door.centre)) > config.door_match_distance:
        return found
    again = _corridor(prior.entrance, prior.axis, prior.width, walls, config)
    return again if again.open_end else prior


def _corridor(centre: np.ndarray, axis: np.ndarray, width: float, walls: list[Wall], config: FeaturesConfig) -> Exit:
    """The corridor along `axis` from an opening of `width` at `centre` (find_exit)."""
    across = np.array((-axis[1], axis[0]))
    half = width / 2.0
    sides: dict[int, list[tuple[float, float, float]]] = {-1: [], 1: []}
    reach = 0.0
    open_end = False
    for wall in walls:
        d = wall.direction
        if abs(np.dot(d, axis)) < math.cos(math.radians(config.corridor_angle_deg)):
            continue
        along = np.array([np.dot(wall.start - centre, axis), np.dot(wall.end - centre, axis)])
        if along.max() < config.corridor_min_depth:
            continue
        # the offset at the corridor's mouth: a long wall and an axis a few degrees apart
        # drift apart along the corridor, so its far end says little about the door
        mouth = wall.start if along[0] < along[1] else wall.end
        lateral = float(np.dot(mouth - centre, across))
        if abs(abs(lateral) - half) > config.corridor_lateral_tolerance:
            continue
        direction = d if np.dot(d, axis) > 0 else -d
        sides[1 if lateral > 0 else -1].append((lateral, math.atan2(direction[1], direction[0]), wall.length))
        reach = max(reach, float(along.max()))
    axis_angle = math.atan2(axis[1], axis[0])
    if sides[1] and sides[-1]:
        offsets = [np.average([s[0] for s in sides[k]], weights=[s[2] for s in sides[k]]) for k in (1, -1)]
        centre = centre + across * (offsets[0] + offsets[1]) / 2.0
        width = offsets[0] - offsets[1]
        angles = [s[1] for k in (1, -1) for s in sides[k]]
        weights = [s[2] for k in (1, -1) for s in sides[k]]
        axis_angle = math.atan2(np.average(np.sin(angles), weights=weights), np.average(np.cos(angles), weights=weights))
        open_end = True
    axis = np.array((math.cos(axis_angle), math.sin(axis_angle)))
    return Exit(np.array(centre, dtype=float), axis, float(width), reach, open_end)


def identify(local: LocalMap, pose: Pose, scan_angles: np.ndarray | None, scan_ranges: np.ndarray | None,
             time: float, config: FeaturesConfig, rejected: list[np.ndarray] = ()) -> LocalMap:
    """Corners, doors (tracked, with see-through votes from this scan) and the exit."""
    robot = np.array((pose.x, pose.y))
    corners = find_corners(local.walls, robot, config)
    openings = find_openings(local.walls, corners, robot, config)
    votes: dict[int, bool | None] = {}
    if scan_angles is not None:
        for k, door in enumerate(openings):
            votes[k] = see_through(door, scan_angles, scan_ranges, pose, config)
    doors = track_doors(local.doors, openings, votes, time, config)
    best = best_door(doors, rejected, config.door_match_distance)
    exit_ = find_exit(best, local.walls, config, local.exit) if best is not None else None
    return LocalMap(local.walls, corners, doors, exit_)


def best_door(doors: list[Door], rejected: list[np.ndarray] = (), reject_radius: float = 0.5) -> Door | None:
    """The open door with the most evidence that has not been ruled out."""
    candidates = [d for d in doors if d.is_open
                  and all(np.hypot(*(d.centre - r)) > reject_radius for r in rejected)]
    if not candidates:
        return None
    return max(candidates, key=lambda d: (d.open_votes - d.closed_votes, d.certain))
