"""What stands on a hospital plan's floors: the start area, cabinets, furniture, unknown
boxes (scenario objects) and walking people, placed by rejection sampling from the seed.

All in the plan's grid cells (sim/hospital_layout.py: one cell 0.05 m, y up); people's
speed and radius are in m/s and m. Placement keeps free what the robot needs:

- a doorway's approach (DOOR_APPROACH either side of the wall, the doorway's width and
  DOOR_APPROACH_SIDE beyond each jamb) holds nothing;
- a cabinet stands CABINET_OFF_WALL off a room wall, its front (the side facing the
  room) first in its outline; its zone (the body, the visit square on its front and
  CABINET_APPROACH in front of that, CABINET_APPROACH_SIDE wider each side) holds nothing
  else;
- the start area (START_SIZE square) and START_KEEPOUT round it hold nothing;
- furniture (tables as four legs, boxes, free-form plants) stands only in rooms, about
  FURNITURE_FACES_PER_M2 faces of it per m² of the building times `furniture`, until a
  room is full. Every piece keeps FURNITURE_GAP (its bounding box) from every other and
  from the cabinets; it stands either that far from the walls too, or close to one
  (boxes touch it, their cells joining the wall's outline; plants keep PLANT_WALL_GAP),
  and then along that wall either as close to the next wall or that far from it. A robot
  (a 0.5 m disc) thus passes every gap that matters, and no piece can fence off a corner
  of floor it would fit in;
- objects stand in hallways against a side wall, leaving OBJECT_FREE_BESIDE across the
  hallway beside them, OBJECT_SPACING apart, clear of every person's path by the person's
  radius and PERSON_OBJECT_GAP;
- people walk the centre line of a hallway, staying PERSON_START_GAP from the start area.
Whether the result is solvable is decided afterwards on a raster (sim/hospital_check.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.hospital_layout import GRID, PLACE_TRIES, Plan, Rect

DOOR_APPROACH = 20                 # cells (1 m) either side of a doorway's wall
DOOR_APPROACH_SIDE = 6             # cells beyond each jamb
CABINET_SIZE = 8                   # cells: 0.4 m squares
CABINET_OFF_WALL = 1               # cells (0.05 m) between a cabinet's back and its wall
CABINET_CORNER_GAP = 8             # cells from a cabinet's side to the room's next wall
CABINET_APPROACH = 20              # cells of floor kept free in front of the visit square
CABINET_APPROACH_SIDE = 6
CABINETS_TOTAL = (3, 8)
CABINETS_PER_ROOM = (1, 2)
START_SIZE = 20                    # cells: a 1 m square
START_WALL_GAP = 4                 # cells between the start area and a wall
START_KEEPOUT = 6                  # cells round the start area kept free
START_IN_HALL_PROBABILITY = 0.75
START_JITTER = 0.1                 # m: the start pose within this of the area's centre (each axis)
FURNITURE_GAP = 12                 # cells (0.6 m), see above
TABLE_LENGTH = (16, 32)            # cells: 0.8-1.6 m
TABLE_WIDTH = (12, 20)
TABLE_LEG = (1, 2)                 # cells: legs 0.05-0.1 m square
BOX_SIZE = (6, 20)                 # cells: 0.3-1.0 m a side
BOX_AGAINST_WALL_PROBABILITY = 0.6
PLANT_SIZE = (6, 12)               # cells across: 0.3-0.6 m
PLANT_VERTICES = (6, 12)
PLANT_RADIUS_SHARE = (0.7, 1.0)    # of the plant's half size, per vertex
PLANT_ANGLE_JITTER = 0.3           # of the even angular spacing, per vertex
PLANT_WALL_GAP = 2                 # cells
PLANT_AGAINST_WALL_PROBABILITY = 0.5
# Faces of furniture per square metre of the building at furniture=1: with the walls' own
# faces, about the course maps' counts (27 x 14 m: 500-800 faces, 14 x 14 m: 300-500).
FURNITURE_FACES_PER_M2 = 1.4
FURNITURE_MIX = {"table": 0.4, "box": 0.2, "plant": 0.4}   # how often each piece is drawn
ROOM_FULL = 5                      # pieces in a row without a place: the room is full
TABLE_FACES, BOX_FACES = 16, 4     # faces a piece adds to the outline (a plant: its vertices)
OBJECT_SIZE = (0.3, 0.6)           # m a side
OBJECT_TILT = 0.3                  # rad at most
OBJECT_WALL_GAP = (0.03, 0.1)      # m between an object and its wall
OBJECT_FREE_BESIDE = 0.9           # m
OBJECT_SPACING = 1.0               # m between objects
OBJECTS_PER_M = 1 / 8.0            # objects per metre of hallway, at most
HALL_END_GAP = 0.6                 # m: objects and paths keep off a hallway's end walls
PEOPLE_DRAWN = (0, 2)
PERSON_SPEED = (0.3, 0.5)
PERSON_RADIUS = 0.2
PERSON_PATH = (2.5, 8.0)           # m long
PERSON_START_GAP = 1.0             # m
PERSON_OBJECT_GAP = 0.1            # m


def _overlaps(boxes: np.ndarray, box, gap: float = 0.0) -> bool:
    """Does `box` (x0, y0, x1, y1) come closer than `gap` to any of `boxes` (N, 4)?"""
    if len(boxes) == 0:
        return False
    b = np.asarray(box, dtype=float)
    apart = ((boxes[:, 0] >= b[2] + gap) | (b[0] >= boxes[:, 2] + gap)
             | (boxes[:, 1] >= b[3] + gap) | (b[1] >= boxes[:, 3] + gap))
    return not bool(np.all(apart))


def _inside(box, room: Rect, margin: float) -> bool:
    return (box[0] >= room.x0 + margin and box[1] >= room.y0 + margin
            and box[2] <= room.x1 - margin and box[3] <= room.y1 - margin)


def _box_segment_distance(box, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from an axis-aligned box to an axis-aligned segment a-b (cells)."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    dx = max(box[0] - hi[0], lo[0] - box[2], 0.0)
    dy = max(box[1] - hi[1], lo[1] - box[3], 0.0)
    return math.hypot(dx, dy)


def _side_frame(room: Rect, side: int):
    """A room wall as (origin, along, into the room, length), cells; into = along turned left."""
    frames = (((room.x0, room.y0), (1, 0), room.width), ((room.x1, room.y0), (0, 1), room.height),
              ((room.x1, room.y1), (-1, 0), room.width), ((room.x0, room.y1), (0, -1), room.height))
    origin, along, length = frames[side]
    return np.array(origin), np.array(along), np.array((-along[1], along[0])), length


def _local_box(origin, along, into, u0, u1, v0, v1):
    """The cell box spanned by [u0, u1] along a wall and [v0, v1] into the room."""
    corners = np.array([origin + u * along + v * into for u in (u0, u1) for v in (v0, v1)])
    return (*corners.min(axis=0), *corners.max(axis=0))


@dataclass
class Furnishing:
    start_area: Rect
    start: tuple[float, float, float]                   # cells, cells, rad
    cabinets: list[np.ndarray] = field(default_factory=list)   # (4, 2) int, front first, CCW
    blocks: list[Rect] = field(default_factory=list)    # table legs and boxes: cells of wall
    plants: list[np.ndarray] = field(default_factory=list)     # (k, 2) int outlines
    objects: list[np.ndarray] = field(default_factory=list)    # (4, 2) float cells
    people: list[dict] = field(default_factory=list)    # path (2, 2) cells, speed, radius


def door_approaches(plan: Plan) -> np.ndarray:
    """(D, 4) cell boxes: each doorway's gap grown by its approach across and beside it."""
    boxes = []
    for d in plan.doors:
        g = d.gap
        gx, gy = (DOOR_APPROACH, DOOR_APPROACH_SIDE) if d.vertical else (DOOR_APPROACH_SIDE, DOOR_APPROACH)
        boxes.append((g.x0 - gx, g.y0 - gy, g.x1 + gx, g.y1 + gy))
    return np.array(boxes, dtype=float).reshape(-1, 4)


