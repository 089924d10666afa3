"""One typed configuration: `emc/config.toml` loaded into dataclasses.

A user file given with `--config` overrides any subset of the shipped keys. Unknown
sections or keys, values of the wrong type and values outside their range raise
`ConfigError` naming the key, e.g. `roadmap.clearance: must be in (0, 2], got -1`.

Every key carries its range where it is declared (`rng(lo, hi, lo_open=..., hi_open=...)`):
wide enough that a sensible setting never meets it, tight enough that the code using the key
cannot fail on it (no division by zero, strides and counts of at least one, shares in [0, 1],
angles in [0, pi], distances positive and below a generous bound). A few keys are checked
against each other as well (`_CROSS_CHECKS`: a minimum not above its maximum).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from emc.typed_config import ConfigError, Range, build, field_range, merge, number, read_toml, rng

__all__ = ["DEFAULT_PATH", "Config", "ConfigError", "Range", "field_range", "load_config", "replace", "rng"]

DEFAULT_PATH = Path(__file__).with_name("config.toml")
PI = math.pi


@dataclass(frozen=True)
class LoopConfig:
    rate_hz: float = rng(1.0, 1000.0)


@dataclass(frozen=True)
class RobotConfig:
    max_vx: float = rng(0.0, 5.0, lo_open=True)      # divides in clip_per_axis
    max_vy: float = rng(0.0, 5.0, lo_open=True)
    max_va: float = rng(0.0, 10.0, lo_open=True)


@dataclass(frozen=True)
class PerceptorConfig:
    proximity_radius: float = rng(0.0, 10.0, lo_open=True)
    surroundings_radius: float = rng(0.0, 10.0, lo_open=True)   # >= proximity_radius
    memory_spacing: float = rng(0.001, 1.0)          # points per wall = length / spacing
    wall_memory_age: float = rng(0.0, 3600.0)
    fit_beam_stride: int = rng(1, 1000)
    fit_retry_turn: float = rng(0.0, PI)
    min_fit_inliers: float = rng(0.0, 1.0)
    last_turn_fit_margin: float = rng(0.0, 1.0)
    align_beam_stride: int = rng(1, 1000)
    align_every: int = rng(1, 1000)
    memory_every: int = rng(1, 1000)
    search_after: float = rng(0.0, 10.0, lo_open=True)
    search_after_turn: float = rng(0.0, PI, lo_open=True)
    door_tolerance: float = rng(0.0, 1.0, lo_open=True)
    door_min_share: float = rng(0.0, 1.0)
    door_bin: float = rng(0.001, 1.0)                # divides (bins along a doorway)
    door_open_depth: float = rng(0.0, 10.0)
    door_band_cell: float = rng(0.001, 10.0)
    map_every: int = rng(1, 10000)
    align_max_step: float = rng(0.0, 1.0, lo_open=True)     # divides
    align_max_turn: float = rng(0.0, PI, lo_open=True)
    memory_max_age: float = rng(0.0, 3600.0, lo_open=True)
    memory_reach: float = rng(0.0, 10.0)
    memory_stride: int = rng(1, 1000)
    memory_off_map: float = rng(0.0, 1.0)
    memory_depth: float = rng(0.0, 2.0)
    memory_depth_step: float = rng(0.001, 2.0)       # layers = depth / step
    door_every: int = rng(1, 1000)
    odometry_jump_distance: float = rng(0.0, 10.0, lo_open=True)
    odometry_jump_turn: float = rng(0.0, 6.3, lo_open=True)
    history_span: float = rng(0.1, 10.0)
    history_extrapolate: float = rng(0.0, 1.0)
    max_scan_age: float = rng(0.0, 5.0, lo_open=True)
    lost_distance: float = rng(0.0, 100.0, lo_open=True)
    lost_turn: float = rng(0.0, 100.0, lo_open=True)
    relocate_radius: float = rng(0.05, 100.0)
    relocate_growth: float = rng(1.0, 10.0)


@dataclass(frozen=True)
class PeopleConfig:
    every: int = rng(1, 1000)
    reach: float = rng(0.0, 30.0, lo_open=True)
    beam_stride: int = rng(1, 1000)
    off_map: float = rng(0.0, 1.0)
    join: float = rng(0.001, 1.0)                   # a blob's least radius is half of it
    min_points: int = rng(1, 1000)
    max_size: float = rng(0.0, 10.0, lo_open=True)
    gate: float = rng(0.0, 10.0)
    window: float = rng(0.0, 10.0, lo_open=True)
    forget_after: float = rng(0.0, 60.0)
    moving_speed: float = rng(0.0, 5.0)
    walk_time: float = rng(0.0, 60.0)
    shape_change: float = rng(0.0, 1.0)
    straightness: float = rng(0.0, 1.0)
    walker_size: float = rng(0.0, 2.0)


@dataclass(frozen=True)
class ScanConfig:
    gap_distance: float = rng(0.0, 10.0, lo_open=True)
    gap_ratio: float = rng(0.0, 100.0)
    max_error: float = rng(0.0, 1.0, lo_open=True)
    mean_error: float = rng(0.0, 1.0, lo_open=True)
    min_points: int = rng(2, 10000)                  # a line needs two points
    min_length: float = rng(0.0, 10.0)
    free_beams: int = rng(1, 10000)                  # 0 would cut between every two points


@dataclass(frozen=True)
class MergeConfig:
    max_angle: float = rng(0.0, PI / 2, lo_open=True)
    max_offset: float = rng(0.0, 1.0, lo_open=True)
    max_gap: float = rng(0.0, 10.0)
    max_weight: float = rng(0.0, 1e9, lo_open=True)
    confirm_scans: int = rng(1, 10000)
    prune_after: float = rng(0.0, 3600.0, lo_open=True)
    corner_radius: float = rng(0.0, 2.0, lo_open=True)
    end_noise: float = rng(0.0, 1.0, lo_open=True)   # divides (end_noise / hypot(end_noise, length))


@dataclass(frozen=True)
class FeaturesConfig:
    corner_radius: float = rng(0.0, 2.0, lo_open=True)
    straight_angle_deg: float = rng(0.0, 90.0)
    min_door_width: float = rng(0.0, 10.0, lo_open=True)
    max_door_width: float = rng(0.0, 10.0, lo_open=True)    # >= min_door_width
    in_line_deg: float = rng(0.0, 90.0)
    door_match_distance: float = rng(0.0, 10.0)
    see_through_margin: float = rng(0.0, 0.5, hi_open=True)  # at each side: 0.5 leaves nothing
    see_through_min_beams: int = rng(1, 10000)
    see_through_depth: float = rng(0.0, 10.0)
    see_through_share: float = rng(0.0, 1.0, lo_open=True)
    shut_tolerance: float = rng(0.0, 1.0, lo_open=True)
    corridor_angle_deg: float = rng(0.0, 90.0)
    corridor_min_depth: float = rng(0.0, 10.0)
    corridor_lateral_tolerance: float = rng(0.0, 10.0)


@dataclass(frozen=True)
class LocalizeConfig:
    """emc.perceptor.localize: the map's distance field, global_fit, refine and align."""
    resolution: float = rng(0.002, 0.2)              # finer: the field's arrays grow past 100 MB
    margin: float = rng(0.0, 10.0, lo_open=True)
    open_clearance: float = rng(0.0, 2.0, lo_open=True)
    fit_points: int = rng(10, 100000)
    score_points: int = rng(10, 100000)
    coarse_resolution: float = rng(0.0, 1.0, lo_open=True)
    coarse_angle_step: float = rng(0.005, PI)        # headings tried = 2 pi / step
    truncate: float = rng(0.0, 10.0, lo_open=True)
    see_through: float = rng(0.0, 10.0)
    min_clearance: float = rng(0.0, 1.0)
    candidates: int = rng(1, 10000)
    coarse_separation_distance: float = rng(0.0, 10.0)
    coarse_separation_angle: float = rng(0.0, PI)
    separation_distance: float = rng(0.0, 10.0)
    separation_angle: float = rng(0.0, PI)
    unique_margin: float = rng(0.0, 10.0)
    unique_inlier_margin: float = rng(0.0, 1.0)
    unique_ratio: float = rng(0.0, 10.0)
    refine_iterations: int = rng(1, 1000)
    align_iterations: int = rng(1, 1000)
    reject_distance: float = rng(0.0, 10.0, lo_open=True)
    reject_tight: float = rng(0.0, 10.0, lo_open=True)      # <= reject_distance
    huber: float = rng(0.0, 1.0, lo_open=True)       # divides (huber / max(|r|, huber))
    back_face: float = rng(0.0, 1.0)
    inlier_distance: float = rng(0.0, 10.0, lo_open=True)
    min_inliers: float = rng(0.0, 1.0)
    confirm_inliers: float = rng(0.0, 1.0)
    verify_jump: float = rng(0.0, 10.0)              # <= max_jump
    verify_jump_angle: float = rng(0.0, PI)          # <= max_jump_angle
    max_jump: float = rng(0.0, 10.0, lo_open=True)
    max_jump_angle: float = rng(0.0, PI, lo_open=True)
    search_margin: float = rng(0.0, 10.0)


