"""Random escape rooms by the rules of the EMC 2019 escape room challenge.

The rules (shared/reference/PICO.md): a rectangular room of unknown size, one exit into a
corridor perpendicular to the wall and open at its far end, corridor 0.5 to 1.5 m wide,
the finish line at least 3 m into it, walls that need not be straight or meet exactly,
any start pose. `generate_room(seed)` draws one such world as a world-file dict (the
contract of shared/reference/world-format.md), the same dict for the same seed.

How a room is built, in the room's own frame (x along the width, y along the depth,
corners (0, 0), (W, 0), (W, D), (0, D) counter-clockwise), before the whole world is
turned and shifted so that no wall is axis-aligned:

- every side is a chain of 1-3 panels. A panel's direction deviates up to 2 degrees from
  its side, so a side wanders off its ideal line by a few cm; consecutive panels share
  their kink point or leave a gap of at most 1 cm (too narrow for any robot, but a laser
  beam gets through, as on a real hand-built set);
- the two walls at a corner are cut where their lines cross, and then one of them may
  overshoot the corner by up to 12 cm, a stub sticking out of the room;
- the corridor leaves through a gap in one side, perpendicular to it. Its two walls start
  exactly `width` apart (measured along that side) where the side's panels end. When it
  is flush with a corner, one of its walls is the continuation of the adjacent side;
- the finish line spans the corridor, 3.0-3.5 m past the corridor's mouth (its deepest
  start point), and the corridor goes on 1-2 m beyond it, open at the end.

Walls are zero-thickness faces, like maps/escape_2019.json.
"""
from __future__ import annotations

import math

import numpy as np

from sim.bound import min_distance_to_walls

# The rules, as drawn here
WIDTH_RANGE = (3.0, 6.0)          # room size along x (m)
DEPTH_RANGE = (3.0, 5.5)          # room size along y (m)
CORRIDOR_WIDTH_RANGE = (0.55, 1.4)
FINISH_RANGE = (3.0, 3.5)         # finish line distance past the corridor's mouth
BEYOND_FINISH_RANGE = (1.0, 2.0)  # corridor length past the finish line
FLUSH_PROBABILITY = 0.25          # corridor flush with a room corner
START_CLEARANCE = 0.5             # start at least this far from every wall
OFFSET_RANGE = 5.0                # the room's centre lands anywhere in [-5, 5]^2

# Crooked walls
MAX_PANELS = 3
MAX_PANEL_TILT = math.radians(2.0)
MIN_PANEL_LENGTH = 0.8            # a side is only split if its panels stay this long
MAX_WANDER = 0.12                 # a side stays within this of its ideal line (keeps the room
                                  # near its nominal size and the corner cuts small)
KINK_GAP_PROBABILITY = 0.25
KINK_GAP_RANGE = (0.002, 0.01)
CORNER_MARGIN = 0.3               # a corridor not flush with a corner keeps this much wall beside it

# Corner overshoots
STUB_PROBABILITY = 0.6
STUB_RANGE = (0.01, 0.12)

DECIMALS = 6                      # coordinates in the file are rounded to a micrometre

SIDE_NAMES = ("south (y=0)", "east (x=W)", "north (y=D)", "west (x=0)")


def _rot90(v: np.ndarray) -> np.ndarray:
    return np.array([-v[1], v[0]])