def _place_start(rng: np.random.Generator, plan: Plan, keep: np.ndarray) -> Rect | None:
    in_hall = rng.random() < START_IN_HALL_PROBABILITY
    floors = plan.halls if in_hall else plan.rooms
    gap = START_WALL_GAP if in_hall else START_KEEPOUT
    for _ in range(PLACE_TRIES):
        f = floors[int(rng.integers(len(floors)))]
        if f.width < START_SIZE + 2 * gap or f.height < START_SIZE + 2 * gap:
            continue
        x = int(rng.integers(f.x0 + gap, f.x1 - gap - START_SIZE + 1))
        y = int(rng.integers(f.y0 + gap, f.y1 - gap - START_SIZE + 1))
        area = Rect(x, y, x + START_SIZE, y + START_SIZE)
        if not _overlaps(keep, (area.x0, area.y0, area.x1, area.y1)):
            return area
    return None


def _place_cabinets(rng: np.random.Generator, plan: Plan, keep: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """Cabinets against room walls; returns their outlines and the keep-outs grown by their zones."""
    wanted = int(rng.integers(CABINETS_TOTAL[0], min(CABINETS_TOTAL[1], 2 * len(plan.rooms)) + 1))
    cabinets = []
    for k in rng.permutation(len(plan.rooms)):
        room = plan.rooms[int(k)]
        for _ in range(min(int(rng.integers(CABINETS_PER_ROOM[0], CABINETS_PER_ROOM[1] + 1)), wanted - len(cabinets))):
            for _ in range(PLACE_TRIES):
                origin, along, into, length = _side_frame(room, int(rng.integers(4)))
                if length < 2 * CABINET_CORNER_GAP + CABINET_SIZE:
                    continue
                p = int(rng.integers(CABINET_CORNER_GAP, length - CABINET_CORNER_GAP - CABINET_SIZE + 1))
                back, front = CABINET_OFF_WALL, CABINET_OFF_WALL + CABINET_SIZE
                zone = _local_box(origin, along, into, p - CABINET_APPROACH_SIDE,
                                  p + CABINET_SIZE + CABINET_APPROACH_SIDE, 0,
                                  front + CABINET_SIZE + CABINET_APPROACH)
                if not _inside(zone, room, 0) or _overlaps(keep, zone):
                    continue
                # counter-clockwise (into = along turned left), starting with the front
                corners = [(p + CABINET_SIZE, front), (p, front), (p, back), (p + CABINET_SIZE, back)]
                cabinets.append(np.array([origin + u * along + v * into for u, v in corners], dtype=np.int64))
                keep = np.vstack([keep, zone])
                break
        if len(cabinets) == wanted:
            break
    return cabinets, keep


def _plant(rng: np.random.Generator, centre: np.ndarray, size: int) -> np.ndarray | None:
    """A free-form closed outline of 6-12 grid vertices about `size` cells across, or None
    when the snapped vertices do not make a simple star-shaped polygon round the centre."""
    n = int(rng.integers(PLANT_VERTICES[0], PLANT_VERTICES[1] + 1))
    step = 2 * math.pi / n
    jitter = rng.uniform(-PLANT_ANGLE_JITTER, PLANT_ANGLE_JITTER, n)
    angles = rng.uniform(0, 2 * math.pi) + step * (np.arange(n) + jitter)
    radii = size / 2 * rng.uniform(*PLANT_RADIUS_SHARE, n)
    pts = np.rint(centre + radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], 1)).astype(np.int64)
    seen = np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0])
    turn = np.mod(np.diff(np.append(seen, seen[0])), 2 * math.pi)
    # star-shaped round the centre, once, counter-clockwise: then the outline is simple
    if np.any(turn <= 1e-9) or np.any(turn >= math.pi) or abs(turn.sum() - 2 * math.pi) > 1e-6:
        return None
    if not PLANT_SIZE[0] <= np.ptp(pts, axis=0).max() <= PLANT_SIZE[1]:
        return None
    return pts