@dataclass(frozen=True)
class DriveConfig:
    max_speed: float = rng(0.0, 10.0, lo_open=True)
    slow_radius: float = rng(0.0, 10.0, lo_open=True)        # divides
    arrive_deceleration: float = rng(0.0, 100.0, lo_open=True)
    arrive_gain: float = rng(0.0, 1000.0, lo_open=True)
    repulsion_influence: float = rng(0.0, 10.0, lo_open=True)  # divides
    repulsion_gain: float = rng(0.0, 10.0)
    guard_margin: float = rng(0.0, 1.0)
    guard_deceleration: float = rng(0.0, 100.0, lo_open=True)  # divides
    guard_latency: float = rng(0.0, 10.0)
    heading_gain: float = rng(0.0, 100.0, lo_open=True)
    turn_lookahead: float = rng(0.0, 10.0)
    blind_margin: float = rng(0.0, PI)
    blind_speed: float = rng(0.0, 10.0, lo_open=True)
    slide_below: float = rng(0.0, 1.0)
    slide_directions: int = rng(1, 3600)
    slide_max_angle: float = rng(0.0, PI)
    blind_heading_error: float = rng(0.0, PI)
    arrive_distance: float = rng(0.0, 10.0, lo_open=True)
    arrive_heading: float = rng(0.0, PI, lo_open=True)
    blocked_time: float = rng(0.0, 3600.0, lo_open=True)
    blocked_progress: float = rng(0.0, 10.0)
    target_clearance: float = rng(0.0, 10.0)
    occupied_time: float = rng(0.0, 60.0)
    stuck_time: float = rng(0.0, 3600.0, lo_open=True)


