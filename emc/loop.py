"""The fixed-rate loop: sensors into the world model, every block in turn, command out.

Data flows one way through a tick: perceptor → planner → drive controller → task
manager. The task manager reacts to this tick's statuses by setting next tick's modes.
Whatever happens, the last command sent is zero velocity: an exception in a block stops
the robot first and is handed back to the caller afterwards.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

from emc.io import IO, Rate
from emc.world_model import ZERO_TWIST, WorldModel


class Block(Protocol):
    def step(self, world: WorldModel) -> None: ...


@dataclass
class LoopResult:
    ticks: int
    error: BaseException | None  # what stopped the software, if anything did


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
    error: BaseException | None = None
    try:
        while io.ok():
            world.time = io.clock.now()
            world.tick = ticks
            read_sensors(io, world)
            for block in blocks:
                block.step(world)
            command = world.command if not world.done else ZERO_TWIST
            io.send_base_reference(command.vx, command.vy, command.va)
            for text in world.speech:
                io.speak(text)
            world.speech.clear()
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
    return LoopResult(ticks, error)
