"""Hospital floor plans on a 0.05 m grid: hallways, rooms and the doorways between them.

Everything here is in grid cells (integers, one cell GRID = 0.05 m), in the plan's own
frame: the building's outer wall runs round [0, length] x [0, depth], the long side along
x. A plan is drawn as free rectangles (the hallways' and rooms' floors, between wall
faces) inside a solid block: whatever is not floor or a doorway is wall, so walls are
always WALL cells (0.2 m) thick and meet without seams.

How a plan is drawn (`draw_plan`):

- a main hallway (HALL_WIDTH) runs along x. With room for two rows of rooms it runs
  between them, else along one outer wall with one row beside it. Either end of a
  two-row plan may instead hold an end room across the whole depth, the hallway ending at
  its wall;
- a row at least BRANCH_MIN_DEPTH deep may be crossed by branch hallways, perpendicular
  dead ends from the main hallway to the outer wall (one per BRANCH_SPACING of length at
  most), which split the row into blocks;
- a block deep enough for two rooms may be split along its length into an inner strip
  (on the hallway) and an outer strip, whose rooms are reached through the inner rooms
  (or a branch hallway beside them); each strip is cut into rooms of at least
  ROOM_MIN_WIDTH;
- every room gets a doorway towards the hallway (to it directly, or to a room nearer it),
  and some rooms a second one (to the hallway again or to a neighbour), so that the door
  graph has cycles. Doorways that lie on a cycle may be `closed` (the rooms behind keep
  another way in); a few others are `requests` (shut until the robot asks).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GRID = 0.05                        # m per cell
WALL = 4                           # cells: walls are 0.2 m thick
HALL_WIDTH = (28, 40)              # cells: hallways 1.4-2.0 m wide (inclusive)
ROOM_MIN_DEPTH = 50                # cells: 2.5 m of floor from the hallway's wall
ROOM_MIN_WIDTH = 48                # cells: 2.4 m of floor along the hallway
ROOM_TYPICAL_WIDTH = (70, 110)     # cells of hallway one room takes, drawn per plan (3.5-5.5 m)
ROOMS_DRAWN = (4, 12)              # rooms in a plan when the caller does not say
ROOM_EVENNESS = 3.0                # Dirichlet weight of each room's share of a strip's spare length
STRIP_WEIGHT = (0.8, 1.2)          # random weight on a strip's length when rooms are handed out
HALL_POSITION = (0.25, 0.75)       # where the main hallway lies within the depth's spare room
BRANCH_MIN_DEPTH = 80              # cells: a row this deep may have branch hallways
BRANCH_SPACING = 240               # cells of row length per branch hallway at most (12 m)
SPLIT_PROBABILITY = 0.5            # a block deep enough for two strips is split
INNER_SHARE = (0.35, 0.65)         # the inner strip's share of a split block's depth
END_ROOM_PROBABILITY = 0.3         # per end of a two-row plan
END_ROOM_WIDTH = (ROOM_MIN_WIDTH, 120)
DOOR_WIDTH = (12, 20)              # cells: doorways 0.6-1.0 m (inclusive)
DOOR_MARGIN = 5                    # cells of wall kept between a doorway and a corner
DOOR_SEPARATION = 20               # cells of wall between two doorways in one wall
EXTRA_DOOR_SHARE = 3               # about one room in this many gets a second doorway
CLOSED_DOORS = (1, 2)              # closed doorways drawn per plan (as many as cycles allow)
REQUEST_PROBABILITY = 0.25         # an open doorway is a request door
PLACE_TRIES = 20                   # draws of a position before giving up on it

HALL = 0                           # node of the hallways in the door graph; room k is node k + 1


@dataclass(frozen=True)
class Rect:
    """Cells [x0, x1) x [y0, y1): a floor between wall faces, or any box of cells."""
    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def width(self) -> int:
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        return self.y1 - self.y0


@dataclass(frozen=True)
class Span:
    """A stretch of wall with floor on both sides: the wall's faces at `line` and
    `line + WALL` (x for a vertical wall, y for a horizontal one), [lo, hi) along it."""
    vertical: bool
    line: int
    lo: int
    hi: int


@dataclass(frozen=True)
class Door:
    """A doorway between nodes a and b: the gap [lo, hi) cut through a Span's wall."""
    a: int
    b: int
    vertical: bool
    line: int
    lo: int
    hi: int

    @property
    def gap(self) -> Rect:
        if self.vertical:
            return Rect(self.line, self.lo, self.line + WALL, self.hi)
        return Rect(self.lo, self.line, self.hi, self.line + WALL)

    @property
    def segment(self) -> tuple[tuple[int, int], tuple[int, int]]:
        """Jamb to jamb, in the middle of the wall's thickness."""
        mid = self.line + WALL // 2
        if self.vertical:
            return (mid, self.lo), (mid, self.hi)
        return (self.lo, mid), (self.hi, mid)


