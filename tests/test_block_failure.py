"""A block that raises mid-run: the robot is stopped first, the run ends as `aborted` with
the traceback in its report, and the entry point exits 1 (world-format.md: 1 = lost).
Each block of each challenge is made to fail in turn, while the robot drives."""
from __future__ import annotations

import json

import pytest

from emc import app, escape, hospital, stack
from emc.world_model import WorldModel

FAIL_AT_TICK = 60           # 3 s in: the robot is on its way
BLOCK_NAMES = ("Perceptor", "PathPlanner", "DriveController", "TaskManager")


class BlockFailure(RuntimeError):
    pass


def _failing(block, at_tick: int):
    step = block.step

    def failing_step(world: WorldModel) -> None:
        if world.tick == at_tick:
            raise BlockFailure(f"{type(block).__name__} failed at tick {at_tick}")
        step(world)

    block.step = failing_step
    return block


@pytest.mark.parametrize("challenge,index", [(c, i) for c in ("escape", "hospital") for i in range(4)])
def test_an_exception_in_any_block_aborts_the_run_with_its_traceback(tmp_path, monkeypatch, challenge, index):
    build = stack.build_blocks
    sent: list[tuple[float, float, float]] = []

    def blocks_with_one_failing(name, config):
        blocks = build(name, config)
        blocks[index] = _failing(blocks[index], FAIL_AT_TICK)
        return blocks

    from sim.simulator import Simulator
    send = Simulator.send_base_reference

    def spy(self, vx, vy, va):
        sent.append((vx, vy, va))
        send(self, vx, vy, va)

    monkeypatch.setattr(stack, "build_blocks", blocks_with_one_failing)
    monkeypatch.setattr(Simulator, "send_base_reference", spy)
    report_path = tmp_path / "report.json"
    argv = ["--out", str(tmp_path), "--report", str(report_path), "--quiet"]
    main = hospital.main if challenge == "hospital" else escape.main
    status = main((["0", "1"] if challenge == "hospital" else []) + argv)

    assert status == app.EXIT_LOST
    report = json.loads(report_path.read_text())
    assert report["reason"] == "aborted" and report["success"] is False
    assert report["ticks"] == FAIL_AT_TICK
    assert "BlockFailure" in report["traceback"] and f"failed at tick {FAIL_AT_TICK}" in report["traceback"]
    assert "BlockFailure" in report["message"]
    assert any(v != 0.0 for v in sent[FAIL_AT_TICK - 1])   # it was driving when the block failed
    assert sent[-1] == (0.0, 0.0, 0.0)      # the last command the robot got stops it
