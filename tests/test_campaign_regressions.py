"""Runs the 1,000-run campaign lost once, each drawn again from its seed (emc/campaign/runs.py's
world_of, the campaign's own randomization), and what now holds on them.

- hospital 118: a start area whose surroundings look nearly the same turned half round (the
  runner-up of every fit 1.1 m away, 180 degrees turned, 0.002 m worse): after three turns the
  perceptor takes the better of the two on the last one the task manager allows, and it is the
  true pose.
- escape 264: the 2019 laser, odometry 0.96% off, a 0.58 m wide, 4.7 m long corridor. The local
  map's walls placed before the robot's first full turn sit a few centimetres beside the true
  ones; recalled behind the robot they narrowed the corridor until it jammed 1 m in, three
  times, and the door was ruled out. Only walls seen lately are recalled now.
- hospital (2019 variant) 74: the rotated 2019 map, three boxes in the hallway and a person
  walking it. Wedged between two boxes, the robot saw 20-45 % of its scans on the map for 1 m
  of driving: tracking was declared lost with the estimate 8 mm off, and the boxes beside it
  kept it from turning to fit again. A scan that agrees with the prediction, too weakly to
  correct it, now confirms it (localize.align's `consistent`).
- hospital (2019 variant) 169: won, but 41.5 cm off at worst. Beside a randomized box the search
  round the prediction found a unique answer 0.33 m away that scored worse than the prediction,
  and the searches walked the estimate away 2 cm an alignment for 3 s. A searched correction
  must now score better than the prediction by search_margin.
"""
from __future__ import annotations

import math

from emc.app import run_trial
from emc.campaign.runs import RunSpec, world_of
from emc.config import load_config
from sim.world import parse_world

CONFIG = load_config()
MAX_POS_ERR = 0.08  # m: the course-map issue's bound on the localisation error


def _trial(spec: RunSpec, time_limit: float | None = None):
    data, challenge, order, _ = world_of(spec)
    if time_limit is not None:
        data["scenario"]["time_limit"] = time_limit
    world = parse_world(data, f"{spec.run}.json", challenge)
    return run_trial(challenge, world, spec.seed, CONFIG, order), world


def test_a_nearly_symmetric_start_is_fitted_on_the_last_turn_at_the_true_pose():
    # 60 simulated seconds: the four turns and moves of the fit take about 21 s, the rest
    # is driving on the map, where the localisation error is judged
    trial, world = _trial(RunSpec("hospital-00118", "hospital", 118), time_limit=60.0)
    model = trial.model
    assert model.fit_last_turn               # it took every turn the task manager allows
    assert model.fit_time is not None and model.map_from_zero is not None
    assert not model.tracking_lost and model.relocations == 0
    loc = trial.report["localization"]
    assert loc["max_pos_err_m"] is not None and loc["max_pos_err_m"] < MAX_POS_ERR
    assert trial.report["distance_m"] > 5.0 and trial.report["collisions"] == 0


def test_a_long_narrow_corridor_under_drift_is_driven_through():
    trial, world = _trial(RunSpec("escape-00264", "escape", 264))
    drift = world.scenario.odometry.drift
    r = trial.report
    assert r["success"] and r["reason"] == "finished", (r["reason"], trial.model.message)
    assert r["collisions"] == 0
    assert math.isclose(drift, 0.00961, rel_tol=1e-6)  # the world the campaign drew


# h2019-00074's three boxes as the campaign drew them (the 2019 box and two randomized ones, one
# of them on the person's path, which draws no longer allow): pinned, so the test keeps its world
BOXES_74 = [[[3.4, 3.75], [3.4, 4.15], [3.0, 4.15], [3.0, 3.75]],
            [[2.7458, 3.281], [2.869, 3.6958], [2.4542, 3.819], [2.331, 3.4042]],
            [[0.8149, 3.7315], [1.2685, 3.7649], [1.2351, 4.2185], [0.7815, 4.1851]]]


def test_a_view_full_of_boxes_does_not_lose_a_good_estimate():
    # the campaign's run was declared lost at 69.75 s and aborted at 83.5 s
    spec = RunSpec("h2019-00074", "hospital_2019", 74)
    data, challenge, order, _ = world_of(spec)
    data["scenario"]["objects"] = [{"polygon": box} for box in BOXES_74]
    data["scenario"]["time_limit"] = 90.0
    world = parse_world(data, f"{spec.run}.json", challenge)
    trial = run_trial(challenge, world, spec.seed, CONFIG, order)
    model = trial.model
    assert model.relocations == 0 and not model.tracking_lost, model.message
    loc = trial.report["localization"]
    assert loc["max_pos_err_m"] is not None and loc["max_pos_err_m"] < MAX_POS_ERR
    assert trial.report["collisions"] == 0


def test_a_searched_answer_worse_than_the_prediction_is_not_taken():
    # the estimate left the truth at 69.4 s and was 41.5 cm off at 72 s; by 80 s it was back
    trial, world = _trial(RunSpec("h2019-00169", "hospital_2019", 169), time_limit=80.0)
    loc = trial.report["localization"]
    assert loc["max_pos_err_m"] is not None and loc["max_pos_err_m"] < MAX_POS_ERR, loc
    assert trial.report["collisions"] == 0