def _spot(rng: np.random.Generator, room: Rect, w: int, h: int, wall_gap: int | None):
    """A w x h cell box in the room: free-standing (FURNITURE_GAP from every wall) when
    wall_gap is None, else `wall_gap` off a drawn wall and, along it, either that close
    to the next wall (in the corner) or at least FURNITURE_GAP from it. A gap in between
    could leave a corner of floor a robot fits in but cannot get into."""
    if wall_gap is None:
        if room.width < w + 2 * FURNITURE_GAP or room.height < h + 2 * FURNITURE_GAP:
            return None
        x = int(rng.integers(room.x0 + FURNITURE_GAP, room.x1 - FURNITURE_GAP - w + 1))
        y = int(rng.integers(room.y0 + FURNITURE_GAP, room.y1 - FURNITURE_GAP - h + 1))
        return (x, y, x + w, y + h)
    origin, along, into, length = _side_frame(room, int(rng.integers(4)))
    if length < w + 2 * wall_gap:
        return None
    u = int(rng.integers(wall_gap, length - w - wall_gap + 1))
    if u < FURNITURE_GAP:
        u = wall_gap
    elif length - u - w < FURNITURE_GAP:
        u = length - w - wall_gap
    return _local_box(origin, along, into, u, u + w, wall_gap, wall_gap + h)


