"""The machinery of a typed TOML configuration (emc/config.py declares the sections): a range
on every dataclass field (`rng`), reading TOML, merging a user's file over the defaults, and
building the dataclasses with every key checked against its type and range; errors are
`ConfigError`s naming the key."""
from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any, get_type_hints


class ConfigError(ValueError):
    """A configuration file that cannot be used; the message names the key."""


@dataclass(frozen=True)
class Range:
    """lo .. hi, each end closed (included) unless marked open."""
    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False

    def __contains__(self, value: float) -> bool:
        # written so that NaN is outside every range
        above = value > self.lo if self.lo_open else value >= self.lo
        below = value < self.hi if self.hi_open else value <= self.hi
        return bool(above and below)

    def __str__(self) -> str:
        return f"{'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}"


def rng(lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False) -> Any:
    """A dataclass field (no default: config.toml gives it) whose value must lie in lo .. hi."""
    if not lo <= hi:
        raise ValueError(f"rng: empty range {lo} .. {hi}")
    return field(metadata={"range": Range(lo, hi, lo_open, hi_open)})


def field_range(f: dataclasses.Field) -> Range | None:
    """The range a config field was declared with (None: it has none)."""
    return f.metadata.get("range")


def _coerce(value: Any, kind: type, where: str) -> Any:
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    if kind is int:
        if isinstance(value, int):
            return value
        if not value.is_integer():
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return int(value)
    try:
        return float(value)
    except OverflowError:  # an integer beyond any float: outside every range
        raise ConfigError(f"{where}: must be a number below 1e308, got {value!r}") from None


def number(value: float) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return str(value) if abs(value) < 10 ** 16 else f"{Decimal(value):.6g}"  # a huge integer in short


def _key(where: str, name: str) -> str:
    return f"{where}.{name}" if where else name


def build(cls: type, table: dict, where: str) -> Any:
    hints = get_type_hints(cls)
    fields = dataclasses.fields(cls)
    names = {f.name for f in fields}
    for key in table:
        if key not in names:
            raise ConfigError(f"{_key(where, key)}: unknown key (known: {', '.join(sorted(names))})")
    values = {}
    for f in fields:
        key = _key(where, f.name)
        if f.name not in table:
            raise ConfigError(f"{key}: missing")
        kind = hints[f.name]
        if dataclasses.is_dataclass(kind):
            if not isinstance(table[f.name], dict):
                raise ConfigError(f"{key}: expected a table")
            values[f.name] = build(kind, table[f.name], key)
            continue
        value = _coerce(table[f.name], kind, key)
        if kind is not bool:
            allowed = field_range(f)
            if allowed is None:
                raise TypeError(f"{cls.__name__}.{f.name}: declared without a range (use rng(lo, hi))")
            if value not in allowed:
                raise ConfigError(f"{key}: must be in {allowed}, got {number(value)}")
        values[f.name] = value
    return cls(**values)


def merge(base: dict, override: dict, where: str) -> dict:
    merged = dict(base)
    for key, value in override.items():
        if key not in base:
            raise ConfigError(f"{where}{key}: unknown key (known: {', '.join(sorted(base))})")
        if isinstance(base[key], dict):
            if not isinstance(value, dict):
                raise ConfigError(f"{where}{key}: expected a table")
            merged[key] = merge(base[key], value, f"{where}{key}.")
        else:
            merged[key] = value
    return merged


def read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ConfigError(f"config file {path}: not found") from None
    except IsADirectoryError:
        raise ConfigError(f"config file {path}: is a folder") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {path}: not valid TOML: {exc}") from None
