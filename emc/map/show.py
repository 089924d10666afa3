"""A world drawn to a PNG without running anything: walls, cabinets (id, front, visit square),
doorways (request, closed and open ones drawn apart), the start area and pose, the scenario's
objects and people, and the roadmap the planner would build, with a scale bar in metres.

Drawn with `emc.visualization.Canvas` (the project's world-to-pixel drawing) on white, at the
viz config's scale unless that would make the image wider or taller than MAX_IMAGE_PX.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import cv2
import numpy as np

from emc.config import Config, load_config
from emc.planner.roadmap import Roadmap, build_roadmap
from emc.visualization import (BLACK, BLUE, CABINET, DARK_BLUE, DEST_RED, FINISH, FONT, HEADER_PX, LOOSE,
                               ORANGE, PERSON, PURPLE, RED, START_GREEN, WHITE, Canvas, save_png)
from emc.map.world import load_any_world
from sim.world import World

MAX_IMAGE_PX = 2000                # the image's width and height at most, whatever the map's size
THICK_WALLS_PPM = 40               # walls are drawn 2 px wide from this scale on, else 1 px
SCALE_BAR_PX = 150                 # the scale bar is the round length nearest this many pixels
SCALE_BAR_STEPS = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)   # m: the round lengths
LABEL_SCALE = 0.5                  # cv2 font scale of the cabinet ids (pixels, whatever the map's scale)
MARGIN_M = 0.5                     # m of room around the map
OPEN_DOOR = (120, 120, 120)
OBJECT = (180, 180, 180)
ROADMAP_LINK, ROADMAP_NODE = LOOSE, DARK_BLUE


def challenge_of(path: str | Path) -> str:
    """hospital when the world has cabinets, else escape (YAML worlds: their sidecar says)."""
    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        from emc.map.world import read_sidecar
        return "hospital" if read_sidecar(path).get("cabinets") else "escape"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return "hospital"                              # load_world will name what is wrong
    return "hospital" if isinstance(data, dict) and data.get("cabinets") else "escape"


def _scale(bounds: tuple[float, float, float, float], ppm: int, margin: int) -> int:
    """Pixels a metre: the config's, unless the image would pass MAX_IMAGE_PX."""
    xmin, ymin, xmax, ymax = bounds
    fit_w = (MAX_IMAGE_PX - 2 * margin - 2) / max(xmax - xmin, 1e-9)
    fit_h = (MAX_IMAGE_PX - 2 * margin - HEADER_PX - 2) / max(ymax - ymin, 1e-9)
    return max(1, min(int(ppm), int(math.floor(min(fit_w, fit_h)))))


def _bounds(world: World) -> tuple[float, float, float, float]:
    xmin, ymin, xmax, ymax = world.map.bounds()
    s = world.scenario.start
    return (min(xmin, s.x) - MARGIN_M, min(ymin, s.y) - MARGIN_M, max(xmax, s.x) + MARGIN_M, max(ymax, s.y) + MARGIN_M)


