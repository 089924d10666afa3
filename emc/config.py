"""One typed configuration: `emc/config.toml` loaded into dataclasses.

A user file given with `--config` overrides any subset of the shipped keys. Unknown
sections or keys, and values of the wrong type, raise `ConfigError` naming the key.
"""
from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, get_type_hints

DEFAULT_PATH = Path(__file__).with_name("config.toml")


class ConfigError(ValueError):
    """A configuration file that cannot be used; the message names the key."""


@dataclass(frozen=True)
class LoopConfig:
    rate_hz: float


@dataclass(frozen=True)
class RobotConfig:
    max_vx: float
    max_vy: float
    max_va: float


@dataclass(frozen=True)
class PerceptorConfig:
    proximity_radius: float
    surroundings_radius: float
    memory_spacing: float
    fit_beam_stride: int
    fit_retry_turn: float
    min_fit_inliers: float
    align_beam_stride: int
    align_every: int
    memory_every: int
    search_after: float
    search_after_turn: float
    door_tolerance: float
    door_min_share: float
    door_bin: float
    door_open_depth: float
    map_every: int
    align_max_step: float
    align_max_turn: float
    memory_max_age: float
    memory_reach: float
    memory_stride: int
    memory_off_map: float
    memory_depth: float
    memory_depth_step: float
    door_every: int


@dataclass(frozen=True)
class ScanConfig:
    gap_distance: float
    gap_ratio: float
    max_error: float
    mean_error: float
    min_points: int
    min_length: float
    free_beams: int


@dataclass(frozen=True)
class MergeConfig:
    max_angle: float
    max_offset: float
    max_gap: float
    max_weight: float
    confirm_scans: int
    prune_after: float
    corner_radius: float
    end_noise: float


@dataclass(frozen=True)
class FeaturesConfig:
    corner_radius: float
    straight_angle_deg: float
    min_door_width: float
    max_door_width: float
    in_line_deg: float
    door_match_distance: float
    see_through_margin: float
    see_through_min_beams: int
    see_through_depth: float
    see_through_share: float
    shut_tolerance: float
    corridor_angle_deg: float
    corridor_min_depth: float
    corridor_lateral_tolerance: float


@dataclass(frozen=True)
class LocalizeConfig:
    """emc.perceptor.localize: the map's distance field, global_fit, refine and align."""
    resolution: float
    margin: float
    open_clearance: float
    fit_points: int
    score_points: int
    coarse_resolution: float
    coarse_angle_step: float
    truncate: float
    see_through: float
    min_clearance: float
    candidates: int
    coarse_separation_distance: float
    coarse_separation_angle: float
    separation_distance: float
    separation_angle: float
    unique_margin: float
    unique_inlier_margin: float
    unique_ratio: float
    refine_iterations: int
    align_iterations: int
    reject_distance: float
    reject_tight: float
    huber: float
    back_face: float
    inlier_distance: float
    min_inliers: float
    verify_jump: float
    verify_jump_angle: float
    max_jump: float
    max_jump_angle: float


@dataclass(frozen=True)
class DriveConfig:
    max_speed: float
    slow_radius: float
    repulsion_influence: float
    repulsion_gain: float
    guard_margin: float
    guard_deceleration: float
    guard_latency: float
    heading_gain: float
    turn_lookahead: float
    blind_margin: float
    blind_speed: float
    slide_below: float
    slide_directions: int
    slide_max_angle: float
    blind_heading_error: float
    arrive_distance: float
    arrive_heading: float
    blocked_time: float
    blocked_progress: float
    target_clearance: float


@dataclass(frozen=True)
class EscapeConfig:
    approach_distance: float
    pass_radius: float
    corridor_margin: float
    past_end: float
    scan_turn: float
    max_scans: int
    explore_step: float
    reject_radius: float
    max_standstill: float


@dataclass(frozen=True)
class HospitalConfig:
    max_fit_turns: int
    fit_move_step: float
    max_replans: int
    visit_depth: float
    pass_radius: float
    block_reach: float
    give_way_step: float
    pass_clearance: float
    pass_back_step: float
    pass_back_steps: int
    give_way_retreat: float
    trail_spacing: float
    trail_length: int
    door_request_distance: float
    door_request_margin: float
    door_wait: float
    door_request_cost: float
    shortcut_nodes: int
    shortcut_clearance: float
    shortcut_every: int
    heading_horizon: int
    same_block_distance: float
    visit_margin: float
    visit_heading: float


@dataclass(frozen=True)
class VizConfig:
    pixels_per_metre: int
    margin_px: int
    record_fps: float


@dataclass(frozen=True)
class RoadmapConfig:
    clearance: float
    door_clearance: float
    door_side_distance: float
    spread_spacing: float
    thin_distance: float
    max_link_length: float
    cabinet_node_depth: float
    gap_min_width: float
    gap_max_width: float
    gap_in_line_deg: float
    gap_merge_distance: float
    resolution: float


@dataclass(frozen=True)
class Config:
    loop: LoopConfig
    robot: RobotConfig
    perceptor: PerceptorConfig
    scan: ScanConfig
    merge: MergeConfig
    features: FeaturesConfig
    localize: LocalizeConfig
    drive: DriveConfig
    escape: EscapeConfig
    hospital: HospitalConfig
    viz: VizConfig
    roadmap: RoadmapConfig


def _coerce(value: Any, kind: type, where: str) -> Any:
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    if kind is int:
        if not float(value).is_integer():
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return int(value)
    return float(value)


