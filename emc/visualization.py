"""Headless OpenCV drawing of the robot's beliefs next to the simulator's ground truth: the
public face of `emc/viz/` (read its __init__ for the parts).

A frame is two panels at one scale: the robot's world model (left, or top for a wide map) and
the simulator's ground truth (right, or bottom), each with a header, a legend of every mark, a
scale bar and the map frame's axes; at most about `[viz] max_width_px` wide whatever the map.
It never opens a window, and does not import `sim`: the ground truth is duck-typed
(`TruthLike`). `Trails`, updated every tick, gives both trails and the fit history.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from emc.config import VizConfig
from emc.geometry import Pose
from emc.viz.canvas import HEADER_PX, Bounds, Canvas, Mark
from emc.viz.frame import compose, layout, render_model
from emc.viz.model_panel import draw_world_model
from emc.viz.style import FONT
from emc.viz.trails import Trails
from emc.viz.truth_panel import TruthLike, draw_truth
from emc.world_model import WorldModel

__all__ = ["Bounds", "Canvas", "FONT", "HEADER_PX", "Mark", "Trails", "TruthLike", "compose",
           "draw_truth", "draw_world_model", "frame_size", "render", "render_model", "save_png"]

# The fixed BGR palette of drawings outside the two panels (emc.map.show's world picture); the
# panels take theirs from [viz] in config.toml.
PURPLE, GREEN, RED, ORANGE = (200, 60, 190), (0, 220, 0), (40, 40, 255), (0, 150, 255)
LIGHT_BLUE, DARK_BLUE, LOOSE = (250, 206, 135), (200, 50, 0), (210, 210, 210)
WHITE, GREY, BLACK, BLUE = (255, 255, 255), (150, 150, 150), (0, 0, 0), (220, 60, 0)
CABINET, CABINET_FRONT, START_GREEN = (0, 170, 220), (0, 255, 255), (0, 140, 0)
PATH_GREEN, DEST_RED, ROBOT = (0, 200, 0), (0, 0, 230), (255, 255, 0)
PERSON, FINISH = (30, 110, 230), (0, 160, 0)


def frame_size(bounds: Bounds, config: VizConfig) -> tuple[int, int]:
    """(width, height) of `render`'s frames, for opening a video (emc/video.py) before the first frame."""
    return layout(bounds, config).frame_size


def render(world: WorldModel, truth: TruthLike | None, bounds: Bounds, config: VizConfig,
           anchor: Pose | None = None, trails: Trails | None = None) -> np.ndarray:
    """One BGR frame: the world model and the ground truth (None: "not available"), same scale;
    anchor: where the robot's zero frame is drawn before its first fit; trails: both trails."""
    return compose(world, truth, bounds, config, anchor, trails)[0]


def save_png(path: str | Path, frame: np.ndarray) -> None:
    try:
        ok = cv2.imwrite(str(path), frame)
    except cv2.error as exc:
        raise ValueError(f"cannot write {path}: {exc}") from None
    if not ok:
        raise ValueError(f"cannot write {path}")
