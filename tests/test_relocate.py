"""Tracking lost and found again: when the estimate is knocked off the map by more than
alignment can correct (here by a test block between the perceptor and the planner, as a
bad fit or an unnoticed slip would), the perceptor says tracking is lost once the robot
has moved on, the task manager stops it and has it fitted again round the last estimate,
and the run is still won without a collision."""
from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from emc import stack
from emc.app import run_trial
from emc.config import load_config
from emc.geometry import Pose
from sim.world import parse_world

ROOT = Path(__file__).resolve().parents[1]
HOSPITAL = ROOT / "maps" / "hospital_2019.json"
ORDER = [0, 1, 3]
KNOCK_AT_TICK = 200          # 10 s in: driving down the hallway


class Knock:
    """Moves the robot's idea of where the zero frame is on the map, once."""

    def __init__(self, offset: Pose, at_tick: int):
        self.offset, self.at_tick, self.done = offset, at_tick, False

    def step(self, world) -> None:
        if world.tick >= self.at_tick and not self.done and world.map_from_zero is not None:
            world.map_from_zero = self.offset.compose(world.map_from_zero)
            world.map_pose = world.map_from_zero.compose(world.pose)
            self.done = True


@pytest.mark.parametrize("offset", [Pose(0.8, 0.0, 0.0), Pose(0.0, -0.6, 0.3)])
def test_a_knocked_estimate_is_noticed_fitted_again_and_the_run_won(monkeypatch, offset):
    build = stack.build_blocks
    knock = Knock(offset, KNOCK_AT_TICK)

    def with_knock(challenge, config):
        blocks = build(challenge, config)
        return blocks[:1] + [knock] + blocks[1:]

    monkeypatch.setattr(stack, "build_blocks", with_knock)
    world = parse_world(copy.deepcopy(json.loads(HOSPITAL.read_text())), str(HOSPITAL), "hospital")
    trial = run_trial("hospital", world, 0, load_config(), ORDER)
    r = trial.report
    assert knock.done
    assert r["success"], (r["reason"], trial.model.message)
    assert r["collisions"] == 0 and r["visited"] == ORDER
    assert trial.model.relocations >= 1 and not trial.model.tracking_lost
