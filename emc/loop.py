"""The fixed-rate loop: sensors into the world model, every block in turn, command out.

Data flows one way through a tick: perceptor → planner → drive controller → task
manager. The task manager reacts to this tick's statuses by setting next tick's modes.
Whatever happens, the last command sent is zero velocity: an exception in a block stops
the robot first and is handed back to the caller afterwards.

Each tick's compute time (reading the sensors and stepping the blocks, on the wall clock)
is kept: on the simulator, `rate.sleep()` is where the world is simulated, so it is left out.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np

from emc.io import IO, Rate
from emc.world_model import ZERO_TWIST, WorldModel


class Block(Protocol):
    def step(self, world: WorldModel) -> None: ...


TICK_PERCENTILE = 99     # the "p99" of the tick compute times
TICK_MS_DECIMALS = 3     # reported to the microsecond


@dataclass
class LoopResult:
    ticks: int
    error: BaseException | None  # what stopped the software, if anything did
    tick_ms: list[float] = field(default_factory=list)  # wall-clock compute time of each tick


def tick_summary(tick_ms: Sequence[float]) -> dict:
    """{"median", "p99", "max"} of the ticks' compute times in ms (None each when no tick ran)."""
    if len(tick_ms) == 0:
        return {"median": None, "p99": None, "max": None}
    values = np.asarray(tick_ms, dtype=float)
    stats = (np.median(values), np.percentile(values, TICK_PERCENTILE), values.max())
    return {name: round(float(v), TICK_MS_DECIMALS) for name, v in zip(("median", "p99", "max"), stats)}


def read_sensors(io: IO, world: WorldModel) -> None:
    scan = io.read_laser_data()
    world.laser_is_new = scan is not None
    if scan is not None:
        world.laser = scan
    odom = io.read_odometry_data()
    world.odometry_is_new = odom is not None
    if odom is not None:
        world.odometry = odom


def run(io: IO, world: WorldModel, blocks: Sequence[Block], rate_hz: float,
        on_tick: Callable[[WorldModel], None] | None = None) -> LoopResult:
    """Run until the IO is no longer ok or the task manager has finished or given up."""
    rate = Rate(rate_hz, io.clock)
    ticks = 0
    tick_ms: list[float] = []
    error: BaseException | None = None
    try:
        while io.ok():
            world.time = io.clock.now()
            world.tick = ticks
            started = time.perf_counter()
            read_sensors(io, world)
            for block in blocks:
                block.step(world)
            tick_ms.append((time.perf_counter() - started) * 1000.0)
            command = world.command if not world.done else ZERO_TWIST
            io.send_base_reference(command.vx, command.vy, command.va)
            for text in world.speech:
                io.speak(text)
            world.speech.clear()
            if world.door_request:
                io.send_open_door_request()
                world.door_request = False
            if on_tick is not None:
                on_tick(world)
            ticks += 1
            if world.done:
                break
            rate.sleep()
    except (Exception, KeyboardInterrupt) as exc:  # stop the motors before anything else
        error = exc
    finally:
        io.send_base_reference(0.0, 0.0, 0.0)
    return LoopResult(ticks, error, tick_ms)
