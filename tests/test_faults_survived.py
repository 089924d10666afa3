"""The issue's faults, each a whole hospital run on the 2019 map that must still be won with
no collision and no standstill of 30 s (the course's limit): 5 % invalid beams, a 1 s laser
dropout while driving, an odometry jump of 0.3 m and 0.3 rad, the route's door shutting as
the robot drives at it, a box appearing on its path, and a person standing in a doorway for
20 s. (An exception inside a block: tests/test_block_failure.py.)"""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest

from emc.app import run_trial
from emc.config import load_config
from sim.world import parse_world

ROOT = Path(__file__).resolve().parents[1]
HOSPITAL = ROOT / "maps" / "hospital_2019.json"
ORDER = [0, 1, 3]
STANDSTILL_LIMIT = 30.0


def _octagon(x: float, y: float, r: float = 0.2) -> list[list[float]]:
    return [[round(x + r * math.cos(k * math.pi / 4), 4), round(y + r * math.sin(k * math.pi / 4), 4)] for k in range(8)]


# The robot's route on this map with its scenario (door 3 shut): out of the start room through
# door 4 by t = 4 s, to door 3 to ask (t = 7-10 s), down the hallway (x ~ 3.3, t = 10-17 s),
# through door 2 (t ~ 18 s) to cabinets 0 and 1, back up the hallway to cabinet 3.
CASES = {
    "5 % invalid beams": ({"laser_invalid": 0.05}, {}),
    "1 s laser dropout while driving down the hallway": ({"laser_dropout": [[12.0, 13.0]]}, {}),
    "odometry jump of 0.3 m and 0.3 rad while driving": (
        {"odometry_jump": [{"t": 15.0, "dx": 0.3, "dy": 0.0, "da": 0.3}]}, {}),
    "the route's door shuts as the robot drives at it": (      # door 3 open at the start this time
        {"close_door": [{"t": 7.5, "door": 3}]}, {"closed_doors": []}),
    "a box appears on the path out of the start room": (
        {"block": [{"t0": 0.5, "t1": 600.0, "polygon": [[5.2, 3.6], [5.55, 3.6], [5.55, 3.95], [5.2, 3.95]]}]}, {}),
    "a box appears on the path down the hallway": (
        {"block": [{"t0": 11.0, "t1": 600.0, "polygon": [[3.3, 4.0], [3.65, 4.0], [3.65, 4.35], [3.3, 4.35]]}]}, {}),
    "a person stands in doorway 2 for 20 s (no other way in)": (
        {"block": [{"t0": 10.0, "t1": 30.0, "polygon": _octagon(2.7, 1.6)}]}, {}),
}


@pytest.mark.parametrize("name", list(CASES))
def test_the_run_is_won_through_the_fault(name):
    faults, scenario = CASES[name]
    data = copy.deepcopy(json.loads(HOSPITAL.read_text()))
    data["scenario"].update(scenario, faults=faults)
    trial = run_trial("hospital", parse_world(data, str(HOSPITAL), "hospital"), 0, load_config(), ORDER)
    r = trial.report
    assert r["success"], (name, r["reason"], trial.model.message)
    assert r["collisions"] == 0 and r["visited"] == ORDER
    assert r["max_standstill_s"] < STANDSTILL_LIMIT
    assert r["localization"]["max_pos_err_m"] <= 0.08


def test_during_a_dropout_the_robot_stands_once_its_points_are_too_old():
    from emc.run_log import RunLog
    data = copy.deepcopy(json.loads(HOSPITAL.read_text()))
    t0, t1 = 12.0, 13.0
    data["scenario"]["faults"] = {"laser_dropout": [[t0, t1]]}
    log = RunLog()
    config = load_config()
    trial = run_trial("hospital", parse_world(data, str(HOSPITAL), "hospital"), 0, config, ORDER, log=log)
    assert trial.report["success"]
    t = [time for time in log.time]
    speed = [math.hypot(v[0], v[1]) for v in log.true_speed]
    stale = config.perceptor.max_scan_age
    before = [s for time, s in zip(t, speed) if t0 - 1.0 <= time < t0]
    # standing from the moment the last scan is too old (and the base has braked) to the next scan
    standing = [s for time, s in zip(t, speed) if t0 + stale + 0.5 <= time < t1]
    assert max(before) > 0.3                                   # it was driving when the scans stopped
    assert standing and max(standing) < 0.02