def _furnish_room(rng: np.random.Generator, room: Rect, keep: np.ndarray, placed: np.ndarray,
                  faces: float, out: Furnishing) -> np.ndarray:
    """Furniture in one room, drawn piece by piece (FURNITURE_MIX) until its outlines have
    about `faces` faces or ROOM_FULL pieces in a row found no place; `placed` holds the
    boxes of what stands already, returned grown."""
    kinds, weights = list(FURNITURE_MIX), np.array(list(FURNITURE_MIX.values()))
    spent, misses = 0, 0
    while spent < faces and misses < ROOM_FULL:
        kind = kinds[int(rng.choice(len(kinds), p=weights / weights.sum()))]
        misses += 1
        for _ in range(PLACE_TRIES):
            if kind == "table":
                a, b = (int(rng.integers(lo, hi + 1)) for lo, hi in (TABLE_LENGTH, TABLE_WIDTH))
                w, h = (a, b) if rng.random() < 0.5 else (b, a)
                box = _spot(rng, room, w, h, None)
            elif kind == "box":
                w, h = (int(rng.integers(BOX_SIZE[0], BOX_SIZE[1] + 1)) for _ in range(2))
                box = _spot(rng, room, w, h, 0 if rng.random() < BOX_AGAINST_WALL_PROBABILITY else None)
            else:
                w = h = int(rng.integers(PLANT_SIZE[0], PLANT_SIZE[1] + 1))
                box = _spot(rng, room, w, h, PLANT_WALL_GAP if rng.random() < PLANT_AGAINST_WALL_PROBABILITY else None)
            if box is None or _overlaps(keep, box) or _overlaps(placed, box, FURNITURE_GAP):
                continue
            x0, y0, x1, y1 = (int(v) for v in box)
            if kind == "table":
                leg = int(rng.integers(TABLE_LEG[0], TABLE_LEG[1] + 1))
                out.blocks += [Rect(x, y, x + leg, y + leg) for x in (x0, x1 - leg) for y in (y0, y1 - leg)]
                spent += TABLE_FACES
            elif kind == "box":
                out.blocks.append(Rect(x0, y0, x1, y1))
                spent += BOX_FACES
            else:
                plant = _plant(rng, np.array([(x0 + x1) / 2, (y0 + y1) / 2]), w)
                if plant is None:
                    continue
                out.plants.append(plant)
                box = (*plant.min(axis=0), *plant.max(axis=0))
                spent += len(plant)
            placed = np.vstack([placed, box])
            misses = 0
            break
    return placed


def _hall_axis(hall: Rect):
    """(along unit, across unit, start of the centre line, length, width) of a hallway, cells."""
    if hall.width >= hall.height:
        return np.array((1.0, 0.0)), np.array((0.0, 1.0)), np.array((hall.x0, hall.y0)), hall.width, hall.height
    return np.array((0.0, 1.0)), np.array((1.0, 0.0)), np.array((hall.x0, hall.y0)), hall.height, hall.width


def _wall_behind(solid: np.ndarray, hall: Rect, u0: float, u1: float, far_side: bool) -> bool:
    """Is there wall all along [u0, u1] of one side of a hallway (no doorway, no branch's mouth)?"""
    cells = np.arange(int(math.floor(u0)), int(math.ceil(u1)))
    if hall.width >= hall.height:
        return bool(np.all(solid[hall.y1 if far_side else hall.y0 - 1, hall.x0 + cells]))
    return bool(np.all(solid[hall.y0 + cells, hall.x1 if far_side else hall.x0 - 1]))


def _place_people(rng: np.random.Generator, plan: Plan, start: Rect, count: int) -> list[dict] | None:
    """`count` people walking stretches of hallways' centre lines, or None when they do not fit."""
    people = []
    end_gap, start_gap = HALL_END_GAP / GRID, (PERSON_START_GAP + PERSON_RADIUS) / GRID
    start_box = (start.x0, start.y0, start.x1, start.y1)
    for _ in range(count):
        for _ in range(PLACE_TRIES):
            along, across, corner, length, width = _hall_axis(plan.halls[int(rng.integers(len(plan.halls)))])
            span = length - 2 * end_gap
            walk = rng.uniform(*PERSON_PATH) / GRID
            if span < PERSON_PATH[0] / GRID:
                continue
            walk = min(walk, span)
            u0 = end_gap + rng.uniform(0, span - walk)
            mid = corner + across * width / 2
            a, b = mid + along * u0, mid + along * (u0 + walk)
            if _box_segment_distance(start_box, a, b) >= start_gap:
                people.append({"path": np.array([a, b]), "speed": float(rng.uniform(*PERSON_SPEED)),
                               "radius": PERSON_RADIUS})
                break
        else:
            return None
    return people