@dataclass(frozen=True)
class EscapeConfig:
    approach_distance: float = rng(0.0, 10.0)
    pass_radius: float = rng(0.0, 10.0, lo_open=True)
    corridor_margin: float = rng(0.0, 1.0)
    past_end: float = rng(0.0, 10.0)
    scan_turn: float = rng(0.0, 20.0, lo_open=True)
    max_scans: int = rng(1, 1000)
    explore_step: float = rng(0.0, 20.0, lo_open=True)
    reject_radius: float = rng(0.0, 10.0)
    max_standstill: float = rng(0.0, 3600.0, lo_open=True)


@dataclass(frozen=True)
class HospitalConfig:
    max_fit_turns: int = rng(1, 1000)
    fit_move_step: float = rng(0.0, 10.0, lo_open=True)
    max_replans: int = rng(0, 1000)
    visit_depth: float = rng(0.0, 1.0, lo_open=True)
    pass_radius: float = rng(0.0, 10.0, lo_open=True)
    block_reach: float = rng(0.0, 10.0, lo_open=True)
    give_way_step: float = rng(0.0, 10.0, lo_open=True)
    pass_clearance: float = rng(0.0, 10.0, lo_open=True)
    pass_back_step: float = rng(0.0, 2.0, lo_open=True)
    pass_back_steps: int = rng(0, 100)
    pass_side_margin: float = rng(0.0, 0.5)
    pass_side_step: float = rng(0.0, 1.0, lo_open=True)
    pass_side_reach: float = rng(0.0, 5.0, lo_open=True)
    give_way_retreat: float = rng(0.0, 100.0, lo_open=True)
    trail_spacing: float = rng(0.0, 10.0, lo_open=True)
    trail_length: int = rng(1, 100000)
    door_request_distance: float = rng(0.0, 10.0, lo_open=True)
    door_request_margin: float = rng(0.0, 1.0, lo_open=True)
    door_wait: float = rng(0.0, 600.0, lo_open=True)
    door_request_cost: float = rng(0.0, 1000.0, lo_open=True)
    yield_min_speed: float = rng(0.0, 5.0)
    yield_crossing: float = rng(0.0, 10.0)
    yield_look: float = rng(0.0, 100.0)
    yield_step: float = rng(0.01, 1.0)               # points along the way = look / step
    yield_lane_margin: float = rng(0.0, 1.0)
    yield_lane_beyond: float = rng(0.0, 5.0)
    yield_lane_spread: float = rng(0.0, 5.0)
    yield_lane_step: float = rng(0.01, 1.0)          # lanes tried = spread / step
    yield_robot_speed: float = rng(0.0, 5.0)
    yield_pause_reach: float = rng(0.0, 10.0)
    yield_aside: float = rng(0.0, 10.0)
    yield_side_reach: float = rng(0.0, 10.0)
    yield_back_reach: float = rng(0.0, 100.0)
    yield_max_wait: float = rng(0.0, 600.0)
    door_open_chance: float = rng(0.0, 1.0)
    shortcut_nodes: int = rng(1, 1000)
    shortcut_clearance: float = rng(0.0, 2.0, lo_open=True)
    shortcut_every: int = rng(1, 1000)
    cut_step: float = rng(0.0, 10.0, lo_open=True)
    heading_horizon: int = rng(1, 10000)
    cruise_slack: float = rng(0.0, 60.0)
    same_block_distance: float = rng(0.0, 10.0, lo_open=True)
    visit_margin: float = rng(0.0, 1.0, lo_open=True)
    visit_heading: float = rng(0.0, PI, lo_open=True)
    visit_heading_max: float = rng(0.0, PI, lo_open=True)


