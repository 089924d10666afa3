"""A world's heightmap twin: the world drawn as the course simulator's heightmap and imported
back the way a user of the course's maps would (`python -m emc.map import`), with the same
cabinets, start and scenario, so that a run of each can be compared.

The heightmap keeps walls, furniture and cabinets (black) and request doors (grey); a closed
door is drawn as wall, so the twin has it as wall, not as a doorway. The importer numbers
cabinets its own way (by position), so the requested order is mapped onto its ids.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from emc.map.world import import_heightmap
from sim.world import parse_world
from sim.hospital_gen import write_world


def heightmap_twin(data: dict, order: list[int], folder: str | Path, name: str = "world") -> tuple[dict, list[int]]:
    """(the imported world dict with data's scenario, the order in the twin's cabinet ids)."""
    folder = Path(folder)
    png = folder / f"{name}.png"
    write_world(data, folder / f"{name}.json", heightmap=png)
    world = parse_world(data, name, "hospital")
    specs = []
    centres = []
    for i in range(len(world.map.cabinets)):
        centre = world.map.cabinet_polygon(i).mean(axis=0)
        mid = world.map.cabinet_front(i).mean(axis=0)
        specs.append((float(centre[0]), float(centre[1]), math.atan2(mid[1] - centre[1], mid[0] - centre[0])))
        centres.append(centre)
    start = world.map.start_area.mean(axis=0)
    imported = import_heightmap(png.with_suffix(".yaml"), specs, start=(float(start[0]), float(start[1])))
    twin = imported.world
    twin_centres = np.array([np.asarray(c.polygon).mean(axis=0) for c in imported.cabinets])
    ids = [int(np.argmin(np.linalg.norm(twin_centres - c, axis=1))) for c in centres]
    scenario = dict(data["scenario"])
    scenario.pop("closed_doors", None)          # drawn as wall in the heightmap
    scenario["request_doors"] = twin["scenario"].get("request_doors", [])
    twin["scenario"] = scenario
    return twin, [ids[c] for c in order]
