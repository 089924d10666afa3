"""A heightmap made into a hospital world (the contract's JSON form), and YAML worlds with their
sidecar (`NAME.world.json` beside `NAME.yaml`) for `--world` (`load_any_world`, which hands them to `sim.world` to check).

The steps: classify the pixels; pick the robot's floor (the floor region holding the start,
or the largest one); close the map with the image's border when that floor runs to the edge;
trace the walls; take the cabinets; fit the start area; one doorway per grey region, all of
them request doors (shut at the start, opened on request: the course simulator's doors).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from emc.map.cabinets import (START_CLEARANCE, START_MIN_SIDE, Cabinet, cabinet_at, cabinets_from_squares,
                              distance_to_obstacles, largest_open_spot, order_cabinets, polygon_mask, start_area_at)
from emc.map.heightmap import (Heightmap, MapImportError, find_doors, floor_regions, outline_segments,
                               read_heightmap, touches_edge, trace_outlines)
from emc.global_map import WorldFileError
from sim.world import World, load_world, parse_world

SQUARES = "squares"                # cabinets: every square block
COORD_DIGITS = 4                   # coordinates written to 0.1 mm
SIDECAR_SUFFIX = ".world.json"
SIDECAR_KEYS = ("cabinets", "start", "scenario")

CabinetSpec = tuple[float, float, float]            # x, y, heading of the front


@dataclass(frozen=True, eq=False)
class Imported:
    world: dict                    # the world file's content (contract format, with `scenario`)
    cabinets: list[Cabinet]        # by id
    doors: np.ndarray              # (D, 2, 2) world, by index
    border_closed: bool            # the image's border was made a wall
    start_area: np.ndarray         # (4, 2) world


def import_heightmap(path: str | Path, cabinets: Sequence[CabinetSpec] | str = (),
                     start: tuple[float, float] | None = None, cabinet_names: Sequence[str] | None = None,
                     start_name: str = "--start") -> Imported:
    """The world of a heightmap image or map_server YAML. cabinets: (x, y, heading) each, or
    "squares"; start: the start area's centre, else the most open spot. Names are used in
    messages (a CLI option or a sidecar key). Raises MapImportError naming what is wrong."""
    hm = read_heightmap(path)
    frame = hm.frame
    labels = floor_regions(hm)
    region = _robot_floor(hm, labels, start, start_name)
    border = touches_edge(labels, region)
    outlines = trace_outlines(hm.solid, close_border=border)

    if isinstance(cabinets, str):
        if cabinets != SQUARES:
            raise MapImportError(f"cabinets: {cabinets!r}: expected {SQUARES!r} or a list of cabinets")
        found = cabinets_from_squares(hm, outlines, distance_to_obstacles(frame, hm.free))
        if not found:
            raise MapImportError(f"{hm.source}: cabinets {SQUARES}: no free-standing "
                                 "0.3-0.5 m square block in the map")
    else:
        names = list(cabinet_names) if cabinet_names is not None else [f"cabinet {c}" for c in cabinets]
        found = [cabinet_at(hm, outlines, *spec, name) for spec, name in zip(cabinets, names)]
        used = [c.outline for c in found if c.outline is not None]
        if len(set(used)) != len(used):
            raise MapImportError(f"{hm.source}: two cabinets given on the same block")
    found = order_cabinets(found)

    free = hm.free
    for c in found:
        if c.outline is None:                       # drawn squares are obstacles for the start area
            free = free & ~polygon_mask(frame, c.polygon)
    clearance = distance_to_obstacles(frame, free)
    if start is None:
        centre = largest_open_spot(frame, clearance, (labels == region) & free)
        if centre is None:
            raise MapImportError(f"{hm.source}: no spot on the floor is {START_CLEARANCE:g} m clear of walls")
        where = f"the most open spot ({centre[0]:.3f}, {centre[1]:.3f})"
    else:
        centre, where = np.array(start, dtype=float), f"{start_name} {start[0]:g},{start[1]:g}"
    area = start_area_at(frame, clearance, centre)
    if area is None:
        raise MapImportError(f"{where}: not even a {START_MIN_SIDE:g} m square there is "
                             f"{START_CLEARANCE:g} m clear of walls, doors and cabinets")

    used = {c.outline for c in found}
    kept = [o for k, o in enumerate(outlines) if k not in used]
    doors = find_doors(hm, outline_segments(kept, frame))
    world = _world_dict(hm, [frame.to_world(o.uv) for o in kept], doors, found, area, border)
    return Imported(world, found, doors, border, area)


def _robot_floor(hm: Heightmap, labels: np.ndarray, start: tuple[float, float] | None, name: str) -> int:
    """The floor region's label: the one holding the start, or the largest one."""
    if start is not None:
        col, row = hm.frame.pixel_of(np.array(start, dtype=float))
        if not hm.frame.inside(col, row):
            raise MapImportError(f"{name} {start[0]:g},{start[1]:g}: outside the map's image")
        if hm.solid[row, col] or hm.door[row, col]:
            what = "a wall" if hm.solid[row, col] else "a door"
            raise MapImportError(f"{name} {start[0]:g},{start[1]:g}: in {what}")
        return int(labels[row, col])
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0                                     # label 0 is solid
    if sizes.max() == 0:
        raise MapImportError(f"{hm.source}: the map has no floor")
    return int(np.argmax(sizes))


class _Points:
    """The world's `points`, appended chain by chain."""

    def __init__(self):
        self.xy: list[tuple[float, float]] = []

    def add(self, pts: np.ndarray) -> list[int]:
        first = len(self.xy)
        self.xy += [(round(float(x), COORD_DIGITS), round(float(y), COORD_DIGITS)) for x, y in pts]
        return list(range(first, len(self.xy)))

    def closed_chain(self, polygon: np.ndarray) -> list[list[int]]:
        idx = self.add(polygon)
        return [[idx[k], idx[(k + 1) % len(idx)]] for k in range(len(idx))]


