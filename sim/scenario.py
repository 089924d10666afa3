"""The scenario: what only the simulator knows about a world (the `scenario` key of a world
file), its types and its checks. The robot's package (`emc`) never sees any of it: it is
handed the map keys alone (`emc.global_map`). See docs/world-format.md for the contract.

Every rejection is a `WorldFileError` naming the file, the key and the index.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from emc.geometry import Pose
from emc.global_map import (GlobalMap, Reader, convex_contains, frozen, map_free_region, polygon_centroid)
from emc.segments import segment_distance
from sim import realism

SCENARIO_KEYS = ("start", "closed_doors", "request_doors", "objects", "people", "finish_line", "laser", "odometry",
                 "time_limit", "faults", "footprint", "profile", "compute")
FAULT_KEYS = ("laser_dropout", "laser_invalid", "odometry_jump", "close_door", "block")
DEFAULT_TIME_LIMIT = {"escape": 300.0, "hospital": 600.0}
# The PICO outline as the 2019 simulator drew it (robot frame, x forward).
DEFAULT_FOOTPRINT = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])
# Upper bounds of the realism keys: beyond these a value is a typo, not a sensor.
MAX_RATE_HZ = 1000.0      # scans per second (sim.laser_rate_hz's own upper bound)
MAX_LATENCY = 1.0         # s
MAX_SWEEP_TIME = 1.0      # s
MAX_ODOMETRY_NOISE = 1.0  # std of a wheel's speed error as a fraction of its speed
MAX_REDRAW_S = 1e6        # s

@dataclass(frozen=True)
class LaserSpec:
    beams: int = 1000
    angle_min: float = -2.0
    angle_max: float = 2.0
    range_min: float = 0.01
    range_max: float = 10.0
    noise: float = 0.01
    # realism keys (docs/world-format.md): 0 / "uniform" is the ideal laser
    rate_hz: float = 0.0                # 0: the simulator's sim.laser_rate_hz
    latency: float = 0.0                # s from a scan's first beam to its first read
    sweep_time: float = 0.0             # s from the first beam to the last
    noise_model: str = "uniform"        # "uniform": U(-noise, noise); "gaussian": N(0, noise)
    mixed_pixels: float = 0.0           # share of edge beams that read between the two surfaces


@dataclass(frozen=True)
class OdometrySpec:
    drift: float = 0.002
    offset: Pose | None = None          # None: drawn from the seed
    noise: float = 0.0                  # std of each wheel's speed error per physics step, x |speed|
    redraw_s: float = 0.0               # s between fresh draws of the wheel mismatch (0: never)
    latency: float = 0.0                # s from a reading's pose to its first read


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
    profile: str = "ideal"              # what absent realism keys mean: "ideal" (off) or "pico"
    compute: str = "free"               # "charged": the stack's wall-clock compute time passes in the world


def parse_scenario(r: Reader, raw: Any, gmap: GlobalMap, challenge: str) -> Scenario:
    s = r.object(raw if raw is not None else {}, "scenario", SCENARIO_KEYS)
    profile = _choice(r, s.get("profile", "ideal"), "scenario.profile", realism.PROFILES)
    compute = _choice(r, s.get("compute", "free"), "scenario.compute", realism.COMPUTE_MODES)

    if "start" in s:
        start = r.pose(s["start"], "scenario.start")
    elif gmap.start_area is not None:
        c = polygon_centroid(gmap.start_area)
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
        objects.append(frozen(r.convex_polygon(o["polygon"], f"{w}.polygon")))

    people = []
    for k, p in enumerate(r.items(s.get("people", []), "scenario.people")):
        w = f"scenario.people[{k}]"
        p = r.object(p, w, ("path", "speed", "radius"), required=("path",))
        people.append(Person(path=frozen(r.xy_list(p["path"], f"{w}.path", min_len=1)),
                             speed=r.number(p.get("speed", 0.4), f"{w}.speed", lo=0.0, lo_open=True),
                             radius=r.number(p.get("radius", 0.2), f"{w}.radius", lo=0.0, lo_open=True)))

    finish_line = None
    if s.get("finish_line") is not None:
        finish_line = r.xy_list(s["finish_line"], "scenario.finish_line", min_len=2)
        if len(finish_line) != 2:
            r.fail("scenario.finish_line", f"expected [[x1, y1], [x2, y2]], got {len(finish_line)} points")
        if np.array_equal(finish_line[0], finish_line[1]):
            r.fail("scenario.finish_line", "its two ends coincide")
        finish_line = frozen(finish_line)
    elif challenge == "escape":
        r.fail("scenario.finish_line", "an escape world needs a finish line")

    time_limit = r.number(s.get("time_limit", DEFAULT_TIME_LIMIT[challenge]), "scenario.time_limit",
                          lo=0.0, lo_open=True)
    footprint = (r.convex_polygon(s["footprint"], "scenario.footprint") if "footprint" in s
                 else DEFAULT_FOOTPRINT.copy())
    _check_start(r, start, footprint, gmap, closed + requested, objects, people,
                 "start" in s and challenge == "hospital")

    return Scenario(start=start, closed_doors=closed, request_doors=requested, objects=tuple(objects), people=tuple(people),
                    finish_line=finish_line, laser=_parse_laser(r, s.get("laser", {}), profile),
                    odometry=_parse_odometry(r, s.get("odometry", {}), profile), time_limit=time_limit,
                    faults=_parse_faults(r, s.get("faults", {}), n_doors), footprint=frozen(footprint),
                    profile=profile, compute=compute)


def _choice(r: Reader, value: Any, where: str, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        r.fail(where, f"expected one of {', '.join(repr(a) for a in allowed)}, got {value!r}")
    return value


def _check_start(r: Reader, start: Pose, footprint: np.ndarray, gmap: GlobalMap, shut: tuple[int, ...],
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
        inside = convex_contains(body, faces.reshape(-1, 2))
        if gap.min() <= 0.0 or inside.any():
            k = int(np.argmin(gap.min(axis=0))) if gap.min() <= 0.0 else int(np.flatnonzero(inside)[0]) // 2
            r.fail(where, f"the robot's footprint there overlaps a face at ({faces[k, 0, 0]:g}, {faces[k, 0, 1]:g})-"
                          f"({faces[k, 1, 0]:g}, {faces[k, 1, 1]:g})")
        for o in objects:
            if convex_contains(o, body).any():
                r.fail(where, "the robot's footprint there overlaps a scenario object")
    for k, person in enumerate(people):
        centre = person.path[0]
        d = segment_distance(edges[:, 0], edges[:, 1], centre, centre).min()
        if d < person.radius or convex_contains(body, centre[None])[0]:
            r.fail(where, f"the robot's footprint there overlaps scenario.people[{k}] where they start")
    if in_region and gmap.start_area is not None:
        if not map_free_region(gmap, gmap.start_area).contains(np.array([[start.x, start.y]]))[0]:
            r.fail(where, f"({start.x:g}, {start.y:g}) lies outside the start area's free region")


def _with_defaults(r: Reader, raw: Any, where: str, spec: type, pico: dict, profile: str) -> dict:
    """The object at `where` (only `spec`'s keys), each absent key taking `spec`'s default, or
    under "pico" the PICO value from `pico` where it has one: keys given always win."""
    given = r.object(raw, where, tuple(spec.__dataclass_fields__))
    base = dict(spec().__dict__)
    if profile == "pico":
        base.update(pico)
    return {**base, **given}


def _parse_laser(r: Reader, raw: Any, profile: str = "ideal") -> LaserSpec:
    """The laser; every key the file leaves out takes the profile's value: LaserSpec's defaults
    under "ideal", `sim.realism.PICO_LASER` under "pico"."""
    w = "scenario.laser"
    d = _with_defaults(r, raw, w, LaserSpec, realism.PICO_LASER, profile)
    beams = d["beams"]
    if isinstance(beams, bool) or not isinstance(beams, int) or beams < 2:
        r.fail(f"{w}.beams", f"expected an integer >= 2, got {beams!r}")
    amin = r.number(d["angle_min"], f"{w}.angle_min")
    amax = r.number(d["angle_max"], f"{w}.angle_max")
    if not amin < amax:
        r.fail(f"{w}.angle_max", f"must be greater than angle_min ({amin:g}), got {amax:g}")
    rmin = r.number(d["range_min"], f"{w}.range_min", lo=0.0)
    rmax = r.number(d["range_max"], f"{w}.range_max")
    if not rmin < rmax:
        r.fail(f"{w}.range_max", f"must be greater than range_min ({rmin:g}), got {rmax:g}")
    noise = r.number(d["noise"], f"{w}.noise", lo=0.0)
    rate = r.number(d["rate_hz"], f"{w}.rate_hz", lo=0.0, hi=MAX_RATE_HZ)
    latency = r.number(d["latency"], f"{w}.latency", lo=0.0, hi=MAX_LATENCY)
    sweep = r.number(d["sweep_time"], f"{w}.sweep_time", lo=0.0, hi=MAX_SWEEP_TIME)
    if rate > 0 and sweep > 1.0 / rate:
        r.fail(f"{w}.sweep_time", f"a sweep of {sweep:g} s is longer than the scan period at rate_hz {rate:g}")
    model = _choice(r, d["noise_model"], f"{w}.noise_model", realism.NOISE_MODELS)
    mixed = r.number(d["mixed_pixels"], f"{w}.mixed_pixels", lo=0.0, hi=1.0)
    return LaserSpec(beams, amin, amax, rmin, rmax, noise, rate, latency, sweep, model, mixed)


def _parse_odometry(r: Reader, raw: Any, profile: str = "ideal") -> OdometrySpec:
    """The odometry; absent realism keys are 0 under "ideal", `sim.realism.PICO_ODOMETRY` under
    "pico" (drift and offset are not realism keys: the same defaults under both)."""
    w = "scenario.odometry"
    d = _with_defaults(r, raw, w, OdometrySpec, realism.PICO_ODOMETRY, profile)
    drift = r.number(d["drift"], f"{w}.drift", lo=0.0)
    offset = d["offset"]
    return OdometrySpec(drift, None if offset is None else r.pose(offset, f"{w}.offset"),
                        noise=r.number(d["noise"], f"{w}.noise", lo=0.0, hi=MAX_ODOMETRY_NOISE),
                        redraw_s=r.number(d["redraw_s"], f"{w}.redraw_s", lo=0.0, hi=MAX_REDRAW_S),
                        latency=r.number(d["latency"], f"{w}.latency", lo=0.0, hi=MAX_LATENCY))


def _parse_faults(r: Reader, raw: Any, n_doors: int) -> Faults:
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
        blocks.append(Block(t0, t1, frozen(r.convex_polygon(b["polygon"], f"{wb}.polygon"))))

    return Faults(dropout, invalid, tuple(jumps), tuple(closings), tuple(blocks))
