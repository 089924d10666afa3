"""Where things go in a frame: the scale, the panels side by side or stacked, each band's size.

A panel is a header band (text), the map with its margins, and a legend band. Both panels
have one size. The scale is the config's `pixels_per_metre` unless the frame would pass
`max_width_px` x `max_height_px`; then it is the largest that fits, for whichever
arrangement shows the map larger (a wide map stacks, a tall or square one stands side by
side). Text grows with the frame's width, within [min_text_px, max_text_px].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from emc.config import VizConfig
from emc.viz.canvas import Bounds, Canvas
from emc.viz.legend import Entry, legend_height, scale_bar_length
from emc.viz.style import Style

HEADER_LINES = 4             # the world model's header (phase, modes, command); the truth's has fewer
PX_PER_KPX = 1000.0          # text_px_per_kpx is per this many pixels of frame width


@dataclass(frozen=True)
class Layout:
    stacked: bool            # the truth panel below the world model's (else beside it)
    canvas: Canvas           # one panel's geometry; both panels share it
    scale_m: float           # the scale bar's length

    @property
    def panel_size(self) -> tuple[int, int]:
        return self.canvas.width, self.canvas.height

    @property
    def frame_size(self) -> tuple[int, int]:
        """(width, height) of the whole frame."""
        w, h = self.panel_size
        return (w, 2 * h) if self.stacked else (2 * w, h)

    @property
    def truth_origin(self) -> tuple[int, int]:
        """The truth panel's top-left pixel in the frame."""
        w, h = self.panel_size
        return (0, h) if self.stacked else (w, 0)


def text_px(frame_w: int, config: VizConfig) -> int:
    px = int(round(config.text_px_per_kpx * frame_w / PX_PER_KPX))
    return max(config.min_text_px, min(config.max_text_px, px))


def _arrange(bounds: Bounds, config: VizConfig, legends: tuple[list[Entry], ...], stacked: bool) -> Canvas:
    """The panel for one arrangement: the largest scale up to the config's whose frame fits."""
    w_m = max(bounds[2] - bounds[0], 1e-9)
    columns, rows = (1, 2) if stacked else (2, 1)
    margins = 2 * config.margin_px

    def panel(ppm: float) -> Canvas:
        panel_w = max(math.ceil(w_m * ppm) + margins, config.min_panel_px)
        style = Style.of(config, text_px(columns * panel_w, config))
        header = style.text.line * HEADER_LINES + (style.text.line - style.text.height)
        footer = max(legend_height(entries, panel_w, style, config.legend_swatch) for entries in legends)
        return Canvas(bounds, config, pixels_per_metre=ppm, header_px=header, footer_px=footer,
                      width=panel_w, style=style)

    def fits(canvas: Canvas) -> bool:
        return columns * canvas.width <= config.max_width_px and rows * canvas.height <= config.max_height_px

    # the largest whole scale that fits, by bisection: text and legend change with the width, so
    # the size is not a formula of the scale, but it grows with it
    lo, hi = 1, int(config.pixels_per_metre)
    if fits(panel(hi)):
        lo = hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if fits(panel(mid)) else (lo, mid)
    return panel(lo)


def plan(bounds: Bounds, config: VizConfig, legends: tuple[list[Entry], ...]) -> Layout:
    """The layout of frames of `bounds` whose panels carry `legends`."""
    side, stacked = (_arrange(bounds, config, legends, s) for s in (False, True))
    best, is_stacked = (stacked, True) if stacked.ppm > side.ppm else (side, False)
    return Layout(is_stacked, best, scale_bar_length(bounds, config.scale_bar_share))