@dataclass(frozen=True)
class Plan:
    length: int                    # cells along x, outer faces of the outer wall
    depth: int                     # cells along y
    halls: tuple[Rect, ...]        # joined floors (the main hallway first)
    rooms: tuple[Rect, ...]
    doors: tuple[Door, ...]
    closed: tuple[int, ...]        # indices into doors
    requests: tuple[int, ...]

    def solid(self) -> np.ndarray:
        """(depth, length) bool, [iy, ix]: the walls, every doorway open."""
        solid = np.ones((self.depth, self.length), dtype=bool)
        for r in (*self.halls, *self.rooms, *(d.gap for d in self.doors)):
            solid[r.y0:r.y1, r.x0:r.x1] = False
        return solid


def shared_spans(a: Rect, b: Rect, shortest: int) -> list[Span]:
    """The wall between two floors one wall apart, if its stretch is at least `shortest`."""
    spans = []
    for first, second, vertical in ((a, b, True), (b, a, True), (a, b, False), (b, a, False)):
        if vertical and first.x1 + WALL == second.x0:
            lo, hi, line = max(a.y0, b.y0), min(a.y1, b.y1), first.x1
        elif not vertical and first.y1 + WALL == second.y0:
            lo, hi, line = max(a.x0, b.x0), min(a.x1, b.x1), first.y1
        else:
            continue
        if hi - lo >= shortest:
            spans.append(Span(vertical, line, lo, hi))
    return spans


def _split_lengths(rng: np.random.Generator, total: int, count: int, least: int) -> list[int]:
    """`count` lengths of at least `least` with `count - 1` walls between them, filling `total`."""
    spare = total - (count - 1) * WALL - count * least
    extra = np.floor(spare * rng.dirichlet(np.full(count, ROOM_EVENNESS))).astype(int)
    extra[: spare - int(extra.sum())] += 1
    return [least + int(e) for e in extra]


def _hall_and_rows(rng: np.random.Generator, length: int, depth: int):
    """The main hallway and the rows of rooms beside it, or None when the depth holds no row."""
    hall_width = int(rng.integers(HALL_WIDTH[0], HALL_WIDTH[1] + 1))
    inner = depth - 2 * WALL
    slack = inner - hall_width - 2 * WALL - 2 * ROOM_MIN_DEPTH
    x0, x1 = WALL, length - WALL
    ends: list[Rect] = []
    if slack >= 0:
        below = ROOM_MIN_DEPTH + int(round(rng.uniform(*HALL_POSITION) * slack))
        hy0 = WALL + below + WALL
        rows = [(WALL, hy0 - WALL, "below"), (hy0 + hall_width + WALL, depth - WALL, "above")]
        for side in ("left", "right"):
            if rng.random() >= END_ROOM_PROBABILITY:
                continue
            width = int(rng.integers(END_ROOM_WIDTH[0], END_ROOM_WIDTH[1] + 1))
            if x1 - x0 - width - WALL < 2 * ROOM_MIN_WIDTH + WALL:
                continue
            if side == "left":
                ends.append(Rect(x0, WALL, x0 + width, depth - WALL))
                x0 += width + WALL
            else:
                ends.append(Rect(x1 - width, WALL, x1, depth - WALL))
                x1 -= width + WALL
    elif inner - hall_width - WALL >= ROOM_MIN_DEPTH:
        hy0 = WALL
        rows = [(hy0 + hall_width + WALL, depth - WALL, "above")]
    else:
        return None
    hall = Rect(x0, hy0, x1, hy0 + hall_width)
    return hall, [(x0, x1, y0, y1, side) for y0, y1, side in rows], ends