def draw_world(world: World, roadmap: Roadmap | None, config: Config) -> np.ndarray:
    """BGR image of the world (and its roadmap, if given)."""
    bounds = _bounds(world)
    ppm = _scale(bounds, config.viz.pixels_per_metre, config.viz.margin_px)
    canvas = Canvas(bounds, dataclasses.replace(config.viz, pixels_per_metre=ppm))
    img = canvas.blank(WHITE)
    gmap, sc = world.map, world.scenario

    if gmap.start_area is not None:
        canvas.polygon(img, gmap.start_area, (215, 245, 215))
        canvas.polyline(img, gmap.start_area, START_GREEN, 1, closed=True)
    for obj in sc.objects:
        canvas.polygon(img, obj, OBJECT)
    if roadmap is not None and len(roadmap.nodes):
        if len(roadmap.links):
            canvas.segments(img, roadmap.nodes[roadmap.links], ROADMAP_LINK, 1)
        canvas.points(img, roadmap.nodes, ROADMAP_NODE, 3)
    canvas.segments(img, gmap.wall_segments(), BLACK, 2 if ppm >= THICK_WALLS_PPM else 1)

    doors = gmap.door_segments()
    for k, door in enumerate(doors):
        if k in sc.closed_doors:
            canvas.segments(img, door, RED, 3)
        elif k in sc.request_doors:
            canvas.dashed(img, door, ORANGE, 3, dash=0.06)
        else:
            canvas.dashed(img, door, OPEN_DOOR, 1, dash=0.06)

    for i in range(len(gmap.cabinets)):
        poly = gmap.cabinet_polygon(i)
        canvas.polygon(img, poly, CABINET)
        canvas.dashed(img, _closed(gmap.cabinet_visit_square(i)), PURPLE, 1, dash=0.04)
        canvas.segments(img, gmap.cabinet_front(i), PURPLE, 3)
        u, v = canvas.pixel((poly[:, 0].max(), poly[:, 1].max()))
        cv2.putText(img, str(i), (u + 3, v - 3), FONT, LABEL_SCALE, DEST_RED, 1, cv2.LINE_AA)

    for person in sc.people:
        canvas.polyline(img, person.path, PERSON, 1)
        canvas.circle(img, person.path[0], person.radius, PERSON, 1)
    if sc.finish_line is not None:
        canvas.dashed(img, sc.finish_line, FINISH, 2, dash=0.1)

    s = sc.start
    canvas.polyline(img, _footprint(sc.footprint, s.x, s.y, s.a), BLUE, 2, closed=True)
    canvas.arrow(img, (s.x, s.y), (s.x + 0.35 * math.cos(s.a), s.y + 0.35 * math.sin(s.a)), BLUE, 2)

    _scale_bar(img, canvas, ppm)
    n_req, n_closed = len(sc.request_doors), len(sc.closed_doors)
    road = ("roadmap: none (escape)" if roadmap is None else
            f"roadmap ({roadmap.source}): {len(roadmap.nodes)} nodes, {len(roadmap.links)} links")
    canvas.header(img, [
        f"{world.path}  ({world.challenge})",
        f"{len(gmap.walls)} wall faces, {len(doors)} doorways ({n_req} request: orange dashes, "
        f"{n_closed} closed: red, {len(doors) - n_req - n_closed} open: grey), {len(gmap.cabinets)} cabinets",
        road,
        f"start ({s.x:.2f}, {s.y:.2f}, {s.a:+.2f} rad)   {ppm} px/m",
    ], BLACK)
    return img


def _closed(polygon: np.ndarray) -> np.ndarray:
    return np.stack((polygon, np.roll(polygon, -1, axis=0)), axis=1)


def _footprint(footprint: np.ndarray, x: float, y: float, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return footprint @ np.array([[c, s], [-s, c]]) + (x, y)


def _scale_bar(img: np.ndarray, canvas: Canvas, ppm: int) -> None:
    """A bar of a round length in the bottom-left margin, labelled in metres."""
    length = min(SCALE_BAR_STEPS, key=lambda m: abs(m * ppm - SCALE_BAR_PX))
    x0, y0 = 10, img.shape[0] - 10
    x1 = x0 + int(round(length * ppm))
    cv2.line(img, (x0, y0), (x1, y0), BLACK, 3)
    for x in (x0, x1):
        cv2.line(img, (x, y0 - 5), (x, y0), BLACK, 1)
    cv2.putText(img, f"{length:g} m", (x1 + 6, y0), FONT, 0.45, BLACK, 1, cv2.LINE_AA)


def show_world(world_path: str | Path, out: str | Path, config: Config | None = None) -> tuple[World, Roadmap | None]:
    """Load a world (JSON, or YAML with its sidecar), build its roadmap if it is a hospital, and
    write the drawing to `out`. Raises WorldFileError / ValueError on bad input."""
    config = config or load_config()
    world = load_any_world(world_path, challenge_of(world_path))
    roadmap = build_roadmap(world.map, config.roadmap) if world.challenge == "hospital" else None
    save_png(out, draw_world(world, roadmap, config))
    return world, roadmap
