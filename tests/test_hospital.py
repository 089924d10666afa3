"""The whole hospital stack in the simulator: `emc.app.run_trial("hospital", ...)` on the
2019 map and on variants of it built here from `maps/hospital_2019.json` (a shut door on
the short route, no hand-made roadmap, a box in the start room, two people, the real
PICO laser, any start heading, every cabinet in every position of the order, a door that
shuts during the run), the snapshots a visit leaves, and bad input refused before
anything runs. Everything is judged from the run report (ground truth), never from the
stack's own opinion of how it did.

The 2019 map (see its `_comment`): cabinet 0 in the middle-left room, 1 bottom-left,
2 top-left, 3 in the right room where the robot starts. Doors 0: bottom-left to
middle-left, 1: middle-left to top-left, 2: bottom-left to the hallway, 3: top-left to
the top corridor, 4: the right room to the top corridor (its only way out). The default
scenario shuts door 3, puts a box in the hallway and walks a person up and down it.
"""
from __future__ import annotations

import copy
import itertools
import json
import math
from pathlib import Path

import pytest

from emc import hospital
from emc.app import run_trial
from emc.config import load_config
from sim.world import parse_world

CONFIG = load_config()
MAPS = Path(__file__).resolve().parent.parent / "maps"
HOSPITAL_PATH = MAPS / "hospital_2019.json"
HOSPITAL_2019 = json.loads(HOSPITAL_PATH.read_text())
PICO_LASER = {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}
DEFAULT_ORDER = [0, 1, 3]
STANDSTILL_RULE = 30.0       # s without sensible movement loses the run (2019 rules)
# the localisation bounds of the issue, held in every winning run
MEAN_POS_ERR, MAX_POS_ERR = 0.03, 0.08                      # m
MEAN_HEADING_ERR, MAX_HEADING_ERR = math.radians(1.0), math.radians(3.0)   # rad

# Door 3 open, the robot goes to cabinet 2 through it: 1.97 m to door 4, then the top
# corridor and door 3. Any route round through doors 2, 0 and 1 is at least 11.8 m long
# (straight lines from doorway to doorway), so a run below SHORT_ROUTE went through door 3.
SHORT_ROUTE, LONG_ROUTE_AT_LEAST = 10.0, 11.8

# Every order of the four 2019 cabinets: all 24 permutations are run (test_cabinet_orders_win).
ORDERS = [list(order) for order in itertools.permutations(range(4))]


# ------------------------------------------------------------------------- helpers

def variant(base: dict = HOSPITAL_2019, **scenario) -> dict:
    """A deep copy of the world with these scenario keys replaced."""
    data = copy.deepcopy(base)
    data["scenario"] = {**data.get("scenario", {}), **copy.deepcopy(scenario)}
    return data


def trial(data: dict, requested, seed: int = 0, out_dir: Path | None = None):
    world = parse_world(copy.deepcopy(data), str(HOSPITAL_PATH), "hospital")
    return run_trial("hospital", world, seed, CONFIG, requested, out_dir=out_dir)


def describe(result) -> str:
    """What a failed assertion shows: the judged report without the scan-sized parts, and
    where the robot's own task manager ended up."""
    report = {k: v for k, v in result.report.items() if k not in ("world",)}
    model = result.model
    return (f"report={report}, last phase={model.phase!r}, message={model.message!r}, "
            f"shut doors seen={sorted(model.shut_doors)} (ever: {sorted(model.doors_seen_shut)}), broken links={sorted(model.broken_links)}, "
            f"error={result.error!r}")


def assert_localised(report: dict, why: str) -> None:
    loc = report["localization"]
    assert loc["ticks"] > 0, why
    assert loc["mean_pos_err_m"] <= MEAN_POS_ERR, why
    assert loc["max_pos_err_m"] <= MAX_POS_ERR, why
    assert loc["mean_heading_err_rad"] <= MEAN_HEADING_ERR, why
    assert loc["max_heading_err_rad"] <= MAX_HEADING_ERR, why


def assert_won(result, requested) -> dict:
    """Won as the 2019 jury would judge it, and localised within the bounds all along."""
    report = result.report
    why = describe(result)
    assert result.error is None, why
    assert report["success"] is True, why
    assert report["reason"] == "finished", why
    assert report["requested"] == list(requested), why
    assert report["visited"] == list(requested), why
    assert report["collisions"] == 0, why
    assert report["max_standstill_s"] < STANDSTILL_RULE, why
    spoken = " | ".join(s["text"] for s in report["spoken"])
    for cabinet in requested:
        assert f"cabinet {cabinet}" in spoken, why
    assert_localised(report, why)
    return report


def box(cx: float, cy: float, size: float = 0.4) -> dict:
    h = size / 2
    return {"polygon": [[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]]}


