"""The simulator's ground truth at one moment, as `sim.simulator.Simulator.truth()` hands it out."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from emc.geometry import Pose


@dataclass(frozen=True)
class GroundTruth:
    """What only the simulator knows, for drawing and for tests."""
    time: float
    pose: Pose
    footprint: np.ndarray      # (4, 2) world
    segments: np.ndarray       # (S, 2, 2) everything the laser sees, shut doors included
    people: np.ndarray         # (P, 3) x, y, radius
    scan_points: np.ndarray    # (K, 2) world points of the last scan's valid beams
    finish_line: np.ndarray | None
    # the same world by kind, for drawing each its own way (emc.viz.truth_panel)
    walls: np.ndarray                  # (W, 2, 2) the world's wall faces
    cabinets: tuple[np.ndarray, ...]   # each (k, 2) polygon; its first edge is the front
    cabinet_fronts: np.ndarray         # (C, 2, 2)
    visit_squares: np.ndarray          # (C, 4, 2) where the robot stands to visit each
    start_area: np.ndarray | None      # (k, 2) polygon
    start_footprint: np.ndarray        # (k, 2) world: the robot where it started
    objects: tuple[np.ndarray, ...]    # boxes standing now: the scenario's objects and the fault blocks up
    shut_doors: np.ndarray             # (K, 2, 2) what blocks now of each door shut (or still sliding open)
    request_doors_shut: np.ndarray     # (K,) bool: that door is a request door (else shut for good)
