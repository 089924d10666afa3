"""A task manager as a table: phases set the block modes, transitions move between them.

Each phase names the modes it gives the perceptor, the path planner and the drive
controller. Each transition is (from, condition, to, action, why): every tick the
first transition of the current phase whose condition holds fires, runs its action, and
sets the next phase's modes for the next tick — the blocks react to this tick's statuses
one tick later, as in the original design.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from emc.world_model import Mode, WorldModel

Condition = Callable[[WorldModel], bool]
Action = Callable[[WorldModel], None]


@dataclass(frozen=True)
class Phase:
    name: str
    perceptor: Mode
    planner: Mode
    drive: Mode
    final: str | None = None   # "finished" or "gave_up": the task ends on entering it


@dataclass(frozen=True)
class Transition:
    source: str
    when: Condition
    target: str
    why: str
    action: Action | None = None


class TableTaskManager:
    def __init__(self, phases: list[Phase], transitions: list[Transition], start: str):
        self.phases = {p.name: p for p in phases}
        self.transitions = transitions
        self.start = start
        self.history: list[tuple[float, str, str]] = []  # (time, phase entered, why)
        for t in transitions:
            assert t.source in self.phases and t.target in self.phases, f"unknown phase in {t}"

    def enter(self, world: WorldModel, name: str, why: str) -> None:
        phase = self.phases[name]
        world.phase = name
        world.perceptor_mode, world.planner_mode, world.drive_mode = phase.perceptor, phase.planner, phase.drive
        self.history.append((world.time, name, why))
        if phase.final == "finished":
            world.finished, world.message = True, why
        elif phase.final == "gave_up":
            world.gave_up, world.message = True, why

    def step(self, world: WorldModel) -> None:
        if world.phase not in self.phases:
            self.enter(world, self.start, "start")
            return
        for t in self.transitions:
            if t.source == world.phase and t.when(world):
                if t.action is not None:
                    t.action(world)
                self.enter(world, t.target, t.why)
                return