def _build(cls: type, table: dict, where: str) -> Any:
    hints = get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for key in table:
        if key not in names:
            raise ConfigError(f"{where}.{key}: unknown key (known: {', '.join(sorted(names))})")
    values = {}
    for name in names:
        if name not in table:
            raise ConfigError(f"{where}.{name}: missing")
        kind = hints[name]
        if dataclasses.is_dataclass(kind):
            if not isinstance(table[name], dict):
                raise ConfigError(f"{where}.{name}: expected a table")
            values[name] = _build(kind, table[name], f"{where}.{name}")
        else:
            values[name] = _coerce(table[name], kind, f"{where}.{name}")
    return cls(**values)


def _merge(base: dict, override: dict, where: str) -> dict:
    merged = dict(base)
    for key, value in override.items():
        if key not in base:
            raise ConfigError(f"{where}{key}: unknown key (known: {', '.join(sorted(base))})")
        if isinstance(base[key], dict):
            if not isinstance(value, dict):
                raise ConfigError(f"{where}{key}: expected a table")
            merged[key] = _merge(base[key], value, f"{where}{key}.")
        else:
            merged[key] = value
    return merged


def _read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ConfigError(f"config file {path}: not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {path}: not valid TOML: {exc}") from None


def load_config(override: str | Path | None = None) -> Config:
    """The shipped defaults, with the keys of `override` (a TOML file) replacing them."""
    table = _read_toml(DEFAULT_PATH)
    if override is not None:
        try:
            table = _merge(table, _read_toml(Path(override)), "")
        except ConfigError as exc:
            raise ConfigError(f"config file {override}: {exc}") from None
    config = _build(Config, table, "config")
    _check_ranges(config)
    if config.perceptor.surroundings_radius < config.perceptor.proximity_radius:
        raise ConfigError("perceptor.surroundings_radius: must not be below proximity_radius "
                          f"({config.perceptor.proximity_radius:g}), got {config.perceptor.surroundings_radius:g}")
    return config


def _check_ranges(config: Config) -> None:
    positive = {
        "loop.rate_hz": config.loop.rate_hz,
        "robot.max_vx": config.robot.max_vx,
        "robot.max_vy": config.robot.max_vy,
        "robot.max_va": config.robot.max_va,
        "perceptor.proximity_radius": config.perceptor.proximity_radius,
        "perceptor.align_every": config.perceptor.align_every,
        "perceptor.memory_every": config.perceptor.memory_every,
        "perceptor.search_after": config.perceptor.search_after,
        "perceptor.search_after_turn": config.perceptor.search_after_turn,
        "perceptor.align_beam_stride": config.perceptor.align_beam_stride,
        "perceptor.surroundings_radius": config.perceptor.surroundings_radius,
        "scan.gap_distance": config.scan.gap_distance,
        "scan.max_error": config.scan.max_error,
        "scan.mean_error": config.scan.mean_error,
        "scan.min_points": config.scan.min_points,
        "merge.max_angle": config.merge.max_angle,
        "merge.max_offset": config.merge.max_offset,
        "merge.max_weight": config.merge.max_weight,
        "merge.confirm_scans": config.merge.confirm_scans,
        "merge.prune_after": config.merge.prune_after,
        "merge.corner_radius": config.merge.corner_radius,
        "merge.end_noise": config.merge.end_noise,
        "viz.pixels_per_metre": config.viz.pixels_per_metre,
        "viz.record_fps": config.viz.record_fps,
        "perceptor.memory_max_age": config.perceptor.memory_max_age,
        "perceptor.memory_depth_step": config.perceptor.memory_depth_step,
        "drive.slide_directions": config.drive.slide_directions,
        "hospital.pass_back_step": config.hospital.pass_back_step,
        "hospital.give_way_retreat": config.hospital.give_way_retreat,
        "hospital.trail_spacing": config.hospital.trail_spacing,
        "hospital.trail_length": config.hospital.trail_length,
        "hospital.door_request_distance": config.hospital.door_request_distance,
        "hospital.door_request_margin": config.hospital.door_request_margin,
        "hospital.door_wait": config.hospital.door_wait,
        "hospital.door_request_cost": config.hospital.door_request_cost,
        "hospital.shortcut_nodes": config.hospital.shortcut_nodes,
        "hospital.shortcut_clearance": config.hospital.shortcut_clearance,
        "hospital.shortcut_every": config.hospital.shortcut_every,
        "hospital.heading_horizon": config.hospital.heading_horizon,
        "hospital.same_block_distance": config.hospital.same_block_distance,
        "hospital.visit_margin": config.hospital.visit_margin,
        "hospital.visit_heading": config.hospital.visit_heading,
    }
    for key, value in positive.items():
        if not value > 0:
            raise ConfigError(f"{key}: must be positive, got {value}")
    not_negative = {
        "perceptor.memory_depth": config.perceptor.memory_depth,
        "perceptor.memory_reach": config.perceptor.memory_reach,
        "drive.slide_below": config.drive.slide_below,
        "drive.slide_max_angle": config.drive.slide_max_angle,
        "drive.blind_heading_error": config.drive.blind_heading_error,
        "hospital.pass_back_steps": config.hospital.pass_back_steps,
    }
    for key, value in not_negative.items():
        if not value >= 0:
            raise ConfigError(f"{key}: must not be negative, got {value}")


def replace(config: Config, section: str, **changes: Any) -> Config:
    """A copy of `config` with some keys of one section changed (for tests and flags)."""
    return dataclasses.replace(config, **{section: dataclasses.replace(getattr(config, section), **changes)})
