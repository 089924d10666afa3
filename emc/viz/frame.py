"""Both panels into one frame. Each panel's static part (the map, the legend, the scale bar)
is drawn once per layout and map and copied into every frame: one memcpy instead of
redrawing (and of filling megabytes with a colour, which alone took ~1.5 ms)."""
from __future__ import annotations

from typing import Any, Callable

import cv2
import numpy as np

from emc.config import VizConfig
from emc.geometry import Pose
from emc.viz.canvas import Bounds, Mark
from emc.viz.layout import Layout, plan
from emc.viz.legend import draw_legend
from emc.viz.model_panel import MODEL_LEGEND, draw_global_map, draw_roadmap, draw_world_model
from emc.viz.model_panel import header_lines as model_header
from emc.viz.trails import Trails
from emc.viz.truth_panel import TRUTH_LEGEND, TruthLike, draw_static, draw_truth, static_key
from emc.viz.truth_panel import header_lines as truth_header
from emc.world_model import WorldModel

CACHE_SIZE = 8               # layouts and backgrounds kept: a long test session must not hoard them

_layouts: dict[tuple, Layout] = {}
_backgrounds: dict[tuple, tuple[tuple, np.ndarray, list[Mark]]] = {}   # (layout, panel) -> (keyed on, image, marks)


def _bounded(cache: dict, key: Any, value: Any) -> Any:
    if len(cache) >= CACHE_SIZE:
        cache.clear()
    cache[key] = value
    return value


def layout(bounds: Bounds, config: VizConfig) -> Layout:
    """The layout for these bounds and config (cached)."""
    key = (tuple(float(b) for b in bounds), config)
    found = _layouts.get(key)
    return found if found is not None else _bounded(_layouts, key, plan(bounds, config, (MODEL_LEGEND, TRUTH_LEGEND)))


def _same(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(x is y for x, y in zip(a, b))


def _background(lay: Layout, panel: str, keyed_on: tuple,
                draw: Callable[[], tuple[np.ndarray, list[Mark]]]) -> tuple[np.ndarray, list[Mark]]:
    """A panel's static image, redrawn only when what it is keyed on (by identity) changes."""
    key = (id(lay), panel)
    keyed_on = (lay, *keyed_on)              # the layout too: an id may be reused once it is dropped
    found = _backgrounds.get(key)
    if found is None or not _same(found[0], keyed_on):
        found = _bounded(_backgrounds, key, (keyed_on, *draw()))
    return found[1], found[2]


def _model_background(lay: Layout, config: VizConfig, world: WorldModel) -> tuple[np.ndarray, list[Mark]]:
    """The map handed to the robot and the roadmap (built once by the planner: thousands of links
    on a large map, ~40 ms a frame redrawn), and the legend."""
    gmap = world.global_map

    def draw() -> tuple[np.ndarray, list[Mark]]:
        canvas, c = lay.canvas, lay.canvas.style.colour
        img = canvas.blank(c.model_background)
        marks = draw_global_map(img, canvas, gmap) if gmap is not None else []
        draw_roadmap(img, canvas, world)
        marks += draw_legend(img, canvas, MODEL_LEGEND, lay.scale_m, config.legend_swatch, c.model_text, c.divider)
        return img, marks
    return _background(lay, "model", (gmap, getattr(world, "roadmap", None)), draw)


def _truth_background(lay: Layout, config: VizConfig, truth: TruthLike | None, gmap: Any) -> tuple[np.ndarray, list[Mark]]:
    def draw() -> tuple[np.ndarray, list[Mark]]:
        canvas, c = lay.canvas, lay.canvas.style.colour
        img = canvas.blank(c.truth_background)
        marks = draw_static(img, canvas, truth, gmap.wall_segments() if gmap is not None else None)
        marks += draw_legend(img, canvas, TRUTH_LEGEND, lay.scale_m, config.legend_swatch, c.truth_text, c.divider)
        if lay.stacked:                      # a divider on the side that meets the other panel
            cv2.line(img, (0, 0), (canvas.width - 1, 0), c.divider, canvas.style.line)
        else:
            cv2.line(img, (0, 0), (0, canvas.height - 1), c.divider, canvas.style.line)
        return img, marks
    return _background(lay, "truth", (gmap, *static_key(truth)), draw)


def _draw_model(img: np.ndarray, lay: Layout, config: VizConfig, world: WorldModel, anchor: Pose | None,
                trails: Trails | None) -> list[Mark]:
    background, marks = _model_background(lay, config, world)
    img[:] = background
    marks = marks + draw_world_model(img, lay.canvas, world, map_drawn=True, anchor=anchor, trails=trails,
                                     header=False)
    _restore_bands(img, background, lay)
    lay.canvas.header(img, model_header(world), lay.canvas.style.colour.model_text)
    return marks


def _restore_bands(img: np.ndarray, background: np.ndarray, lay: Layout) -> None:
    """The header and legend bands as drawn: a path or a scan reaching past the map's margin
    must not cover the legend."""
    top, bottom = lay.canvas.header_px, lay.canvas.footer_top
    img[:top] = background[:top]
    img[bottom:] = background[bottom:]


def render_model(world: WorldModel, bounds: Bounds, config: VizConfig, anchor: Pose | None = None,
                 trails: Trails | None = None) -> tuple[np.ndarray, list[Mark]]:
    """The world model's panel alone (a cabinet visit's snapshot), with the Marks drawn."""
    lay = layout(bounds, config)
    img = np.empty((lay.panel_size[1], lay.panel_size[0], 3), np.uint8)
    return img, _draw_model(img, lay, config, world, anchor, trails)


def compose(world: WorldModel, truth: TruthLike | None, bounds: Bounds, config: VizConfig,
            anchor: Pose | None = None, trails: Trails | None = None) -> tuple[np.ndarray, list[Mark]]:
    """One BGR frame, the world model and the ground truth at one scale, and every Mark drawn
    (in frame pixels; the truth panel's with kind prefixed "truth_")."""
    lay = layout(bounds, config)
    w, h = lay.panel_size
    frame = np.empty((lay.frame_size[1], lay.frame_size[0], 3), np.uint8)
    model_marks = _draw_model(frame[:h, :w], lay, config, world, anchor, trails)
    u0, v0 = lay.truth_origin
    right = frame[v0:v0 + h, u0:u0 + w]
    background, truth_marks = _truth_background(lay, config, truth, world.global_map)
    right[:] = background
    if truth is not None:
        truth_marks = truth_marks + draw_truth(right, lay.canvas, truth, trails, static_drawn=True, header=False)
        _restore_bands(right, background, lay)
    lay.canvas.header(right, truth_header(truth), lay.canvas.style.colour.truth_text)
    marks = model_marks + [Mark("truth_" + m.kind, m.text, m.px, m.colour, m.size).moved(u0, v0) for m in truth_marks]
    return frame, marks
