"""What a run did, tick by tick, for the plots of `--plots` (emc/run_plots.py): the true
speed against the commanded one, the localisation error, the distance from the footprint to
the nearest obstacle, and the run's events (the first fit, doors seen shut, give-way,
cabinet visits, the end).

`RunLog.observe(world, truth, estimate_error)` is called once a tick by the entry wiring
(emc/app.py), which owns the simulator; the log reads the ground truth through the same
duck-typed fields the visualisation uses (`time`, `footprint`, `segments`, `people`) and
the simulator's true twist, and never imports `sim`. Cheap enough for every tick: the
nearest-obstacle distance is computed every CLEARANCE_EVERY ticks only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from emc.world_model import WorldModel

CLEARANCE_EVERY = 2        # ticks between two nearest-obstacle samples (10 Hz at the 20 Hz loop)
EDGE_SAMPLES = 6           # points per footprint edge for its distance to the obstacles


@dataclass
class Event:
    time: float
    kind: str     # "fit", "door shut", "give way", "cabinet", "end"
    text: str


@dataclass
class RunLog:
    time: list[float] = field(default_factory=list)
    true_speed: list[tuple[float, float, float]] = field(default_factory=list)     # vx, vy, va (robot frame)
    command: list[tuple[float, float, float]] = field(default_factory=list)
    loc_time: list[float] = field(default_factory=list)
    loc_error: list[float] = field(default_factory=list)                           # m
    clearance_time: list[float] = field(default_factory=list)
    clearance: list[float] = field(default_factory=list)                           # m, footprint to obstacle
    events: list[Event] = field(default_factory=list)
    caps: tuple[float, float, float] = (0.0, 0.0, 0.0)     # the base's vx, vy, va limits (the simulator's)
    _phase: str = ""
    _fitted: bool = False
    _shut_seen: frozenset = frozenset()
    _ticks: int = 0

    def observe(self, world: WorldModel, truth: Callable[[], Any], true_twist, estimate_error: float | None) -> None:
        """One tick: `truth()` gives the simulator's ground truth (asked only when it is
        needed), `true_twist` is its (vx, vy, va) in the robot frame, `estimate_error` the
        position error of the map-frame estimate (None before the first fit)."""
        t = float(world.time)
        self.time.append(t)
        self.true_speed.append(tuple(float(v) for v in true_twist))
        c = world.command
        self.command.append((c.vx, c.vy, c.va))
        if estimate_error is not None:
            self.loc_time.append(t)
            self.loc_error.append(float(estimate_error))
            if not self._fitted:
                self._fitted = True
                self.events.append(Event(t, "fit", "fitted on the map"))
        if self._ticks % CLEARANCE_EVERY == 0:
            self.clearance_time.append(t)
            now = truth()
            self.clearance.append(nearest_obstacle(now.footprint, now.segments, now.people))
        self._ticks += 1
        shut = frozenset(getattr(world, "doors_seen_shut", ()) or ())
        for door in sorted(shut - self._shut_seen):
            self.events.append(Event(t, "door shut", f"door {door} seen shut"))
        self._shut_seen = shut
        if world.phase != self._phase:
            if world.phase == "GIVE_WAY":
                self.events.append(Event(t, "give way", "giving way"))
            if world.phase == "CABINET":
                self.events.append(Event(t, "cabinet", "at a cabinet"))
            self._phase = world.phase

    def end(self, time: float, reason: str) -> None:
        self.events.append(Event(float(time), "end", reason))


def nearest_obstacle(footprint: np.ndarray, segments: np.ndarray, people: np.ndarray) -> float:
    """Metres from the footprint polygon (4, 2) to the nearest segment (S, 2, 2) or person
    (P, 3: x, y, radius); inf when there is nothing."""
    fp = np.asarray(footprint, dtype=float)
    u = np.linspace(0.0, 1.0, EDGE_SAMPLES, endpoint=False)
    edge_points = (fp[:, None] + (np.roll(fp, -1, axis=0) - fp)[:, None] * u[None, :, None]).reshape(-1, 2)
    best = math.inf
    segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    if len(segs):
        a, d = segs[:, 0], segs[:, 1] - segs[:, 0]
        t = np.clip(np.einsum("nsk,sk->ns", edge_points[:, None] - a, d) / np.maximum((d * d).sum(axis=1), 1e-12), 0, 1)
        best = float(np.min(np.linalg.norm(edge_points[:, None] - (a + t[..., None] * d), axis=2)))
    ppl = np.asarray(people, dtype=float).reshape(-1, 3)
    if len(ppl):
        gaps = np.linalg.norm(edge_points[:, None] - ppl[None, :, :2], axis=2) - ppl[None, :, 2]
        best = min(best, float(gaps.min()))
    return max(best, 0.0)