def colour() -> Any:
    """A colour key: 0xRRGGBB in config.toml (marked, so drawing code can list the colour keys)."""
    return field(metadata={"range": Range(0, 0xFFFFFF), "colour": True})


@dataclass(frozen=True)
class VizConfig:
    pixels_per_metre: int = rng(1, 500)              # a 20 m map at 500 px/m is a 10000 px frame
    margin_px: int = rng(0, 200)                     # replays keep frames under 1280 px with both margins
    record_fps: float = rng(1.0, 240.0)
    max_width_px: int = rng(200, 10000)
    max_height_px: int = rng(200, 10000)
    min_panel_px: int = rng(100, 5000)
    text_px_per_kpx: float = rng(1.0, 100.0)
    min_text_px: int = rng(6, 100)
    max_text_px: int = rng(6, 100)                   # >= min_text_px
    line_spacing: float = rng(1.0, 5.0)
    legend_swatch: float = rng(0.5, 10.0)
    thin_px: int = rng(1, 20)
    line_px: int = rng(1, 20)
    thick_px: int = rng(1, 20)
    bar_px: int = rng(1, 40)
    dot_px: int = rng(1, 20)
    marker_m: float = rng(0.0, 1.0, lo_open=True)
    heading_m: float = rng(0.0, 5.0, lo_open=True)
    dash_m: float = rng(0.0, 1.0, lo_open=True)
    trail_step_m: float = rng(0.0, 1.0)              # 0: a point every tick
    fit_step_m: float = rng(0.0, 1.0)
    fit_step_rad: float = rng(0.0, 1.0)
    scale_bar_share: float = rng(0.0, 1.0, lo_open=True)
    recent_wall_s: float = rng(0.0, 1e6)
    model_background: int = colour()
    model_text: int = colour()
    model_map_wall: int = colour()
    model_doorway: int = colour()
    model_cabinet: int = colour()
    model_cabinet_front: int = colour()
    model_visit_square: int = colour()
    model_start_area: int = colour()
    model_roadmap_link: int = colour()
    model_roadmap_node: int = colour()
    model_broken_link: int = colour()
    model_local_wall: int = colour()
    model_old_wall: int = colour()
    model_corner_convex: int = colour()
    model_corner_concave: int = colour()
    model_corner_loose: int = colour()
    model_laser: int = colour()
    model_door_open: int = colour()
    model_door_possible: int = colour()
    model_door_rejected: int = colour()
    model_exit: int = colour()
    model_proximity: int = colour()
    model_walking: int = colour()
    model_tracked: int = colour()
    model_free: int = colour()
    model_blocked: int = colour()
    model_path: int = colour()
    model_next_node: int = colour()
    model_destination: int = colour()
    model_robot: int = colour()
    model_trail: int = colour()
    truth_background: int = colour()
    truth_text: int = colour()
    truth_wall: int = colour()
    truth_handed_map: int = colour()
    truth_cabinet: int = colour()
    truth_cabinet_front: int = colour()
    truth_box: int = colour()
    truth_box_edge: int = colour()
    truth_person: int = colour()
    truth_door_shut: int = colour()
    truth_door_request: int = colour()
    truth_start_area: int = colour()
    truth_finish: int = colour()
    truth_laser: int = colour()
    truth_robot: int = colour()
    truth_heading: int = colour()
    truth_trail: int = colour()
    divider: int = colour()