# ------------------------------------------------------------------------- the 2019 scenario

@pytest.mark.parametrize("seed", [0, 1])
def test_default_scenario_wins(seed):
    assert_won(trial(HOSPITAL_2019, DEFAULT_ORDER, seed), DEFAULT_ORDER)


# ------------------------------------------------------------------------- the short route shut

def test_shut_door_on_the_short_route_the_long_way_round_is_taken():
    """Cabinet 2 from the start: through door 3 when it is open; with door 3 shut (the
    default scenario) round by the hallway and doors 2, 0 and 1."""
    assert 3 in HOSPITAL_2019["scenario"]["closed_doors"]
    open_run = trial(variant(closed_doors=[]), [2])
    shut_run = trial(HOSPITAL_2019, [2])
    short, long = assert_won(open_run, [2]), assert_won(shut_run, [2])
    assert short["distance_m"] < SHORT_ROUTE, describe(open_run)        # only door 3 gives so short a run
    assert long["distance_m"] > LONG_ROUTE_AT_LEAST, describe(shut_run)  # the long way round
    assert long["distance_m"] > short["distance_m"] and long["sim_time_s"] > short["sim_time_s"]
    assert 3 in shut_run.model.shut_doors, describe(shut_run)            # the robot saw it shut
    assert 3 not in open_run.model.shut_doors, describe(open_run)
    assert any("cabinet 2" in s["text"] for s in long["spoken"])


# ------------------------------------------------------------------------- no hand-made roadmap

def without_roadmap(data: dict) -> dict:
    data = copy.deepcopy(data)
    del data["nodes"], data["nodelinks"]
    return data


def test_map_without_roadmap_wins():
    data = without_roadmap(HOSPITAL_2019)
    assert_won(trial(data, DEFAULT_ORDER), DEFAULT_ORDER)


def test_map_without_roadmap_and_no_person_wins():
    """The built roadmap on its own (the person removed), so that it stays covered while the
    full scenario above is an expected failure."""
    data = without_roadmap(variant(people=[]))
    assert_won(trial(data, DEFAULT_ORDER), DEFAULT_ORDER)


# ------------------------------------------------------------------------- clutter and people

def test_box_in_the_start_room_still_fits_and_wins():
    data = variant(objects=HOSPITAL_2019["scenario"]["objects"] + [box(5.9, 3.8)])
    start = data["scenario"]["start"]
    assert not (5.7 <= start["x"] <= 6.1 and 3.6 <= start["y"] <= 4.0)  # not on the start pose
    report = assert_won(trial(data, DEFAULT_ORDER), DEFAULT_ORDER)
    assert report["localization"]["max_pos_err_m"] <= MAX_POS_ERR


def test_two_people_in_the_hallway_no_collision():
    people = [{"path": [[3.3, 0.6], [3.3, 5.4]], "speed": 0.4},
              {"path": [[3.9, 5.4], [3.9, 1.0]], "speed": 0.3}]
    assert_won(trial(variant(people=people), DEFAULT_ORDER), DEFAULT_ORDER)


def test_real_pico_laser_and_odometry_drift_win():
    data = variant(laser=PICO_LASER, odometry={"drift": 0.006})
    assert_won(trial(data, DEFAULT_ORDER), DEFAULT_ORDER)


# ------------------------------------------------------------------------- any start heading


# every 45 degrees round, and -2.0 rad: the start that once ended in a collision (the way out of
# the start room leads past the hallway person with the robot's back to them)
@pytest.mark.parametrize("heading", [round(k * math.pi / 4 - math.pi, 3) for k in range(8)] + [-2.0])
def test_any_start_heading_in_the_start_area_wins(heading):
    start = {**HOSPITAL_2019["scenario"]["start"], "a": heading}
    assert 4.5 <= start["x"] <= 5.5 and 2.0 <= start["y"] <= 3.0  # Group 2's start area
    assert_won(trial(variant(start=start), DEFAULT_ORDER), DEFAULT_ORDER)


# ------------------------------------------------------------------------- every cabinet in every position

def test_the_orders_run_are_every_order_of_the_four_cabinets():
    cabinets = set(range(len(HOSPITAL_2019["cabinets"])))
    assert cabinets == {0, 1, 2, 3}
    assert {tuple(order) for order in ORDERS} == set(itertools.permutations(sorted(cabinets)))


@pytest.mark.parametrize("order", ORDERS, ids=lambda order: "-".join(map(str, order)))
def test_cabinet_orders_win(order):
    assert_won(trial(HOSPITAL_2019, order), order)


# ------------------------------------------------------------------------- a door shuts during the run