def _line_intersection(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Where the line through a, b crosses the line through c, d (never parallel here: the
    two walls of a corner are within a few degrees of perpendicular)."""
    r, s = b - a, d - c
    t = ((c[0] - a[0]) * s[1] - (c[1] - a[1]) * s[0]) / (r[0] * s[1] - r[1] * s[0])
    return a + t * r


class _Side:
    """One side of the room: its ideal line from corner `a` along `e` (length `length`),
    `m` the normal into the room; panels are built in (u, v) = (along, into the room)."""

    def __init__(self, a: np.ndarray, b: np.ndarray):
        self.a = a
        self.length = float(np.linalg.norm(b - a))
        self.e = (b - a) / self.length
        self.m = _rot90(self.e)            # counter-clockwise corners: the room is on the left
        self.segments: list[list[np.ndarray]] = []   # [start, end] in room coordinates, in order

    def xy(self, u: float, v: float) -> np.ndarray:
        return self.a + u * self.e + v * self.m

    def uv(self, p: np.ndarray) -> tuple[float, float]:
        d = p - self.a
        return float(d @ self.e), float(d @ self.m)


def _build_piece(rng: np.random.Generator, side: _Side, ua: float, ub: float, panels: int,
                 v_start: float | None = None) -> list[list[np.ndarray]]:
    """The panels of one stretch [ua, ub] of a side: `panels` panels with kinks near equal
    spacing, each tilted up to MAX_PANEL_TILT, redrawn until the stretch stays within
    MAX_WANDER of the ideal line. Returns their segments (start, end) in room coordinates."""
    span = ub - ua
    for _ in range(1000):
        jitter = rng.uniform(-0.15, 0.15, panels - 1) / panels
        cuts = ua + span * np.concatenate([[0.0], np.arange(1, panels) / panels + jitter, [1.0]])
        tilt = rng.uniform(-MAX_PANEL_TILT, MAX_PANEL_TILT, panels)
        v0 = rng.uniform(-0.02, 0.02) if v_start is None else v_start
        v = v0 + np.concatenate([[0.0], np.cumsum(np.diff(cuts) * np.tan(tilt))])
        if np.all(np.abs(v) <= MAX_WANDER):
            break
    else:  # practically unreachable: a straight stretch on the ideal line
        cuts, tilt, v = np.array([ua, ub]), np.zeros(1), np.zeros(2)
    segments = []
    for k in range(len(tilt)):
        start = side.xy(cuts[k], v[k])
        if k > 0 and rng.random() < KINK_GAP_PROBABILITY:
            # leave a crack at the kink: the panel starts a little further along itself
            gap = rng.uniform(*KINK_GAP_RANGE)
            start = start + gap * (side.e * math.cos(tilt[k]) + side.m * math.sin(tilt[k]))
        segments.append([start, side.xy(cuts[k + 1], v[k + 1])])
    return segments


def _panel_count(rng: np.random.Generator, span: float) -> int:
    most = max(1, min(MAX_PANELS, int(span // MIN_PANEL_LENGTH)))
    return int(rng.integers(1, most + 1))


def generate_room(seed: int, laser: dict | None = None,
                  corridor_width: float | tuple[float, float] | None = None) -> dict:
    """A random escape world (a world-file dict) by the 2019 rules; the same dict for the same
    seed. `laser`, when given, becomes scenario.laser (e.g. the real PICO's
    {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}). `corridor_width`, a width (m)
    or a (min, max) range to draw it from, replaces CORRIDOR_WIDTH_RANGE (the rules allow
    0.5-1.5 m); the draw takes the same place in the seed's random stream, so everything
    else drawn before it is the same room (None: the room of the seed, unchanged)."""
    if corridor_width is None:
        width_range = CORRIDOR_WIDTH_RANGE
    elif isinstance(corridor_width, (int, float)):
        width_range = (float(corridor_width), float(corridor_width))
    else:
        width_range = (float(corridor_width[0]), float(corridor_width[1]))
    if not 0.0 < width_range[0] <= width_range[1]:
        raise ValueError(f"corridor_width: {corridor_width!r} is not a width or a (min, max) range")
    rng = np.random.default_rng(seed)
    width = float(rng.uniform(*WIDTH_RANGE))
    depth = float(rng.uniform(*DEPTH_RANGE))
    corners = [np.array(c, dtype=float) for c in ((0, 0), (width, 0), (width, depth), (0, depth))]
    sides = [_Side(corners[k], corners[(k + 1) % 4]) for k in range(4)]

    exit_side = int(rng.integers(4))
    corridor_width = float(rng.uniform(*width_range))
    flush = None                                 # None, "start" or "end" corner of exit_side
    if rng.random() < FLUSH_PROBABILITY:
        flush = "start" if rng.random() < 0.5 else "end"
    finish_in = float(rng.uniform(*FINISH_RANGE))
    beyond = float(rng.uniform(*BEYOND_FINISH_RANGE))

    # The plain sides first: the flush corridor wall continues a neighbour's panel end.
    for k, side in enumerate(sides):
        if k != exit_side:
            side.segments = _build_piece(rng, side, 0.0, side.length, _panel_count(rng, side.length))

    # The exit side: wall, gap, wall (or one wall when flush). The gap is [g0, g1] in u.
    s = sides[exit_side]
    if flush == "start":
        # the previous side's last panel ends on this side's ideal line: its end is the gap's edge
        g0 = s.uv(sides[(exit_side - 1) % 4].segments[-1][1])[0]
        g1 = g0 + corridor_width
        pieces = [(g1, s.length)]
    elif flush == "end":
        g1 = s.uv(sides[(exit_side + 1) % 4].segments[0][0])[0]
        g0 = g1 - corridor_width
        pieces = [(0.0, g0)]
    else:
        g0 = float(rng.uniform(CORNER_MARGIN, s.length - corridor_width - CORNER_MARGIN))
        g1 = g0 + corridor_width
        pieces = [(0.0, g0), (g1, s.length)]
    # 1-3 panels for the whole side: the gap already splits it, extra kinks go to the longest piece
    counts = [1] * len(pieces)
    longest = int(np.argmax([b - a for a, b in pieces]))
    span = pieces[longest][1] - pieces[longest][0]
    counts[longest] = max(1, min(_panel_count(rng, span), MAX_PANELS - (len(pieces) - 1)))
    for (ua, ub), n in zip(pieces, counts):
        s.segments += _build_piece(rng, s, ua, ub, n)

    # Corners: cut the two walls where their lines cross, then maybe let one overshoot.
    skip = {"start": (exit_side - 1) % 4, "end": exit_side}.get(flush)   # no corner at a flush exit
    stubs = 0
    for k in range(4):
        if k == skip:
            continue
        last, first = sides[k].segments[-1], sides[(k + 1) % 4].segments[0]
        corner = _line_intersection(last[0], last[1], first[0], first[1])
        last[1], first[0] = corner, corner.copy()
        if rng.random() < STUB_PROBABILITY:
            stub = float(rng.uniform(*STUB_RANGE))
            stubs += 1
            if rng.random() < 0.5:
                last[1] = corner + stub * (last[1] - last[0]) / np.linalg.norm(last[1] - last[0])
            else:
                first[0] = corner - stub * (first[1] - first[0]) / np.linalg.norm(first[1] - first[0])

    # The corridor: its walls start where the exit side's panels meet the gap.
    if flush == "start":
        mouth0 = sides[(exit_side - 1) % 4].segments[-1][1]
        mouth1 = s.segments[0][0]
    elif flush == "end":
        mouth0 = s.segments[-1][1]
        mouth1 = sides[(exit_side + 1) % 4].segments[0][0]
    else:
        n_first = counts[0]
        mouth0, mouth1 = s.segments[n_first - 1][1], s.segments[n_first][0]
    # Depths out of the room (-v); the mouth is the deeper of the two wall starts, so that the
    # finish line is at least `finish_in` past both.
    mouth = max(-s.uv(mouth0)[1], -s.uv(mouth1)[1])
    v_finish, v_end = -(mouth + finish_in), -(mouth + finish_in + beyond)
    corridor = [[mouth0.copy(), s.xy(g0, v_end)], [mouth1.copy(), s.xy(g1, v_end)]]
    finish = [s.xy(g0, v_finish), s.xy(g1, v_finish)]

    # Turn and shift the whole world about the origin, the room's centre first put on it.
    theta = float(rng.uniform(0.0, 2 * math.pi))
    shift = rng.uniform(-OFFSET_RANGE, OFFSET_RANGE, 2)
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    centre = np.array([width / 2, depth / 2])

    def world_xy(p: np.ndarray) -> tuple[float, float]:
        q = rot @ (p - centre) + shift
        return round(float(q[0]), DECIMALS), round(float(q[1]), DECIMALS)

    # Points, shared where walls share an end (kinks, corridor mouths, room corners).
    points: list[tuple[float, float]] = []
    index: dict[tuple[float, float], int] = {}

    def point(p: np.ndarray) -> int:
        key = world_xy(p)
        if key not in index:
            index[key] = len(points)
            points.append(key)
        return index[key]

    room_walls = [seg for side in sides for seg in side.segments]
    walls = [[point(a), point(b)] for a, b in room_walls + corridor]
    segs = np.array([[points[i], points[j]] for i, j in walls], dtype=float)

    # The start: anywhere in the room at least START_CLEARANCE from every wall (checked on the
    # rounded walls of the file itself), any heading.
    for _ in range(10000):
        local = np.array([rng.uniform(START_CLEARANCE, width - START_CLEARANCE),
                          rng.uniform(START_CLEARANCE, depth - START_CLEARANCE)])
        x, y = world_xy(local)
        if min_distance_to_walls(np.array([x, y]), segs)[0] >= START_CLEARANCE:
            break
    else:  # cannot happen for rooms of at least 3 m x 3 m with sides within 12 cm of their line
        raise RuntimeError(f"room {seed}: no start pose {START_CLEARANCE} m clear of the walls")
    heading = float(rng.uniform(-math.pi, math.pi))

    if flush is None:
        where = f"the gap {g0:.2f}-{g1:.2f} m along it (counter-clockwise)"
    else:
        where = f"flush with its {'first' if flush == 'start' else 'last'} corner (counter-clockwise)"
    comment = (f"Generated escape room, seed {seed}: {width:.2f} m wide (x) x {depth:.2f} m deep (y) in "
               f"the room frame, turned {math.degrees(theta):.1f} deg and shifted ({shift[0]:.2f}, "
               f"{shift[1]:.2f}). {len(room_walls)} wall panels, {stubs} corner overshoots. Corridor "
               f"{corridor_width:.2f} m wide through the {SIDE_NAMES[exit_side]} wall, {where}; finish "
               f"line {finish_in:.2f} m into it, open {beyond:.2f} m beyond. Never handed to the robot.")
    scenario: dict = {"start": {"x": x, "y": y, "a": heading},
                      "finish_line": [list(world_xy(finish[0])), list(world_xy(finish[1]))]}
    if laser is not None:
        scenario["laser"] = dict(laser)
    return {"_comment": comment,
            "points": [{"x": px, "y": py} for px, py in points],
            "walls": walls,
            "scenario": scenario}


def describe(world: dict) -> str:
    """One line about an escape world dict, from its geometry (any world file, generated or
    not), with its _comment in front when it has one."""
    pts = np.array([[p["x"], p["y"]] for p in world["points"]], dtype=float)
    walls = world["walls"]
    used = pts[np.unique(np.array(walls).ravel())]
    sc = world.get("scenario", {})
    parts = [f"{len(walls)} walls within {np.ptp(used[:, 0]):.2f} x {np.ptp(used[:, 1]):.2f} m"]
    if "start" in sc:
        st = sc["start"]
        parts.append(f"start ({st['x']:.2f}, {st['y']:.2f}, {st['a']:+.2f} rad)")
    if sc.get("finish_line"):
        (x1, y1), (x2, y2) = sc["finish_line"]
        parts.append(f"finish line {math.hypot(x2 - x1, y2 - y1):.2f} m long at "
                     f"({(x1 + x2) / 2:.2f}, {(y1 + y2) / 2:.2f})")
    if "laser" in sc:
        las = sc["laser"]
        parts.append(f"laser {las.get('beams', 1000)} beams over "
                     f"[{las.get('angle_min', -2.0):g}, {las.get('angle_max', 2.0):g}] rad")
    line = "; ".join(parts)
    return f"{world['_comment']} [{line}]" if world.get("_comment") else line