@dataclass(frozen=True)
class RoadmapConfig:
    clearance: float = rng(0.0, 2.0, lo_open=True)
    door_clearance: float = rng(0.0, 2.0, lo_open=True)     # <= clearance
    door_side_distance: float = rng(0.0, 5.0, lo_open=True)
    spread_spacing: float = rng(0.05, 10.0)          # finer: a node per few cells, thousands of links
    thin_distance: float = rng(0.0, 10.0)
    max_link_length: float = rng(0.0, 100.0, lo_open=True)
    cabinet_node_depth: float = rng(0.0, 1.0, lo_open=True)
    gap_min_width: float = rng(0.0, 10.0, lo_open=True)
    gap_max_width: float = rng(0.0, 10.0, lo_open=True)     # >= gap_min_width
    gap_in_line_deg: float = rng(0.0, 90.0)
    gap_merge_distance: float = rng(0.0, 10.0)
    resolution: float = rng(0.005, 0.2)              # the raster: finer grows it past 10^7 cells


@dataclass(frozen=True)
class Config:
    loop: LoopConfig
    robot: RobotConfig
    perceptor: PerceptorConfig
    people: PeopleConfig
    scan: ScanConfig
    merge: MergeConfig
    features: FeaturesConfig
    localize: LocalizeConfig
    drive: DriveConfig
    escape: EscapeConfig
    hospital: HospitalConfig
    viz: VizConfig
    roadmap: RoadmapConfig


# (section, key, other key of that section, relation): config.section.key must stand in
# the relation to config.section.other; the error names `key`
_CROSS_CHECKS: tuple[tuple[str, str, str, str], ...] = (
    ("perceptor", "surroundings_radius", "proximity_radius", ">="),
    ("features", "max_door_width", "min_door_width", ">="),
    ("roadmap", "gap_max_width", "gap_min_width", ">="),
    ("roadmap", "door_clearance", "clearance", "<="),
    ("viz", "max_text_px", "min_text_px", ">="),
    ("localize", "reject_tight", "reject_distance", "<="),
    ("localize", "verify_jump", "max_jump", "<="),
    ("localize", "verify_jump_angle", "max_jump_angle", "<="),
)


def _cross_check(config: Config) -> None:
    for section, key, other, relation in _CROSS_CHECKS:
        table = getattr(config, section)
        value, bound = getattr(table, key), getattr(table, other)
        ok = value >= bound if relation == ">=" else value <= bound
        if not ok:
            word = "below" if relation == ">=" else "above"
            raise ConfigError(f"{section}.{key}: must not be {word} {section}.{other} ({number(bound)}), got {number(value)}")


def load_config(override: str | Path | None = None) -> Config:
    """The shipped defaults, with the keys of `override` (a TOML file) replacing them."""
    table = read_toml(DEFAULT_PATH)
    if override is None:
        return _checked(table)
    try:
        return _checked(merge(table, read_toml(Path(override)), ""))
    except ConfigError as exc:
        message = str(exc)
        if message.startswith("config file "):
            raise
        raise ConfigError(f"config file {override}: {message}") from None


def _checked(table: dict) -> Config:
    config = build(Config, table, "")
    _cross_check(config)
    return config


def replace(config: Config, section: str, **changes: Any) -> Config:
    """A copy of `config` with some keys of one section changed (for tests and flags).
    The ranges are not checked: tests may need a value no user file could give."""
    return dataclasses.replace(config, **{section: dataclasses.replace(getattr(config, section), **changes)})
