"""The whole escape stack in the simulator: `emc.app.run_trial("escape", ...)` on the 2019
room, generated rooms, faults, a room with no way out, and the time against the physical
bound. Everything is judged from the run report (ground truth), never from the stack's
own opinion of how it did."""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from emc.app import run_trial
from emc.config import load_config
from sim.world import parse_world
from sim.bound import escape_bound
from sim.rooms import generate_room

CONFIG = load_config()
MAPS = Path(__file__).resolve().parent.parent / "maps"
ESCAPE_2019 = json.loads((MAPS / "escape_2019.json").read_text())
PICO_LASER = {"beams": 1081, "angle_min": -2.356, "angle_max": 2.356}
GAP = np.array([(3.0, 0.0), (4.0, 0.0)])   # the 2019 room's exit: a 1 m gap in its bottom wall
STANDSTILL_RULE = 30.0                     # s without sensible movement loses the run (2019 rules)


def trial(data: dict, seed: int = 0, source: str = "<test>"):
    world = parse_world(copy.deepcopy(data), source, "escape")
    return world, run_trial("escape", world, seed, CONFIG)


def assert_won(result, within: float | None = None) -> None:
    report = result.report
    assert result.error is None, result.error
    assert report["success"] is True, report
    assert report["reason"] == "finished", report
    assert report["collisions"] == 0, report
    assert report["max_standstill_s"] < STANDSTILL_RULE, report
    if within is not None:
        assert report["sim_time_s"] <= within, report


def with_start(data: dict, **start) -> dict:
    data = copy.deepcopy(data)
    data["scenario"]["start"].update(start)
    return data


# ------------------------------------------------------------------------- the 2019 room

@pytest.mark.parametrize("seed", [0, 1, 2])
def test_escape_2019_is_won(seed):
    _, result = trial(ESCAPE_2019, seed, str(MAPS / "escape_2019.json"))
    assert_won(result, within=30.0)


def blind_bearings(data: dict, laser: dict | None = None) -> np.ndarray:
    """Bearings of points across the exit gap from the start, relative to the start heading."""
    st = data["scenario"]["start"]
    pts = GAP[0] + np.linspace(0.0, 1.0, 11)[:, None] * (GAP[1] - GAP[0])
    bearing = np.arctan2(pts[:, 1] - st["y"], pts[:, 0] - st["x"]) - st["a"]
    return np.abs((bearing + math.pi) % (2 * math.pi) - math.pi)


@pytest.mark.parametrize("laser", [None, PICO_LASER], ids=["sim-laser", "pico-laser"])
def test_escape_2019_is_won_starting_with_the_exit_behind(laser):
    st = ESCAPE_2019["scenario"]["start"]
    centre = GAP.mean(axis=0)
    away = math.atan2(centre[1] - st["y"], centre[0] - st["x"]) + math.pi
    data = with_start(ESCAPE_2019, a=(away + math.pi) % (2 * math.pi) - math.pi)
    if laser is not None:
        data["scenario"]["laser"] = dict(laser)
    # the whole gap is in the laser's blind sector at the start
    half_fov = 2.0 if laser is None else laser["angle_max"]
    assert np.all(blind_bearings(data) > half_fov)
    _, result = trial(data)
    assert_won(result, within=30.0)


def test_escape_2019_is_won_with_laser_faults():
    data = copy.deepcopy(ESCAPE_2019)
    data["scenario"]["faults"] = {"laser_invalid": 0.1, "laser_dropout": [[0.5, 1.5]]}
    for seed in (0, 1):
        _, result = trial(data, seed)
        assert_won(result, within=30.0)


def test_escape_2019_time_is_within_1_3_of_the_physical_bound():
    world, result = trial(ESCAPE_2019, 0, str(MAPS / "escape_2019.json"))
    assert_won(result)
    bound = escape_bound(world)["bound_s"]
    assert math.isfinite(bound) and bound > 0
    # a firm lower bound (path / PICO's top speed, turns free): no run beats it
    assert result.report["sim_time_s"] >= bound, (result.report["sim_time_s"], bound)
    assert result.report["sim_time_s"] <= 1.3 * bound, (result.report["sim_time_s"], bound)


# ------------------------------------------------------------------------- generated rooms

@pytest.mark.parametrize("laser", [None, PICO_LASER], ids=["sim-laser", "pico-laser"])
@pytest.mark.parametrize("room", range(8))
def test_generated_rooms_are_won(room, laser):
    _, result = trial(generate_room(room, laser=laser), 0, f"generated room {room}")
    assert_won(result)


# ------------------------------------------------------------------------- no way out

def closed_2019() -> dict:
    """escape_2019 with its corridor's mouth walled up (points 1 and 2 are the gap's sides),
    and a finish line outside the room so that the file stays valid."""
    data = copy.deepcopy(ESCAPE_2019)
    data["walls"].append([1, 2])
    data["scenario"]["finish_line"] = [[-3.0, -1.0], [-3.0, 5.0]]
    return data


@pytest.mark.parametrize("seed", [0, 1])
def test_a_closed_room_is_given_up_without_a_collision(seed):
    # measured: the robot scans from its spots, finds no door from any of them and gives up
    # after about 41 s (phase GIVE_UP), well before the 300 s time limit; the run then ends
    # "aborted" by the software itself, not by a crash and not by the judge
    _, result = trial(closed_2019(), seed)
    report = result.report
    assert result.error is None, result.error
    assert report["success"] is False
    assert report["reason"] == "aborted", report
    assert report["collisions"] == 0
    assert report["max_standstill_s"] < STANDSTILL_RULE
    assert report["sim_time_s"] < 300.0
    assert report["distance_m"] > 1.0        # it went looking before giving up
    assert result.model.phase == "GIVE_UP"