def test_door_shutting_on_the_route_is_replanned_around():
    """Door 4 (the right room's only exit) shutting at t = 3 s would leave no route at all, so
    the door shut here is door 1, on the route to cabinet 1: with door 3 open the robot goes
    to cabinet 1 through doors 3, 1 and 0, and is at door 3 when door 1 shuts at t = 8 s.
    The way round is back out of door 3, down the hallway and through door 2."""
    base = variant(closed_doors=[])
    requested = [1, 0, 3]
    planned = assert_won(trial(base, requested), requested)
    faulty = trial(variant(base, faults={"close_door": [{"t": 8.0, "door": 1}]}), requested)
    report = assert_won(faulty, requested)
    assert 1 in faulty.model.doors_seen_shut, describe(faulty)   # it saw the door shut ...
    assert report["distance_m"] > planned["distance_m"] + 2.0    # ... and drove round it
    assert report["sim_time_s"] > planned["sim_time_s"]


# ------------------------------------------------------------------------- snapshots

def test_each_visit_leaves_a_snapshot_with_scan_pose_and_png(tmp_path):
    result = trial(HOSPITAL_2019, DEFAULT_ORDER, out_dir=tmp_path)
    assert_won(result, DEFAULT_ORDER)
    world = parse_world(copy.deepcopy(HOSPITAL_2019), str(HOSPITAL_PATH), "hospital")
    beams = world.scenario.laser.beams
    for cabinet in DEFAULT_ORDER:
        files = sorted(tmp_path.glob(f"visit_*_cabinet_{cabinet}_t*.json"))
        assert len(files) == 1, sorted(p.name for p in tmp_path.iterdir())
        snap = json.loads(files[0].read_text())
        assert snap["cabinet"] == cabinet
        spoken_at = [s["t"] for s in result.report["spoken"] if f"cabinet {cabinet}" in s["text"]]
        assert spoken_at and snap["time"] == pytest.approx(spoken_at[0], abs=0.06)
        x, y, a = snap["pose"]
        assert all(math.isfinite(v) for v in (x, y, a))
        square = world.map.cabinet_visit_square(cabinet)       # the pose estimate stands in front of it
        lo, hi = square.min(axis=0), square.max(axis=0)
        assert lo[0] - 0.05 <= x <= hi[0] + 0.05 and lo[1] - 0.05 <= y <= hi[1] + 0.05, (snap["pose"], square)
        laser = snap["laser"]
        assert len(laser["ranges"]) == beams
        assert sum(r is not None for r in laser["ranges"]) > beams // 2
        for key in ("angle_min", "angle_increment", "range_min", "range_max", "timestamp"):
            assert isinstance(laser[key], (int, float)), key
        png = files[0].with_suffix(".png")
        assert png.exists() and png.stat().st_size > 0
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("visit_*_cabinet_2_t*"))              # no snapshot of a cabinet not visited
    order = [p.name.split("_")[3] for p in sorted(tmp_path.glob("visit_*.json"))]
    assert order == [str(c) for c in DEFAULT_ORDER]                    # numbered in the order of the visits
    assert result.end_png is not None and result.end_png.stat().st_size > 0


# ------------------------------------------------------------------------- bad input

def run_main(tmp_path: Path, data: dict, cabinets: list[str]) -> int:
    path = tmp_path / "world.json"
    path.write_text(json.dumps(data))
    return hospital.main([*cabinets, "--world", str(path), "--out", str(tmp_path / "out"), "--quiet"])


def test_map_with_no_cabinets_is_refused(tmp_path, capsys):
    data = copy.deepcopy(HOSPITAL_2019)
    data["cabinets"] = []
    assert run_main(tmp_path, data, ["0"]) == 2
    err = capsys.readouterr().err
    assert "cabinets" in err and "at least one cabinet" in err, err
    assert not (tmp_path / "out" / "hospital_report.json").exists()


def test_cabinet_not_in_the_map_is_refused(tmp_path, capsys):
    assert run_main(tmp_path, copy.deepcopy(HOSPITAL_2019), ["0", "4"]) == 2
    err = capsys.readouterr().err
    assert "cabinet 4" in err and "0..3" in err, err
    assert not (tmp_path / "out" / "hospital_report.json").exists()


def test_start_area_outside_the_walls_is_refused(tmp_path, capsys):
    data = copy.deepcopy(HOSPITAL_2019)
    start_points = sorted({i for segment in data["start"][0] for i in segment})
    assert start_points == [56, 57, 58, 59]
    for i in start_points:
        data["points"][i]["y"] -= 3.5                 # y 2..3 becomes -1.5..-0.5, below the walls
    assert max(data["points"][i]["y"] for i in start_points) < 0
    assert run_main(tmp_path, data, ["0", "1", "3"]) == 2
    err = capsys.readouterr().err
    assert "start" in err and "not enclosed" in err, err
    assert not (tmp_path / "out" / "hospital_report.json").exists()
