"""The [viz] config as drawing needs it: BGR colours, line widths, text metrics.

Colours are 0xRRGGBB in config.toml (as people write them) and BGR tuples here (as OpenCV
takes them). Every colour key of `VizConfig` becomes an attribute of `Palette` of the same
name, so `style.colour.model_robot` is `[viz] model_robot`.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from types import SimpleNamespace

import cv2
import numpy as np

from emc.config import VizConfig

FONT = cv2.FONT_HERSHEY_SIMPLEX
BGR = tuple[int, int, int]


def bgr(rgb: int) -> BGR:
    """0xRRGGBB -> (blue, green, red)."""
    return (rgb & 0xFF, (rgb >> 8) & 0xFF, (rgb >> 16) & 0xFF)


def colour_keys() -> tuple[str, ...]:
    """The keys of VizConfig declared as colours (0xRRGGBB)."""
    return tuple(f.name for f in dataclasses.fields(VizConfig) if f.metadata.get("colour"))


class Palette(SimpleNamespace):
    """Every colour key of the config as a BGR tuple, under the key's name."""

    def __init__(self, config: VizConfig):
        super().__init__(**{name: bgr(int(getattr(config, name))) for name in colour_keys()})


@dataclass(frozen=True)
class Text:
    """One size of text: cv2's font scale for `height` pixels, and a line every `line` pixels."""
    height: int
    line: int
    scale: float
    thickness: int = 1

    @classmethod
    def of_height(cls, height_px: int, spacing: float) -> "Text":
        height_px = max(1, int(height_px))
        return cls(height_px, int(round(height_px * spacing)), cv2.getFontScaleFromHeight(FONT, height_px, 1))

    def width(self, text: str) -> int:
        return cv2.getTextSize(text, FONT, self.scale, self.thickness)[0][0]

    def put(self, img: np.ndarray, text: str, origin: tuple[int, int], colour: BGR) -> None:
        """`text` with its baseline's left end at `origin` (pixels)."""
        cv2.putText(img, text, (int(origin[0]), int(origin[1])), FONT, self.scale, colour, self.thickness, cv2.LINE_AA)

    def put_centred(self, img: np.ndarray, text: str, centre: tuple[float, float], colour: BGR) -> tuple[int, int]:
        """`text` centred on `centre`; returns where its baseline starts."""
        origin = (int(round(centre[0] - self.width(text) / 2)), int(round(centre[1] + self.height / 2)))
        self.put(img, text, origin, colour)
        return origin


@dataclass(frozen=True)
class Style:
    """Colours, widths and text for one frame size."""
    colour: Palette
    text: Text
    thin: int
    line: int
    thick: int
    bar: int
    dot: int
    marker_m: float
    heading_m: float
    dash_m: float
    recent_wall_s: float

    @classmethod
    def of(cls, config: VizConfig, text_px: int | None = None) -> "Style":
        """text_px None: the smallest text the config allows (panels drawn alone: replays)."""
        height = config.min_text_px if text_px is None else text_px
        return cls(Palette(config), Text.of_height(height, config.line_spacing), config.thin_px, config.line_px,
                   config.thick_px, config.bar_px, config.dot_px, config.marker_m, config.heading_m, config.dash_m,
                   config.recent_wall_s)
