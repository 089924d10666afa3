"""Property-based tests (hypothesis): random and malformed input never crashes the stack.

- the map and world loader: a valid result or a `WorldFileError` whose message starts
  with the source name, never any other exception;
- the configuration: a `Config` or a `ConfigError`, never another exception;
- the perceptor: malformed laser scans (NaN, +-inf, 0, negative, huge ranges, all invalid,
  a single beam, a beam count that does not match the angles, float32 or float64) through
  its pure functions and through the Perceptor block's `step(world)`: no exception, and
  every output finite.

Deterministic (`derandomize=True`) and kept small: the whole file runs in well under a minute.
"""
from __future__ import annotations

import copy
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from conftest import CONFIG, FAR_FINISH_LINE, square_room
from emc import stack
from emc.config import Config, ConfigError, load_config
from emc.geometry import Pose
from emc.global_map import MAP_KEYS, WorldFileError, parse_map
from emc.io import LaserData, OdometryData
from emc.perceptor import localize
from emc.perceptor.features import identify
from emc.perceptor.hospital_map import off_doorways, seen_open, shut_doorways
from emc.perceptor.memory import with_hidden_side
from emc.segments import faces_near, point_segment_distance
from emc.perceptor.merge import merge
from emc.perceptor.proximity import close_proximity, in_blind_sector, remembered_walls, scan_points
from emc.perceptor.scan import fit_walls, scan_to_points
from emc.perceptor.types import LocalMap
from emc.world_model import Mode, WorldModel
from sim.scenario import SCENARIO_KEYS
from sim.world import parse_world

ROOT = Path(__file__).resolve().parent.parent
HOSPITAL_PATH = ROOT / "maps" / "hospital_2019.json"
HOSPITAL = json.loads(HOSPITAL_PATH.read_text())
SOURCE = "maps/fuzzed.json"


