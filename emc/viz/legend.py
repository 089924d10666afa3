"""Each panel's legend band below its map: the map frame's axes and a scale bar in metres on
the first row, then every mark the panel draws, a small sample of it beside its name, in
columns as many as the panel's width holds.

The entries are fixed per panel (not per frame), so a video's frame size is known before its
first frame. Samples are drawn in pixels, with the same colours and widths as the panel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import cv2
import numpy as np

from emc.viz.canvas import ARROW_TIP, Canvas, Mark
from emc.viz.style import BGR, Style

SCALE_BAR_LENGTHS = (0.5, 1.0, 2.0, 5.0, 10.0)   # m: the round lengths a scale bar may have
AXES_TEXT_HEIGHTS = 2.0     # the axes' arrows are this many text heights long
GAP_TEXT_HEIGHTS = 0.8      # between a sample and its name, and between columns, in text heights
SAMPLE_DASH_PARTS = 5       # a dashed sample: dashes and gaps alternating, three dashes


@dataclass(frozen=True)
class Entry:
    """One line of a legend: a sample drawn `swatch`'s way in palette colours `colours` (names
    of `Palette` attributes, the main one first) at line width `width` (a `Style` width), and
    its name."""
    swatch: str
    colours: tuple[str, ...]
    label: str
    width: str = "line"


def scale_bar_length(bounds: tuple[float, float, float, float], share: float) -> float:
    """The longest round length within `share` of the map's width (the shortest on a tiny map)."""
    fitting = [m for m in SCALE_BAR_LENGTHS if m <= share * (bounds[2] - bounds[0])]
    return max(fitting) if fitting else SCALE_BAR_LENGTHS[0]


def _gap(style: Style) -> int:
    return int(round(GAP_TEXT_HEIGHTS * style.text.height))


def _swatch_w(style: Style, swatch_text_heights: float) -> int:
    return int(round(swatch_text_heights * style.text.height))


def _axes_length(style: Style) -> int:
    return int(round(AXES_TEXT_HEIGHTS * style.text.height))


def _first_row_h(style: Style) -> int:
    """The axes: the "y" above the y arrow, the arrow, and half a line below its foot."""
    return style.text.line + _axes_length(style) + style.text.line // 2


def column_width(entries: list[Entry], style: Style, swatch_text_heights: float) -> int:
    widest = max((style.text.width(e.label) for e in entries), default=0)
    return _swatch_w(style, swatch_text_heights) + 2 * _gap(style) + widest


