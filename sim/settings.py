"""The simulator's own settings: the simulated PICO's limits and the simulation's rates.

They belong to the simulator, not to the robot: the stack's configuration (`emc/config.toml`)
never reaches here, so a robot configured faster does not make the simulated PICO faster.
Every field has its range, checked when the settings are made.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field


def _in(lo: float, hi: float) -> dict:
    return {"range": (lo, hi)}


@dataclass(frozen=True)
class SimSettings:
    physics_dt: float = field(default=0.01, metadata=_in(1e-4, 0.05))  # s: a 50 ms control tick is 5 sub-steps
    # PICO's caps (world-format.md "The IO interface"): m/s per translational axis, rad/s
    max_vx: float = field(default=0.5, metadata=_in(0.01, 5.0))
    max_vy: float = field(default=0.5, metadata=_in(0.01, 5.0))
    max_va: float = field(default=1.2, metadata=_in(0.01, 10.0))
    max_acc_xy: float = field(default=1.5, metadata=_in(0.01, 100.0))   # m/s^2 per translational axis
    max_acc_a: float = field(default=3.0, metadata=_in(0.01, 100.0))    # rad/s^2
    # scans per simulated second when the scenario gives no laser.rate_hz (the 2019 simulator:
    # one scan per 50 ms cycle at the 20 Hz loop Group 2 ran)
    laser_rate_hz: float = field(default=20.0, metadata=_in(0.1, 1000.0))
    odometry_rate_hz: float = field(default=50.0, metadata=_in(0.1, 1000.0))
    odometry_offset_range: float = field(default=5.0, metadata=_in(0.0, 1e4))  # m: |x|, |y| of a drawn power-on offset
    standstill_speed: float = field(default=0.02, metadata=_in(0.0, 1.0))      # m/s: the contract's standstill
    standstill_turn: float = field(default=0.05, metadata=_in(0.0, 1.0))       # rad/s
    person_pause_distance: float = field(default=0.5, metadata=_in(0.0, 10.0))  # m: people wait for a robot this close ahead
    # m: a faults.block appears only once the robot is this far from it (a box is put down in
    # the robot's way, not under its nose: from 0.5 m/s PICO needs 0.1 m and a tick to stop)
    block_clearance: float = field(default=0.5, metadata=_in(0.0, 10.0))

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            lo, hi = f.metadata["range"]
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise ValueError(f"sim.{f.name}: must be in [{lo:g}, {hi:g}], got {value!r}")