def fast(n: int):
    """Deterministic settings with n examples and no deadline (a shared CI machine is slow);
    one failure reported (the strict xfails below expect one exception type)."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None, report_multiple_bugs=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


# ---------------------------------------------------------------------------------------------
# JSON-like junk
# ---------------------------------------------------------------------------------------------

# floats and integers a world file may hold: NaN and infinities (Python's json reads them),
# huge, tiny, negative zero; integers from plausible indices to 64-bit extremes
_NUMBERS = st.one_of(
    st.integers(-3, 70),
    st.integers(-2 ** 63, 2 ** 63),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1, 0.0, -0.0, 0.5, 1e-300, 5e-324, 1e20, 1e308, -1e308,
                     math.nan, math.inf, -math.inf]),
)
_KEYS = st.sampled_from(["x", "y", "a", "t", "t0", "t1", "door", "polygon", "path", "speed", "radius",
                         "dx", "dy", "da", "beams", "_comment", ""]) | st.text(max_size=3)
_SCALARS = st.one_of(st.none(), st.booleans(), _NUMBERS, st.text(max_size=4))
JUNK = st.recursive(_SCALARS, lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(_KEYS, inner, max_size=4), max_leaves=10)


def _paths(value, prefix=()):
    """Every path (a tuple of keys and indices) into a JSON value, containers included."""
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(value, list):
        for k, v in enumerate(value):
            out.extend(_paths(v, prefix + (k,)))
    return out


def _small_escape_room() -> dict:
    """A small escape room using every scenario key: a doorway in the bottom wall (a gap
    between points 4 and 5), a door, a box, a person, faults, laser and odometry."""
    data = square_room(3.0, extra_points=[(1.0, 0.0), (2.0, 0.0)], doors=[[4, 5]],
                       start={"x": 1.5, "y": 2.0, "a": 0.3},
                       finish_line=FAR_FINISH_LINE, closed_doors=[], request_doors=[0],
                       objects=[{"polygon": [[2.2, 2.2], [2.6, 2.2], [2.6, 2.6], [2.2, 2.6]]}],
                       people=[{"path": [[0.5, 0.5], [0.5, 2.5]], "speed": 0.3, "radius": 0.2}],
                       laser={"beams": 200, "angle_min": -2.0, "angle_max": 2.0, "range_min": 0.01,
                              "range_max": 10.0, "noise": 0.01},
                       odometry={"drift": 0.001, "offset": {"x": 1.0, "y": 2.0, "a": 0.5}},
                       time_limit=60.0,
                       faults={"laser_dropout": [[1.0, 2.0]], "laser_invalid": 0.1,
                               "odometry_jump": [{"t": 3.0, "dx": 0.1, "dy": 0.0, "da": 0.1}],
                               "close_door": [{"t": 5.0, "door": 0}],
                               "block": [{"t0": 1.0, "t1": 4.0,
                                          "polygon": [[0.2, 2.6], [0.4, 2.6], [0.4, 2.8], [0.2, 2.8]]}]},
                       footprint=[[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])
    data["walls"] = [[0, 4], [5, 1], [1, 2], [2, 3], [3, 0]]
    return data


ESCAPE_ROOM = _small_escape_room()
BASES = {"hospital": HOSPITAL, "escape": ESCAPE_ROOM}
BASE_PATHS = {name: _paths(data) for name, data in BASES.items()}


def _get(data, path):
    for k in path:
        data = data[k]
    return data


@st.composite
def mutated_worlds(draw, name: str):
    """A copy of a valid world with one or two values replaced by junk, deleted, or a junk
    entry added to a list or an object."""
    data = copy.deepcopy(BASES[name])
    for _ in range(draw(st.integers(1, 2))):
        paths = _paths(data)
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add"]))
        if not path:  # the top level itself
            if action == "replace":
                return draw(JUNK)
            action = "add"
        parent = _get(data, path[:-1]) if path else None
        target = _get(data, path)
        if action == "replace":
            parent[path[-1]] = draw(JUNK)
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(target, list):
            target.insert(draw(st.integers(0, len(target))), draw(JUNK))
        elif isinstance(target, dict):
            target[draw(_KEYS)] = draw(JUNK)
        else:
            parent[path[-1]] = draw(JUNK)
    return data


def _loads_or_refuses(parse, data, challenge: str) -> None:
    """The property: a result, or a WorldFileError whose message starts with the source name."""
    try:
        parse(data, SOURCE, challenge)
    except WorldFileError as exc:
        assert str(exc).startswith(f"{SOURCE}: "), str(exc)


def test_the_bases_are_valid_worlds():
    for name, data in BASES.items():
        parse_world(copy.deepcopy(data), SOURCE, name)


_CHALLENGES = st.sampled_from(["escape", "hospital"])


@fast(150)
@given(data=st.one_of(JUNK, st.dictionaries(st.sampled_from(MAP_KEYS + ("_c", "bogus")), JUNK, max_size=6)),
       challenge=_CHALLENGES)
def test_parse_map_of_junk_loads_or_names_the_source(data, challenge):
    _loads_or_refuses(parse_map, data, challenge)


@fast(100)
@given(data=st.fixed_dictionaries({"points": JUNK, "walls": JUNK},
                                  optional={k: JUNK for k in MAP_KEYS if k not in ("points", "walls")}),
       challenge=_CHALLENGES)
def test_parse_world_of_junk_at_every_key_loads_or_names_the_source(data, challenge):
    _loads_or_refuses(parse_world, data, challenge)


@fast(100)
@given(scenario=st.dictionaries(st.sampled_from(SCENARIO_KEYS + ("bogus",)), JUNK, max_size=5),
       challenge=_CHALLENGES)
def test_parse_world_of_a_junk_scenario_loads_or_names_the_source(scenario, challenge):
    data = copy.deepcopy(BASES[challenge])
    data["scenario"] = scenario
    _loads_or_refuses(parse_world, data, challenge)


@fast(200)
@given(data=mutated_worlds("hospital"), challenge=_CHALLENGES)
def test_parse_world_of_a_mutated_hospital_loads_or_names_the_source(data, challenge):
    _loads_or_refuses(parse_world, data, challenge)


@fast(200)
@given(data=mutated_worlds("escape"), challenge=_CHALLENGES)
def test_parse_world_of_a_mutated_escape_room_loads_or_names_the_source(data, challenge):
    _loads_or_refuses(parse_world, data, challenge)


# Crashes the properties above once found, now refused with a WorldFileError: kept as examples.

def _hospital_with(mutate) -> dict:
    data = copy.deepcopy(HOSPITAL)
    mutate(data)
    return data


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_huge_coordinate_in_a_hospital_map_is_refused():
    data = _hospital_with(lambda d: d["points"][0].update(x=1e20))
    _loads_or_refuses(parse_world, data, "hospital")


def test_an_integer_beyond_any_float_is_refused():
    data = _hospital_with(lambda d: d["points"][0].update(x=10 ** 400))
    _loads_or_refuses(parse_world, data, "hospital")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_huge_polygon_vertex_is_refused():
    data = copy.deepcopy(ESCAPE_ROOM)
    data["scenario"]["objects"][0]["polygon"][0] = [1e308, 2.2]
    _loads_or_refuses(parse_world, data, "escape")


# ---------------------------------------------------------------------------------------------
# Configuration: random TOML overrides
# ---------------------------------------------------------------------------------------------

def _toml(value) -> str:
    """A TOML value (inline tables and arrays for containers)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {_toml(v)}" for k, v in value.items()) + "}"


