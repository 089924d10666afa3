"""Whole runs on a hospital the stack was never tuned on: a generated one (0.2 m walls drawn as
outlines, furniture, request and closed doors, boxes, a person), from its JSON and imported
back from its heightmap. Tracking holds on it: the only exhaustive pose search is the first
fit."""
from __future__ import annotations

import pytest

from emc.app import run_trial
from emc.config import load_config
from sim.world import parse_world
from emc.map.twin import heightmap_twin
from sim.hospital_gen import generate_hospital

CONFIG = load_config()
SEED = 5            # 10.6 m x 11.8 m, 250 faces, a shut and a request door on the way, five visits
MAX_POS_ERR = 0.08  # m: the bound on the worst localisation error


def _run(data: dict, order: list[int], name: str):
    trial = run_trial("hospital", parse_world(data, name, "hospital"), 0, CONFIG, order)
    r = trial.report
    assert r["success"] and r["reason"] == "finished", (r["reason"], trial.model.message)
    assert r["collisions"] == 0 and r["visited"] == order
    assert r["localization"]["max_pos_err_m"] < MAX_POS_ERR
    return trial


@pytest.fixture(scope="module")
def generated():
    data = generate_hospital(SEED)
    return data, data["_cabinet_order"]


def test_a_generated_hospital_is_won_with_one_fit(generated):
    data, order = generated
    trial = _run(data, order, f"generated {SEED}")
    assert trial.model.fit_searches == 1, "tracking was lost: align fell back to a search"
    # every doorway seen shut on the way is a bet (planner/door_toll.py): shut door 0 was asked
    # once and stayed shut, request door 5 was asked once, from in front, and opened
    assert [d["door"] for d in trial.report["door_requests"]] == [None, 5]
    assert set(trial.model.doors_requested) == {0, 5} and trial.model.doors_refused == {0}


def test_its_heightmap_import_wins_as_its_json_does(generated, tmp_path):
    data, order = generated
    twin, twin_order = heightmap_twin(data, order, tmp_path, "twin")
    assert twin["walls"] != data["walls"]          # traced from the raster, not copied
    trial = _run(twin, twin_order, "heightmap twin")
    assert trial.model.fit_searches == 1
