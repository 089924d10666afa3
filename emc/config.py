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


@dataclass(frozen=True)
class SimConfig:
    physics_dt: float
    max_acc_xy: float
    max_acc_a: float
    laser_rate_hz: float
    odometry_rate_hz: float
    odometry_offset_range: float
    standstill_speed: float
    standstill_turn: float
    person_pause_distance: float
    realtime: bool


@dataclass(frozen=True)
class VizConfig:
    pixels_per_metre: int
    margin_px: int
    record_fps: float


@dataclass(frozen=True)
class Config:
    loop: LoopConfig
    robot: RobotConfig
    perceptor: PerceptorConfig
    sim: SimConfig
    viz: VizConfig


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
    return config


def _check_ranges(config: Config) -> None:
    positive = {
        "loop.rate_hz": config.loop.rate_hz,
        "robot.max_vx": config.robot.max_vx,
        "robot.max_vy": config.robot.max_vy,
        "robot.max_va": config.robot.max_va,
        "perceptor.proximity_radius": config.perceptor.proximity_radius,
        "sim.physics_dt": config.sim.physics_dt,
        "sim.max_acc_xy": config.sim.max_acc_xy,
        "sim.max_acc_a": config.sim.max_acc_a,
        "sim.laser_rate_hz": config.sim.laser_rate_hz,
        "sim.odometry_rate_hz": config.sim.odometry_rate_hz,
        "viz.pixels_per_metre": config.viz.pixels_per_metre,
        "viz.record_fps": config.viz.record_fps,
    }
    for key, value in positive.items():
        if not value > 0:
            raise ConfigError(f"{key}: must be positive, got {value}")


def replace(config: Config, section: str, **changes: Any) -> Config:
    """A copy of `config` with some keys of one section changed (for tests and flags)."""
    return dataclasses.replace(config, **{section: dataclasses.replace(getattr(config, section), **changes)})