def _world_dict(hm: Heightmap, outlines: list[np.ndarray], doors: np.ndarray, cabinets: list[Cabinet],
                area: np.ndarray, border: bool) -> dict:
    """outlines: each wall outline's world vertices, a closed chain of wall faces."""
    pts = _Points()
    wall_pairs = [pair for polygon in outlines for pair in pts.closed_chain(polygon)]
    door_pairs = [pts.add(d) for d in doors]
    cabinet_chains = [pts.closed_chain(c.polygon) for c in cabinets]
    start_chain = pts.closed_chain(area)
    centre = area.mean(axis=0)
    note = "closed with the image's border; " if border else ""
    return {
        "_comment": f"Imported from the heightmap {hm.source} by python -m emc.map ({note}"
                    f"doors from grey regions: {len(doors)}, all request doors; cabinets front first).",
        "points": [{"x": x, "y": y} for x, y in pts.xy],
        "walls": wall_pairs,
        "cabinets": cabinet_chains,
        "doors": door_pairs,
        "start_area": start_chain,
        "scenario": {"start": {"x": round(float(centre[0]), COORD_DIGITS), "y": round(float(centre[1]), COORD_DIGITS),
                               "a": 0.0},
                     "request_doors": list(range(len(doors)))},
    }


# ---------------------------------------------------------------------------------------------
# YAML worlds: the heightmap and its sidecar
# ---------------------------------------------------------------------------------------------

def sidecar_path(yaml_path: str | Path) -> Path:
    return Path(yaml_path).with_suffix(SIDECAR_SUFFIX)


def read_sidecar(yaml_path: str | Path) -> dict:
    """The sidecar's content, checked: cabinets, start, scenario (each optional)."""
    path = sidecar_path(yaml_path)
    src = str(path)
    if not path.is_file():
        raise WorldFileError(f"{yaml_path}: a heightmap world needs its sidecar {src} "
                             "(cabinets, start, scenario: see docs/world-format.md)")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise WorldFileError(f"{src}: cannot read: {e}") from None
    except json.JSONDecodeError as e:
        raise WorldFileError(f"{src}: invalid JSON at line {e.lineno} column {e.colno}: {e.msg}") from None
    if not isinstance(data, dict):
        raise WorldFileError(f"{src}: expected a JSON object with cabinets, start, scenario")
    for key in data:
        if not key.startswith("_") and key not in SIDECAR_KEYS:
            raise WorldFileError(f"{src}: {key}: unknown key (known: {', '.join(SIDECAR_KEYS)})")
    cabinets = data.get("cabinets", [])
    if cabinets != SQUARES:
        if not isinstance(cabinets, list):
            raise WorldFileError(f"{src}: cabinets: expected {SQUARES!r} or a list of [x, y, heading]")
        for k, c in enumerate(cabinets):
            if not (isinstance(c, list) and len(c) == 3 and all(_is_number(v) for v in c)):
                raise WorldFileError(f"{src}: cabinets[{k}]: expected [x, y, heading], got {c!r}")
    if "start" in data:
        s = data["start"]
        if not (isinstance(s, list) and len(s) == 2 and all(_is_number(v) for v in s)):
            raise WorldFileError(f"{src}: start: expected [x, y], got {s!r}")
    if not isinstance(data.get("scenario", {}), dict):
        raise WorldFileError(f"{src}: scenario: expected an object, got {data['scenario']!r}")
    return data


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)


def heightmap_world_dict(yaml_path: str | Path) -> dict:
    """The world file content of a YAML heightmap with its sidecar (the sidecar's scenario merged
    over the imported one; doors it lists in closed_doors are no longer request doors unless it
    gives request_doors itself)."""
    if not Path(yaml_path).is_file():
        raise WorldFileError(f"{yaml_path}: no such file")
    side = read_sidecar(yaml_path)
    src = str(sidecar_path(yaml_path))
    cabinets = side.get("cabinets", [])
    specs = cabinets if cabinets == SQUARES else [tuple(float(v) for v in c) for c in cabinets]
    names = None if cabinets == SQUARES else [f"{src}: cabinets[{k}]" for k in range(len(cabinets))]
    start = tuple(float(v) for v in side["start"]) if "start" in side else None
    world = import_heightmap(yaml_path, specs, start, cabinet_names=names, start_name=f"{src}: start").world
    extra = side.get("scenario", {})
    scenario = world["scenario"]
    if "closed_doors" in extra and "request_doors" not in extra and isinstance(extra["closed_doors"], list):
        scenario["request_doors"] = [d for d in scenario["request_doors"] if d not in extra["closed_doors"]]
    scenario.update(extra)
    world["_comment"] += f" Sidecar: {src}."
    return world


def load_heightmap_world(yaml_path: str | Path, challenge: str, profile: str | None = None) -> World:
    """`load_world` for a .yaml/.yml: the heightmap, its sidecar, checked as any world file."""
    return parse_world(heightmap_world_dict(yaml_path), str(yaml_path), challenge, profile)


def load_any_world(path: str | Path, challenge: str, profile: str | None = None) -> World:
    """What `--world` takes: a world file (JSON), or a course heightmap's map_server YAML
    (.yaml/.yml) with its NAME.world.json sidecar. Any problem is a WorldFileError.
    `profile` (`--profile`), when given, sets scenario.profile over whatever the file says."""
    if Path(path).suffix.lower() in (".yaml", ".yml"):
        return load_heightmap_world(path, challenge, profile)
    return load_world(path, challenge, profile)