_SECTIONS = {name: sorted(vars(getattr(CONFIG, name))) for name in vars(CONFIG)}
_TOML_SCALARS = st.one_of(
    st.booleans(), st.integers(-2 ** 70, 2 ** 70), st.integers(-2, 50),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 0.0, 2.5, 1e-300, 1e300, math.nan, math.inf]),
    st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=4))
_TOML_JUNK = st.recursive(_TOML_SCALARS, lambda inner: st.lists(inner, max_size=3)
                          | st.dictionaries(st.text("abc_", min_size=1, max_size=3), inner, max_size=3),
                          max_leaves=6)


@st.composite
def config_overrides(draw) -> dict:
    """{section: {key: value}}: mostly real sections and keys, now and then unknown ones or
    a section that is not a table; values junk or a plausible number."""
    out: dict = {}
    for _ in range(draw(st.integers(0, 4))):
        section = draw(st.sampled_from(sorted(_SECTIONS)) | st.sampled_from(["sim", "lopp", "loop.x"]))
        if section not in _SECTIONS or draw(st.integers(0, 9)) == 0:
            out[section] = draw(_TOML_JUNK)
            continue
        table = out.setdefault(section, {})
        if not isinstance(table, dict):
            continue
        for _ in range(draw(st.integers(1, 3))):
            key = draw(st.sampled_from(_SECTIONS[section]) | st.sampled_from(["bogus", "rate"]))
            table[key] = draw(_TOML_JUNK | st.floats(-5.0, 5.0) | st.integers(-2, 10))
    return out


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("properties")


@fast(150)
@given(override=config_overrides())
def test_a_random_config_override_is_a_config_or_a_config_error(workdir, override):
    path = workdir / "override.toml"
    path.write_text("".join(f"{json.dumps(k)} = {_toml(v)}\n" for k, v in override.items()), encoding="utf-8")
    try:
        config = load_config(path)
    except ConfigError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
        return
    assert isinstance(config, Config)
    for section, table in override.items():  # what it accepted, it took
        for key, value in table.items():
            got = getattr(getattr(config, section), key)
            assert got == value and math.isfinite(got)


@fast(50)
@given(text=st.text(max_size=60) | st.binary(max_size=60).map(lambda b: b.decode("latin-1")))
def test_a_config_file_of_random_text_is_a_config_or_a_config_error(workdir, text):
    path = workdir / "text.toml"
    path.write_text(text, encoding="utf-8")
    try:
        assert isinstance(load_config(path), Config)
    except ConfigError:
        pass


# ---------------------------------------------------------------------------------------------
# The perceptor: malformed laser scans
# ---------------------------------------------------------------------------------------------

def _first_scan(data: dict, challenge: str) -> LaserData:
    """What the simulated laser sees at the scenario's start (the robot standing still)."""
    from sim.simulator import Simulator
    sim = Simulator(parse_world(copy.deepcopy(data), SOURCE, challenge), 0, realtime=False)
    while True:
        sim.run_until(sim.time + 0.05)
        scan = sim.read_laser_data()
        if scan is not None:
            return scan


ESCAPE_MAP = json.loads((ROOT / "maps" / "escape_2019.json").read_text())
BASE_SCANS = {"escape": _first_scan(ESCAPE_MAP, "escape"), "hospital": _first_scan(HOSPITAL, "hospital")}
HOSPITAL_MAP = parse_map({k: v for k, v in HOSPITAL.items() if k != "scenario"}, str(HOSPITAL_PATH), "hospital")
HOSPITAL_START = Pose(**HOSPITAL["scenario"]["start"])
HOSPITAL_FIELD = localize.build_distance_field(localize.map_segments(HOSPITAL_MAP), CONFIG.localize.resolution,
                                               CONFIG.localize.margin)