def _branches(rng: np.random.Generator, hall: Rect, rows: list) -> tuple[list[Rect], list]:
    """Branch hallways across the deep rows, and the blocks they leave: (x0, x1, y0, y1, side)."""
    deep = [r for r in rows if r[3] - r[2] >= BRANCH_MIN_DEPTH]
    most = (hall.width // BRANCH_SPACING) if deep else 0
    cuts: dict[int, list[tuple[int, int]]] = {k: [] for k in range(len(rows))}
    branches = []
    for _ in range(int(rng.integers(0, most + 1))):
        k = rows.index(deep[int(rng.integers(len(deep)))])
        x0, x1, y0, y1, side = rows[k]
        width = int(rng.integers(HALL_WIDTH[0], HALL_WIDTH[1] + 1))
        lo, hi = x0 + ROOM_MIN_WIDTH + WALL, x1 - ROOM_MIN_WIDTH - WALL - width
        for _ in range(PLACE_TRIES):
            if hi < lo:
                break
            bx = int(rng.integers(lo, hi + 1))
            if all(bx + width + WALL + ROOM_MIN_WIDTH + WALL <= c0 or c1 + WALL + ROOM_MIN_WIDTH + WALL <= bx
                   for c0, c1 in cuts[k]):
                cuts[k].append((bx, bx + width))
                branches.append(Rect(bx, y0, bx + width, hall.y0) if side == "below"
                                else Rect(bx, hall.y1, bx + width, y1))
                break
    blocks = []
    for k, (x0, x1, y0, y1, side) in enumerate(rows):
        edges = [x0]
        for c0, c1 in sorted(cuts[k]):
            edges += [c0 - WALL, c1 + WALL]
        edges.append(x1)
        blocks += [(edges[i], edges[i + 1], y0, y1, side) for i in range(0, len(edges), 2)]
    return branches, blocks


def _strips(rng: np.random.Generator, blocks: list) -> list[tuple[int, int, int, int]]:
    """Each block as one strip of rooms, or split into an inner and an outer strip."""
    strips = []
    for x0, x1, y0, y1, side in blocks:
        depth = y1 - y0
        if depth >= 2 * ROOM_MIN_DEPTH + WALL and rng.random() < SPLIT_PROBABILITY:
            inner = int(round(rng.uniform(*INNER_SHARE) * (depth - WALL)))
            inner = min(max(inner, ROOM_MIN_DEPTH), depth - WALL - ROOM_MIN_DEPTH)
            if side == "below":   # the hallway is above: the inner strip is the upper part
                strips += [(x0, x1, y1 - inner, y1), (x0, x1, y0, y1 - inner - WALL)]
            else:
                strips += [(x0, x1, y0, y0 + inner), (x0, x1, y0 + inner + WALL, y1)]
        else:
            strips.append((x0, x1, y0, y1))
    return strips


def _room_counts(rng: np.random.Generator, strips: list, ends: int, rooms: int | None) -> list[int] | None:
    """Rooms per strip (the end rooms are one each), or None when the plan cannot hold them."""
    lengths = np.array([x1 - x0 for x0, x1, _, _ in strips])
    capacity = (lengths + WALL) // (ROOM_MIN_WIDTH + WALL)
    least, most = len(strips) + ends, int(capacity.sum()) + ends
    if rooms is None:
        typical = rng.uniform(*ROOM_TYPICAL_WIDTH)
        lo, hi = max(ROOMS_DRAWN[0], least), min(ROOMS_DRAWN[1], most)
        if lo > hi:
            return None
        rooms = min(max(int(round(lengths.sum() / typical)) + ends, lo), hi)
    if not least <= rooms <= most:
        return None
    counts = np.ones(len(strips), dtype=int)
    weight = lengths * rng.uniform(*STRIP_WEIGHT, len(strips))   # which strips take the extra rooms
    for _ in range(rooms - least):
        room_for_more = counts < capacity
        k = int(np.argmax(np.where(room_for_more, weight / counts, -1.0)))
        counts[k] += 1
    return [int(c) for c in counts]


def _door_on(rng: np.random.Generator, a: int, b: int, span: Span, doors: list[Door]) -> Door | None:
    """A doorway of drawn width somewhere on the span, clear of the doorways already in that wall."""
    space = span.hi - span.lo - 2 * DOOR_MARGIN
    if space < DOOR_WIDTH[0]:
        return None
    width = int(rng.integers(DOOR_WIDTH[0], min(DOOR_WIDTH[1], space) + 1))
    same_wall = [d for d in doors if d.vertical == span.vertical and d.line == span.line]
    for _ in range(PLACE_TRIES):
        lo = int(rng.integers(span.lo + DOOR_MARGIN, span.hi - DOOR_MARGIN - width + 1))
        if all(lo + width + DOOR_SEPARATION <= d.lo or d.hi + DOOR_SEPARATION <= lo for d in same_wall):
            return Door(a, b, span.vertical, span.line, lo, lo + width)
    return None


def _connected(n_nodes: int, doors: list[Door], skip: set[int]) -> bool:
    reached, frontier = {HALL}, [HALL]
    while frontier:
        node = frontier.pop()
        for k, d in enumerate(doors):
            if k in skip or node not in (d.a, d.b):
                continue
            other = d.b if d.a == node else d.a
            if other not in reached:
                reached.add(other)
                frontier.append(other)
    return len(reached) == n_nodes


def _doors(rng: np.random.Generator, halls: list[Rect], rooms: list[Rect]):
    """Doorways connecting every room to the hallway, some more, and which are closed or requests."""
    shortest = DOOR_WIDTH[0] + 2 * DOOR_MARGIN
    spans: dict[int, list[tuple[int, Span]]] = {k + 1: [] for k in range(len(rooms))}
    for k, room in enumerate(rooms):
        spans[k + 1] += [(HALL, s) for hall in halls for s in shared_spans(room, hall, shortest)]
        spans[k + 1] += [(j + 1, s) for j, other in enumerate(rooms) if j != k
                         for s in shared_spans(room, other, shortest)]
    doors: list[Door] = []
    connected = {HALL}
    while len(connected) < len(rooms) + 1:
        grown = False
        for node in (k + 1 for k in range(len(rooms))):
            if node in connected:
                continue
            ways = [(other, s) for other, s in spans[node] if other in connected]
            for pick in rng.permutation(len(ways)):
                door = _door_on(rng, node, ways[pick][0], ways[pick][1], doors)
                if door is not None:
                    doors.append(door)
                    connected.add(node)
                    grown = True
                    break
        if not grown:
            return None
    extra, added = int(rng.integers(1, max(2, len(rooms) // EXTRA_DOOR_SHARE) + 1)), 0
    for node in (int(k) + 1 for k in rng.permutation(len(rooms))):
        if added == extra:
            break
        for pick in rng.permutation(len(spans[node])):
            other, span = spans[node][pick]
            door = _door_on(rng, node, other, span, doors)
            if door is not None:
                doors.append(door)
                added += 1
                break
    closed: set[int] = set()
    target = int(rng.integers(CLOSED_DOORS[0], CLOSED_DOORS[1] + 1))
    for k in (int(k) for k in rng.permutation(len(doors))):
        if len(closed) < target and _connected(len(rooms) + 1, doors, closed | {k}):
            closed.add(k)
    open_doors = [k for k in range(len(doors)) if k not in closed]
    requests = [k for k in open_doors if rng.random() < REQUEST_PROBABILITY]
    if not requests and open_doors:
        requests = [open_doors[int(rng.integers(len(open_doors)))]]
    return doors, tuple(sorted(closed)), tuple(requests)


def draw_plan(rng: np.random.Generator, length: int, depth: int, rooms: int | None = None) -> Plan | None:
    """One floor plan of `length` x `depth` cells (length >= depth), with `rooms` rooms (drawn
    within ROOMS_DRAWN when None), or None when this draw cannot hold them (draw again)."""
    laid = _hall_and_rows(rng, length, depth)
    if laid is None:
        return None
    hall, rows, ends = laid
    branches, blocks = _branches(rng, hall, rows)
    strips = _strips(rng, blocks)
    counts = _room_counts(rng, strips, len(ends), rooms)
    if counts is None:
        return None
    room_rects = list(ends)
    for (x0, x1, y0, y1), count in zip(strips, counts):
        x = x0
        for width in _split_lengths(rng, x1 - x0, count, ROOM_MIN_WIDTH):
            room_rects.append(Rect(x, y0, x + width, y1))
            x += width + WALL
    halls = [hall, *branches]
    drawn = _doors(rng, halls, room_rects)
    if drawn is None:
        return None
    doors, closed, requests = drawn
    return Plan(length, depth, tuple(halls), tuple(room_rects), tuple(doors), closed, requests)