def _place_objects(rng: np.random.Generator, plan: Plan, solid: np.ndarray, keep: np.ndarray,
                   people: list[dict]) -> list[np.ndarray]:
    """Boxes the robot does not know, against hallway walls, leaving OBJECT_FREE_BESIDE beside them."""
    objects: list[np.ndarray] = []
    placed = np.zeros((0, 4))
    total = sum(_hall_axis(h)[3] for h in plan.halls) * GRID
    for _ in range(int(rng.integers(0, int(total * OBJECTS_PER_M) + 1))):
        for _ in range(PLACE_TRIES):
            hall = plan.halls[int(rng.integers(len(plan.halls)))]
            along, across, corner, length, width = _hall_axis(hall)
            size = rng.uniform(*OBJECT_SIZE, 2) / GRID
            tilt = rng.uniform(-OBJECT_TILT, OBJECT_TILT)
            c, s = math.cos(tilt), math.sin(tilt)
            local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * size / 2 @ np.array([[c, s], [-s, c]])
            lo, hi = local.min(axis=0), local.max(axis=0)     # (along, across) extents
            gap = rng.uniform(*OBJECT_WALL_GAP) / GRID
            if width - gap - (hi[1] - lo[1]) < OBJECT_FREE_BESIDE / GRID:
                continue
            end_gap = HALL_END_GAP / GRID
            if length - 2 * end_gap < hi[0] - lo[0]:
                continue
            u = rng.uniform(end_gap - lo[0], length - end_gap - hi[0])
            far_side = rng.random() < 0.5
            v = width - gap - hi[1] if far_side else gap - lo[1]
            poly = corner + np.outer(local[:, 0] + u, along) + np.outer(local[:, 1] + v, across)
            box = (*poly.min(axis=0), *poly.max(axis=0))
            if not _wall_behind(solid, hall, u + lo[0], u + hi[0], far_side):
                continue
            if _overlaps(keep, box) or _overlaps(placed, box, OBJECT_SPACING / GRID):
                continue
            clear = (PERSON_RADIUS + PERSON_OBJECT_GAP) / GRID
            if any(_box_segment_distance(box, *p["path"]) < clear for p in people):
                continue
            objects.append(poly)
            placed = np.vstack([placed, box])
            break
    return objects


def furnish(rng: np.random.Generator, plan: Plan, furniture: float, people: int | None) -> Furnishing | None:
    """Everything on the plan's floors, or None when this draw does not fit (draw again)."""
    keep = door_approaches(plan)
    start = _place_start(rng, plan, keep)
    if start is None:
        return None
    jitter = START_JITTER / GRID
    pose = (start.x0 + START_SIZE / 2 + rng.uniform(-jitter, jitter),
            start.y0 + START_SIZE / 2 + rng.uniform(-jitter, jitter), float(rng.uniform(-math.pi, math.pi)))
    out = Furnishing(start_area=start, start=pose)
    keep = np.vstack([keep, (start.x0 - START_KEEPOUT, start.y0 - START_KEEPOUT,
                             start.x1 + START_KEEPOUT, start.y1 + START_KEEPOUT)])
    out.cabinets, keep = _place_cabinets(rng, plan, keep)
    if len(out.cabinets) < CABINETS_TOTAL[0]:
        return None
    count = int(rng.integers(PEOPLE_DRAWN[0], PEOPLE_DRAWN[1] + 1)) if people is None else people
    placed_people = _place_people(rng, plan, start, count)
    if placed_people is None:
        return None
    out.people = placed_people
    out.objects = _place_objects(rng, plan, plan.solid(), keep, out.people)
    if furniture > 0:
        # cabinets stand like furniture: nothing else within FURNITURE_GAP of them either
        placed = np.array([(*c.min(axis=0), *c.max(axis=0)) for c in out.cabinets], dtype=float)
        budget = furniture * FURNITURE_FACES_PER_M2 * plan.length * plan.depth * GRID ** 2
        floor = sum(r.width * r.height for r in plan.rooms)
        for room in plan.rooms:
            placed = _furnish_room(rng, room, keep, placed, budget * room.width * room.height / floor, out)
    return out
