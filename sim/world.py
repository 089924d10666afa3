"""Whole worlds: a world file read and checked (the map by `emc.global_map`, the scenario by
`sim.scenario`), and what `--world` takes: a world file or a course heightmap's YAML with
its sidecar. The simulator gets the whole `World`; the robot only `World.robot_view`.
"""
from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from emc.global_map import GlobalMap, Reader, WorldFileError, parse_map
from sim.realism import PROFILES
from sim.scenario import Scenario, parse_scenario


@dataclass(frozen=True, eq=False)
class World:
    path: str
    challenge: str                      # "escape" or "hospital"
    map: GlobalMap
    scenario: Scenario
    robot_view: dict                    # the raw JSON without "scenario": all the robot is handed


def with_profile(data: dict, profile: str | None) -> dict:
    """A copy of the world dict whose `scenario.profile` is `profile` (the file's own, or
    none, overridden), for `--profile`; None: the dict itself, unchanged."""
    if profile is None:
        return data
    if profile not in PROFILES:
        raise WorldFileError(f"--profile: expected one of {', '.join(PROFILES)}, got {profile!r}")
    scenario = data.get("scenario")
    if scenario is not None and not isinstance(scenario, dict):
        return data  # not a scenario at all: parse_scenario says so
    return {**data, "scenario": {**(scenario or {}), "profile": profile}}


def parse_world(data: dict, source: str, challenge: str, profile: str | None = None) -> World:
    """Check a world dict. `profile` ("ideal" or "pico"), when given, replaces scenario.profile."""
    data = with_profile(data, profile)
    gmap = parse_map(data, source, challenge)
    scenario = parse_scenario(Reader(source), data.get("scenario"), gmap, challenge)
    robot_view = copy.deepcopy({k: v for k, v in data.items() if k != "scenario"})
    return World(path=source, challenge=challenge, map=gmap, scenario=scenario, robot_view=robot_view)


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict:
    # json would silently keep the last of two equal keys; a hand-edited map should not
    seen: dict = {}
    for key, value in pairs:
        if key in seen:
            raise ValueError(f"duplicate key {key!r}")
        seen[key] = value
    return seen


def load_world(path: str | Path, challenge: str, profile: str | None = None) -> World:
    """Read and check a world file; any problem (also a missing file or bad JSON) is a WorldFileError.
    (A course heightmap with its sidecar: `emc.map.world.load_any_world`, above the simulator.)"""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise WorldFileError(f"{source}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise WorldFileError(f"{source}: cannot read: {e}") from None
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicate_keys)
    except json.JSONDecodeError as e:
        raise WorldFileError(f"{source}: invalid JSON at line {e.lineno} column {e.colno}: {e.msg}") from None
    except ValueError as e:
        raise WorldFileError(f"{source}: invalid JSON: {e}") from None
    return parse_world(data, source, challenge, profile)