def legend_height(entries: list[Entry], panel_w: int, style: Style, swatch_text_heights: float) -> int:
    """Pixels the legend band of `entries` takes in a panel `panel_w` wide."""
    columns = max(1, (panel_w - _gap(style)) // column_width(entries, style, swatch_text_heights))
    rows = math.ceil(len(entries) / columns)
    return _gap(style) + _first_row_h(style) + rows * style.text.line + _gap(style)


def draw_legend(img: np.ndarray, canvas: Canvas, entries: list[Entry], scale_m: float,
                swatch_text_heights: float, text_colour: BGR, divider: BGR) -> list[Mark]:
    """The legend band from `canvas.footer_top` down; returns a Mark per entry, the scale bar
    and each axis."""
    style, text = canvas.style, canvas.style.text
    gap, top = _gap(style), canvas.footer_top
    cv2.line(img, (0, top), (canvas.width - 1, top), divider, 1)
    marks = _axes(img, style, (gap, top + gap), text_colour)
    marks.append(_scale_bar(img, canvas, scale_m, (marks[-1].px[0] + 3 * gap, top + gap), text_colour))

    swatch_w = _swatch_w(style, swatch_text_heights)
    col_w = column_width(entries, style, swatch_text_heights)
    columns = max(1, (canvas.width - gap) // col_w)
    first = top + gap + _first_row_h(style)
    for k, entry in enumerate(entries):
        row, col = divmod(k, columns)
        x0 = gap + col * col_w
        mid = first + row * text.line + text.line // 2
        colours = [getattr(style.colour, name) for name in entry.colours]
        SWATCHES[entry.swatch](img, style, colours, getattr(style, entry.width), (x0, mid), swatch_w)
        text.put(img, entry.label, (x0 + swatch_w + gap, mid + text.height // 2), text_colour)
        marks.append(Mark("legend", entry.label, (x0 + swatch_w // 2, mid), colours[0], swatch_w))
    return marks


def _axes(img: np.ndarray, style: Style, corner: tuple[int, int], colour: BGR) -> list[Mark]:
    """x to the right and y up from one origin, labelled; `corner` is the icon's top left."""
    text = style.text
    length = _axes_length(style)
    origin = (corner[0] + text.width("y"), corner[1] + text.line + length)
    x_tip, y_tip = (origin[0] + length, origin[1]), (origin[0], origin[1] - length)
    for tip in (x_tip, y_tip):
        cv2.arrowedLine(img, origin, tip, colour, style.thin, cv2.LINE_AA, 0, ARROW_TIP)
    text.put(img, "x", (x_tip[0] + _gap(style) // 2, x_tip[1] + text.height // 2), colour)
    text.put_centred(img, "y", (y_tip[0], corner[1] + text.height / 2), colour)
    end = x_tip[0] + _gap(style) // 2 + text.width("x")
    text.put(img, "map frame", (end + _gap(style), origin[1]), colour)
    end += _gap(style) + text.width("map frame")
    return [Mark("axis", "x", x_tip, colour, length), Mark("axis", "y", y_tip, colour, length),
            Mark("axes_end", "", (end, origin[1]), colour)]


def _scale_bar(img: np.ndarray, canvas: Canvas, metres: float, corner: tuple[int, int], colour: BGR) -> Mark:
    """A bar `metres` long at the canvas's scale, ticked at both ends, its length written after it."""
    style, text = canvas.style, canvas.style.text
    length = int(round(metres * canvas.ppm))
    y = corner[1] + text.line + _axes_length(style)          # level with the x axis
    x0, x1 = corner[0], corner[0] + length
    cv2.line(img, (x0, y), (x1, y), colour, style.thick)
    for x in (x0, x1):
        cv2.line(img, (x, y - text.height // 2), (x, y), colour, style.thin)
    label = f"{metres:g} m"
    text.put(img, label, (x1 + _gap(style), y + text.height // 2), colour)
    return Mark("scale_bar", label, (x0, y), colour, length)


# ---------------------------------------------------------------------------------------------
# Samples: each draws into the box [x0, x0 + w] around row `mid`, h = the text height
# ---------------------------------------------------------------------------------------------

Swatch = Callable[[np.ndarray, Style, list[BGR], int, tuple[int, int], int], None]


def _line(img, style, colours, width, at, w) -> None:
    x0, mid = at
    cv2.line(img, (x0, mid), (x0 + w, mid), colours[0], width, cv2.LINE_AA)


def _dashed(img, style, colours, width, at, w) -> None:
    x0, mid = at
    n = SAMPLE_DASH_PARTS
    for k in range(0, n, 2):
        cv2.line(img, (x0 + k * w // n, mid), (x0 + (k + 1) * w // n, mid), colours[0], width, cv2.LINE_AA)


def _dots(img, style, colours, width, at, w) -> None:
    x0, mid = at
    for k, colour in enumerate(colours):      # one dot per colour, spread along the sample
        cx = x0 + (2 * k + 1) * w // (2 * len(colours))
        cv2.circle(img, (cx, mid), style.dot + 1, colour, -1, cv2.LINE_AA)


def _disc(img, style, colours, width, at, w) -> None:
    cv2.circle(img, (at[0] + w // 2, at[1]), style.text.height // 2, colours[0], -1, cv2.LINE_AA)


def _rect(img, style, colours, width, at, w) -> tuple[tuple[int, int], tuple[int, int]]:
    h = style.text.height
    return (at[0] + w // 4, at[1] - h // 2), (at[0] + 3 * w // 4, at[1] + h // 2)


def _outline(img, style, colours, width, at, w) -> None:
    p, q = _rect(img, style, colours, width, at, w)
    cv2.rectangle(img, p, q, colours[0], width, cv2.LINE_AA)


def _fill(img, style, colours, width, at, w) -> None:
    """Filled in colours[0], edged in colours[1] when given."""
    p, q = _rect(img, style, colours, width, at, w)
    cv2.rectangle(img, p, q, colours[0], -1)
    if len(colours) > 1:
        cv2.rectangle(img, p, q, colours[1], style.thin, cv2.LINE_AA)


def _box(img, style, colours, width, at, w) -> None:
    """A crossed square: filled colours[0], edge and cross colours[1]."""
    p, q = _rect(img, style, colours, width, at, w)
    _fill(img, style, colours, width, at, w)
    cv2.line(img, p, q, colours[1], style.thin, cv2.LINE_AA)
    cv2.line(img, (p[0], q[1]), (q[0], p[1]), colours[1], style.thin, cv2.LINE_AA)


def _cabinet(img, style, colours, width, at, w) -> None:
    """colours: body (filled when a third colour, the edge, is given; else outlined), front, number."""
    p, q = _rect(img, style, colours, width, at, w)
    if len(colours) > 3:
        cv2.rectangle(img, p, q, colours[0], -1)
        cv2.rectangle(img, p, q, colours[3], style.thin, cv2.LINE_AA)
    else:
        cv2.rectangle(img, p, q, colours[0], style.thin, cv2.LINE_AA)
    cv2.line(img, (p[0], q[1]), q, colours[1], style.thick, cv2.LINE_AA)
    style.text.put_centred(img, "3", ((p[0] + q[0]) / 2, (p[1] + q[1]) / 2), colours[2])


def _arrow(img, style, colours, width, at, w) -> None:
    x0, mid = at
    cv2.arrowedLine(img, (x0, mid), (x0 + w, mid), colours[0], width, cv2.LINE_AA, 0, ARROW_TIP)


def _robot(img, style, colours, width, at, w) -> None:
    """The footprint (outlined, or filled when a second colour, the heading's, is given) and its heading."""
    h = style.text.height
    p, q = (at[0], at[1] - h // 2), (at[0] + h // 2, at[1] + h // 2)
    if len(colours) > 1:
        cv2.rectangle(img, p, q, colours[0], -1)
    else:
        cv2.rectangle(img, p, q, colours[0], width, cv2.LINE_AA)
    heading = colours[-1]
    cv2.arrowedLine(img, ((p[0] + q[0]) // 2, at[1]), (at[0] + w, at[1]), heading, width, cv2.LINE_AA, 0, ARROW_TIP)


def _cross(img, style, colours, width, at, w) -> None:
    c, r = (at[0] + w // 2, at[1]), style.text.height // 2
    cv2.line(img, (c[0] - r, c[1] - r), (c[0] + r, c[1] + r), colours[0], width, cv2.LINE_AA)
    cv2.line(img, (c[0] - r, c[1] + r), (c[0] + r, c[1] - r), colours[0], width, cv2.LINE_AA)


def _line_and_dots(img, style, colours, width, at, w) -> None:
    """A line in colours[0] with dots in the last colour at both ends and the middle."""
    _line(img, style, colours, width, at, w)
    for x in (at[0], at[0] + w // 2, at[0] + w):
        cv2.circle(img, (x, at[1]), max(style.dot, 2), colours[-1], -1, cv2.LINE_AA)


def _ring(img, style, colours, width, at, w) -> None:
    """A circle, with the proximity's points as dots inside it when a second colour is given."""
    c, r = (at[0] + w // 2, at[1]), style.text.height // 2
    cv2.circle(img, c, r, colours[0], width, cv2.LINE_AA)
    if len(colours) > 1:
        cv2.circle(img, (c[0] + r // 2, c[1]), max(1, style.dot - 1), colours[1], -1, cv2.LINE_AA)


SWATCHES: dict[str, Swatch] = {
    "line": _line, "dashed": _dashed, "dots": _dots, "disc": _disc, "outline": _outline, "fill": _fill,
    "box": _box, "cabinet": _cabinet, "arrow": _arrow, "robot": _robot, "cross": _cross,
    "line_and_dots": _line_and_dots, "ring": _ring,
}