HOSPITAL_DOORS = HOSPITAL_MAP.door_segments().astype(float)
# the hospital's walls near the start, in the robot's frame there: what `remembered_walls` gets
ROBOT_WALLS = HOSPITAL_START.inverse().transform_points(
    HOSPITAL_MAP.wall_segments().reshape(-1, 2).astype(float)).reshape(-1, 2, 2)

BAD = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, -1e30, 1e30, 1e300, 5e-324, 1e-6, 10.0, 10.000001, 60.0]


@st.composite
def laser_scans(draw, challenge: str | None = None, min_beams: int = 0) -> LaserData:
    """A scan of the escape room or the hospital seen from the start, made malformed: some or
    all beams NaN, +-inf, 0, negative or huge (in bursts or scattered), all invalid, one to
    six beams of anything, more or fewer beams than the header's angles say, another
    increment, another valid range, float32 or float64. At least `min_beams` beams (none: an
    empty scan is possible)."""
    base = BASE_SCANS[challenge or draw(st.sampled_from(sorted(BASE_SCANS)))]
    ranges = base.ranges.astype(np.float64)
    n = len(ranges)
    kind = draw(st.sampled_from(["corrupted", "corrupted", "corrupted", "all_invalid", "tiny", "clean"]))
    if kind == "tiny":
        ranges = np.array(draw(st.lists(st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(BAD),
                                        min_size=max(1, min_beams), max_size=6)), dtype=np.float64)
    elif kind == "all_invalid":
        bad = draw(st.lists(st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -1.0, 1e30, 1e-6]),
                            min_size=1, max_size=3))
        ranges = np.resize(np.array(bad), draw(st.sampled_from([k for k in (1, 2, 3, n) if k >= min_beams])))
    elif kind == "corrupted":
        rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
        values = np.array(draw(st.lists(st.sampled_from(BAD), min_size=1, max_size=4)))
        share = draw(st.sampled_from([0.001, 0.01, 0.1, 0.5, 0.9, 0.99, 1.0]))
        hit = rng.random(n) < share
        ranges[hit] = rng.choice(values, int(hit.sum()))
        if draw(st.booleans()):  # a burst: a run of beams all one bad value
            start, length = int(rng.integers(0, n)), int(rng.integers(1, n // 4))
            ranges[start:start + length] = values[0]
    inc, amin, amax = base.angle_increment, base.angle_min, base.angle_max
    if draw(st.integers(0, 3)) == 0:  # the beam count no longer matches the angles
        sizes = [k for k in (0, 1, 2, 3, 10, n // 2, n - 1, n + 1, 2 * n) if k >= min_beams]
        ranges = np.resize(ranges, draw(st.sampled_from(sizes)))
    if draw(st.integers(0, 5)) == 0:
        inc *= draw(st.sampled_from([0.001, 0.5, 2.0, 3.0]))
    rmin, rmax = draw(st.sampled_from([(base.range_min, base.range_max)] * 3 + [(0.0, 10.0), (0.2, 5.0), (0.01, 60.0)]))
    with np.errstate(over="ignore"):
        ranges = ranges.astype(draw(st.sampled_from([np.float32, np.float64])))
    return LaserData(rmin, rmax, amin, amax, inc, base.timestamp, ranges)


def _finite(a) -> bool:
    return bool(np.all(np.isfinite(np.asarray(a, dtype=float))))


def _assert_points(points) -> None:
    assert points.ndim == 2 and points.shape[1] == 2, points.shape
    assert _finite(points)


def _assert_local_map(local: LocalMap | None) -> None:
    if local is None:
        return
    for wall in local.walls:
        assert _finite(wall.start) and _finite(wall.end), wall
    for corner in local.corners:
        assert _finite(corner.position), corner
    for door in local.doors:
        assert _finite(door.a) and _finite(door.b) and (door.axis is None or _finite(door.axis)), door
    if local.exit is not None:
        e = local.exit
        assert _finite(e.entrance) and _finite(e.axis) and _finite([e.width, e.length_seen]), e


def _assert_world_finite(world: WorldModel) -> None:
    _assert_points(world.proximity)
    _assert_points(world.surroundings)
    for pose in (world.zero_pose, world.pose, world.map_pose, world.map_from_zero):
        assert pose is None or _finite(pose.as_tuple()), pose
    for wall in world.current_scan:
        assert _finite(wall.start) and _finite(wall.end), wall
    _assert_local_map(world.local_map)
    assert world.fit_score is None or not math.isnan(world.fit_score)


@fast(150)
@given(scan=laser_scans())
def test_the_perceptors_pure_functions_take_any_scan(scan):
    c = CONFIG
    points = scan_points(scan)
    _assert_points(points)
    _assert_points(scan_to_points(scan))
    near = close_proximity(points, c.perceptor.surroundings_radius)
    _assert_points(near)
    assert in_blind_sector(points, scan).shape == (len(points),)
    _assert_points(remembered_walls(ROBOT_WALLS, scan, c.perceptor.surroundings_radius, c.perceptor.memory_spacing))
    _assert_points(with_hidden_side(near, c.perceptor.memory_depth, c.perceptor.memory_depth_step))

    walls = fit_walls(scan, c.scan)
    for wall in walls:
        assert _finite(wall.start) and _finite(wall.end) and wall.n_points >= c.scan.min_points
    local = LocalMap()
    for t in range(c.merge.confirm_scans):  # confirmed walls: corners, doors and the exit are looked for
        local = merge(local, walls, Pose(0.01 * t, 0.0, 0.0), 0.05 * t, c.merge)
        local = identify(local, Pose(0.01 * t, 0.0, 0.0), scan.angles(), scan.ranges.astype(float), 0.05 * t,
                         c.features)
        _assert_local_map(local)

    # on the hospital map, as if standing at its start
    on_map = HOSPITAL_START.transform_points(points)
    assert shut_doorways(on_map, HOSPITAL_DOORS, c.perceptor.door_tolerance, c.perceptor.door_min_share,
                         c.perceptor.door_bin) <= set(range(len(HOSPITAL_DOORS)))
    assert off_doorways(on_map, HOSPITAL_DOORS, c.perceptor.door_tolerance).shape == (len(points),)
    alignment = localize.align(points[:: c.perceptor.align_beam_stride], HOSPITAL_FIELD, HOSPITAL_START, c.localize)
    assert _finite(alignment.pose.as_tuple()) and 0.0 <= alignment.inliers <= 1.0


# A crash the perceptor properties once found: `seen_open` took the beam spacing from
# scan_angles[1] - scan_angles[0], so a scan of one beam (or none) raised IndexError.
SINGLE_BEAM = LaserData(range_min=0.01, range_max=10.0, angle_min=-2.0, angle_max=2.0,
                        angle_increment=4.0 / 999, timestamp=0.05, ranges=np.array([1.2070891], dtype=np.float32))


@fast(100)
@given(scan=laser_scans("hospital"))
@example(scan=SINGLE_BEAM)
def test_seen_open_takes_any_scan(scan):
    opened = seen_open(HOSPITAL_START, HOSPITAL_DOORS, scan.angles(), scan.ranges.astype(float),
                       CONFIG.perceptor.door_open_depth)
    assert opened <= set(range(len(HOSPITAL_DOORS)))


def _tick(world: WorldModel, perceptor, scan: LaserData, mode: Mode, t: float, odom: tuple) -> None:
    """What the loop does for the perceptor in one tick: a new scan and odometry in, one step."""
    world.time, world.perceptor_mode = t, mode
    world.laser, world.laser_is_new = scan, True
    world.odometry, world.odometry_is_new = OdometryData(*odom, timestamp=t), True
    perceptor.step(world)
    _assert_world_finite(world)


def _perceptor(challenge: str):
    """The stack's perceptor block, built as emc/stack.py builds it."""
    perceptor = stack.build_blocks(challenge, CONFIG)[0]
    assert type(perceptor).__name__ == "Perceptor"
    return perceptor


def _odometry_steps(draw, count: int) -> list[tuple[float, float, float]]:
    steps = draw(st.lists(st.tuples(st.floats(-0.02, 0.02), st.floats(-0.02, 0.02), st.floats(-0.3, 0.3)),
                          min_size=count, max_size=count))
    out, x, y, a = [], 0.0, 0.0, 0.0
    for dx, dy, da in steps:
        x, y, a = x + dx, y + dy, a + da
        out.append((x, y, a))
    return out


@fast(60)
@given(data=st.data())
def test_the_escape_perceptor_steps_on_any_scans(data):
    perceptor, world = _perceptor("escape"), WorldModel()
    scans = data.draw(st.lists(laser_scans("escape"), min_size=2, max_size=6))
    clean = BASE_SCANS["escape"]
    # a few clean scans first (confirmed walls, doors to vote on), then the malformed ones
    scans = [clean] * data.draw(st.integers(0, CONFIG.merge.confirm_scans)) + scans
    for k, (scan, odom) in enumerate(zip(scans, _odometry_steps(data.draw, len(scans)))):
        _tick(world, perceptor, scan, Mode.MODE_INIT if k == 0 else Mode.MODE_EXECUTE, 0.05 * k, odom)


@fast(20)
@given(data=st.data())
def test_the_hospital_perceptor_fits_on_any_scans(data):
    """Fitting on the global map (each attempt is a search over the start area: a few examples)."""
    perceptor, world = _perceptor("hospital"), WorldModel(cabinets_to_visit=[0, 1, 3])
    world.global_map = parse_map(copy.deepcopy(HOSPITAL), str(HOSPITAL_PATH), "hospital")
    scans = data.draw(st.lists(laser_scans("hospital"), min_size=1, max_size=3))
    for k, scan in enumerate([BASE_SCANS["hospital"]] + scans):
        # a turn of fit_retry_turn between scans: every scan is another fit attempt
        odom = (0.0, 0.0, k * (CONFIG.perceptor.fit_retry_turn + 0.01))
        _tick(world, perceptor, scan, Mode.MODE_INIT if k == 0 else Mode.PC_MODE_FIT, 0.05 * k, odom)


def _fitted_hospital(scans: list[LaserData], odoms: list[tuple]) -> None:
    perceptor, world = _perceptor("hospital"), WorldModel(cabinets_to_visit=[0, 1, 3])
    world.global_map = parse_map(copy.deepcopy(HOSPITAL), str(HOSPITAL_PATH), "hospital")
    _tick(world, perceptor, BASE_SCANS["hospital"], Mode.MODE_INIT, 0.0, (0.0, 0.0, 0.0))
    world.map_from_zero = HOSPITAL_START  # the zero frame is the start: odometry (0, 0, 0) is there
    world.map_pose = HOSPITAL_START
    for k, (scan, odom) in enumerate(zip(scans, odoms), start=1):
        _tick(world, perceptor, scan, Mode.MODE_EXECUTE, 0.05 * k, (odom[0], odom[1], 0.1 * odom[2]))


@fast(60)
@given(data=st.data())
def test_the_fitted_hospital_perceptor_steps_on_any_scans(data):
    """Once fitted (the zero frame put on the map where the robot stands): aligning, memory
    behind the robot and shut doorways, every scan malformed or clean."""
    scans = data.draw(st.lists(laser_scans("hospital"), min_size=2, max_size=6))
    _fitted_hospital(scans, _odometry_steps(data.draw, len(scans)))


@pytest.mark.parametrize("beams", [1, 0])
def test_the_fitted_hospital_perceptor_steps_on_a_scan_of_one_beam_or_none(beams):
    scan = dataclasses.replace(SINGLE_BEAM, ranges=SINGLE_BEAM.ranges[:beams])
    _fitted_hospital([scan, scan], [(0.0, 0.0, 0.0)] * 2)


_COORD = st.floats(-20.0, 20.0, allow_nan=False)


@fast(200)
@given(segments=st.lists(st.tuples(_COORD, _COORD, _COORD, _COORD), min_size=1, max_size=30),
       centre=st.tuples(_COORD, _COORD), radius=st.floats(0.0, 10.0))
def test_faces_near_keeps_every_segment_within_the_radius_in_order(segments, centre, radius):
    """The prefilter of the memory behind the robot and of the fit's see-through check drops
    only segments farther than the radius, and keeps the rest in their order."""
    segs = np.array(segments, dtype=float).reshape(-1, 2, 2)
    kept = faces_near(segs, np.array(centre), radius)
    within = point_segment_distance(np.array(centre), segs[:, 0], segs[:, 1]) <= radius
    rows, k = [], 0          # kept is segs with rows left out, in order: match each to the next equal row
    for face in kept:
        while not np.array_equal(segs[k], face):
            k += 1
        rows.append(k)
        k += 1
    assert set(np.flatnonzero(within).tolist()) <= set(rows)
