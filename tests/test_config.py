"""The one typed configuration: shipped values, partial overrides, and errors that name the key."""
from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path
from typing import get_type_hints

import pytest

from emc.config import _CROSS_CHECKS, Config, ConfigError, field_range, load_config, replace

ROOT = Path(__file__).resolve().parent.parent


def _sections():
    """(section name, its dataclass) of every section of Config."""
    hints = get_type_hints(Config)
    return [(f.name, hints[f.name]) for f in dataclasses.fields(Config)]


def _keys():
    """(section, key, type, Range) of every key of every section, by introspection."""
    out = []
    for section, cls in _sections():
        hints = get_type_hints(cls)
        for f in dataclasses.fields(cls):
            out.append((section, f.name, hints[f.name], field_range(f)))
    return out


KEYS = _keys()


def _outside(kind, r, side):
    """A value just outside the range r on one side (lo or hi)."""
    if side == "lo":
        if r.lo_open:
            return r.lo
        return r.lo - 1 if kind is int else math.nextafter(r.lo, -math.inf)
    if r.hi_open:
        return r.hi
    return r.hi + 1 if kind is int else math.nextafter(r.hi, math.inf)


def _toml_value(value) -> str:
    return repr(int(value)) if isinstance(value, int) else repr(float(value))


def _write(tmp_path, text: str):
    path = tmp_path / "override.toml"
    path.write_text(text)
    return path


def test_shipped_values():
    c = load_config()
    assert isinstance(c, Config)
    assert c.loop.rate_hz == 20.0 and isinstance(c.loop.rate_hz, float)
    assert c.robot.max_vx == 0.5 and c.robot.max_vy == 0.5 and c.robot.max_va == 1.2
    assert not hasattr(c, "sim")  # the simulator's settings are its own (sim/settings.py)
    assert c.viz.pixels_per_metre == 80 and isinstance(c.viz.pixels_per_metre, int)


def test_an_override_changes_one_key_only(tmp_path):
    base = dataclasses.asdict(load_config())
    c = load_config(_write(tmp_path, "[robot]\nmax_vx = 0.3\n"))
    assert c.robot.max_vx == 0.3
    changed = dataclasses.asdict(c)
    assert changed["robot"].pop("max_vx") == 0.3
    base["robot"].pop("max_vx")
    assert changed == base


def test_an_integer_is_accepted_for_a_float(tmp_path):
    c = load_config(_write(tmp_path, "[loop]\nrate_hz = 10\n"))
    assert c.loop.rate_hz == 10.0 and isinstance(c.loop.rate_hz, float)


def test_an_empty_override_is_the_default(tmp_path):
    assert load_config(_write(tmp_path, "")) == load_config()


@pytest.mark.parametrize("text,names", [
    ("[loop]\nrate = 10.0\n", ["loop", "rate", "unknown"]),
    ("[robot]\nmax_vz = 1.0\n", ["robot", "max_vz", "unknown"]),
    ("[lopp]\nrate_hz = 10.0\n", ["lopp", "unknown"]),
    ("rate_hz = 10.0\n", ["rate_hz", "unknown"]),
])
def test_an_unknown_key_or_section_is_named(tmp_path, text, names):
    with pytest.raises(ConfigError) as err:
        load_config(_write(tmp_path, text))
    for name in names:
        assert name in str(err.value)


@pytest.mark.parametrize("text,key", [
    ('[loop]\nrate_hz = "fast"\n', "loop.rate_hz"),
    ("[robot]\nmax_va = true\n", "robot.max_va"),
    ('[perceptor]\nalign_every = "2"\n', "perceptor.align_every"),
    ("[viz]\npixels_per_metre = 80.5\n", "viz.pixels_per_metre"),
    ("[loop]\nrate_hz = [20.0]\n", "loop.rate_hz"),
    ("robot = 3\n", "robot"),
])
def test_a_wrong_type_is_named(tmp_path, text, key):
    with pytest.raises(ConfigError) as err:
        load_config(_write(tmp_path, text))
    assert key in str(err.value)


def test_a_missing_or_broken_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match="TOML"):
        load_config(_write(tmp_path, "[loop\nrate_hz = 1\n"))


def test_the_error_names_the_override_file(tmp_path):
    path = _write(tmp_path, "[loop]\nrate = 1.0\n")
    with pytest.raises(ConfigError) as err:
        load_config(path)
    assert str(path) in str(err.value)


def test_replace_changes_one_key_of_one_section():
    c = load_config()
    d = replace(c, "robot", max_vx=0.2)
    assert d.robot.max_vx == 0.2 and d.robot.max_vy == c.robot.max_vy
    assert d.loop == c.loop and d.viz == c.viz
    assert c.robot.max_vx == 0.5  # the original is untouched
    with pytest.raises(TypeError):
        replace(c, "robot", max_vz=1.0)


def test_config_is_immutable():
    c = load_config()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.loop.rate_hz = 5.0  # type: ignore[misc]




# ------------------------------------------------------------------------------------ ranges

def test_every_key_of_every_section_has_a_range():
    missing = [f"{s}.{k}" for s, k, kind, r in KEYS if kind is not bool and r is None]
    assert not missing, f"keys declared without a range (use rng(lo, hi)): {missing}"
    assert len(KEYS) > 100  # every section was walked


def test_every_section_of_the_toml_is_a_section_of_config():
    import tomllib
    from emc.config import DEFAULT_PATH
    table = tomllib.loads(DEFAULT_PATH.read_text())
    assert sorted(table) == sorted(s for s, _ in _sections())
    for section, cls in _sections():
        assert sorted(table[section]) == sorted(f.name for f in dataclasses.fields(cls)), section


def test_the_shipped_config_lies_inside_every_range():
    c = load_config()
    for section, key, kind, r in KEYS:
        value = getattr(getattr(c, section), key)
        assert isinstance(value, kind), f"{section}.{key}"
        assert value in r, f"{section}.{key} = {value} not in {r}"


@pytest.mark.parametrize("section,key,kind,r,side", [
    pytest.param(s, k, kind, r, side, id=f"{s}.{k}-{side}") for s, k, kind, r in KEYS for side in ("lo", "hi")])
def test_a_value_just_outside_its_range_is_refused_naming_the_key(tmp_path, section, key, kind, r, side):
    value = _outside(kind, r, side)
    path = _write(tmp_path, f"[{section}]\n{key} = {_toml_value(value)}\n")
    with pytest.raises(ConfigError) as err:
        load_config(path)
    message = str(err.value)
    assert f"{section}.{key}: must be in {r}, got" in message
    assert str(path) in message
    assert "\n" not in message


@pytest.mark.parametrize("section,key", [
    pytest.param(s, k, id=f"{s}.{k}") for s, k, kind, r in KEYS if kind is float])
def test_nan_and_infinity_are_refused_for_every_float_key(tmp_path, section, key):
    for text in ("nan", "inf", "-inf"):
        with pytest.raises(ConfigError, match=f"{section}.{key}: must be in"):
            load_config(_write(tmp_path, f"[{section}]\n{key} = {text}\n"))


@pytest.mark.parametrize("section,key", [
    pytest.param(s, k, id=f"{s}.{k}") for s, k, kind, r in KEYS if kind is int])
def test_an_integer_key_given_a_fraction_is_refused(tmp_path, section, key):
    with pytest.raises(ConfigError) as err:
        load_config(_write(tmp_path, f"[{section}]\n{key} = 2.5\n"))
    assert f"{section}.{key}: expected an integer, got 2.5" in str(err.value)


def test_an_integer_key_accepts_a_whole_float(tmp_path):
    c = load_config(_write(tmp_path, "[scan]\nmin_points = 9.0\n"))
    assert c.scan.min_points == 9 and isinstance(c.scan.min_points, int)


def test_a_huge_integer_is_refused_not_overflowing(tmp_path):
    for text in ("[scan]\nmin_points = 9223372036854775807\n", "[loop]\nrate_hz = 9223372036854775807\n",
                 "[scan]\nmin_points = 1e300\n"):
        with pytest.raises(ConfigError, match="must be in"):
            load_config(_write(tmp_path, text))


def test_the_range_message_reads_like_the_range(tmp_path):
    with pytest.raises(ConfigError) as err:
        load_config(_write(tmp_path, "[roadmap]\nclearance = -1\n"))
    assert str(err.value).endswith("roadmap.clearance: must be in (0, 2], got -1")
    with pytest.raises(ConfigError) as err:
        load_config(_write(tmp_path, "[localize]\nresolution = 0\n"))
    assert "localize.resolution: must be in [0.002, 0.2], got 0" in str(err.value)


def test_the_ends_of_each_closed_range_are_accepted(tmp_path):
    # both ends of every closed range at once, section by section (cross checks aside)
    crossed = {(s, k) for s, k, o, _ in _CROSS_CHECKS} | {(s, o) for s, k, o, _ in _CROSS_CHECKS}
    for side in ("lo", "hi"):
        lines: dict[str, list[str]] = {}
        for section, key, kind, r in KEYS:
            if (section, key) in crossed or (r.lo_open if side == "lo" else r.hi_open):
                continue
            value = r.lo if side == "lo" else r.hi
            lines.setdefault(section, []).append(f"{key} = {_toml_value(kind(value))}")
        text = "".join(f"[{s}]\n" + "\n".join(v) + "\n" for s, v in lines.items())
        load_config(_write(tmp_path, text))


@pytest.mark.parametrize("section,key,other,relation", _CROSS_CHECKS,
                         ids=[f"{s}.{k}" for s, k, _, _ in _CROSS_CHECKS])
def test_a_key_on_the_wrong_side_of_its_partner_is_named(tmp_path, section, key, other, relation):
    base = getattr(load_config(), section)
    bound = getattr(base, other)
    value = bound * 0.5 if relation == ">=" else bound * 1.5
    r = {k: rr for s, k, _, rr in KEYS if s == section}[key]
    assert value in r  # refused for the partner, not for its own range
    with pytest.raises(ConfigError) as err:
        load_config(_write(tmp_path, f"[{section}]\n{key} = {value!r}\n"))
    assert f"{section}.{key}: must not be" in str(err.value) and f"{section}.{other}" in str(err.value)
    load_config(_write(tmp_path, f"[{section}]\n{key} = {bound!r}\n"))  # equal is fine


def test_the_cli_refuses_a_config_out_of_range_with_one_line(tmp_path):
    bad = tmp_path / "BAD.toml"
    bad.write_text("[roadmap]\nclearance = -1\n")
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "emc.hospital", "0", "1", "3", "--config", str(bad),
                           "--out", str(out), "--quiet"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0] == f"error: config file {bad}: roadmap.clearance: must be in (0, 2], got -1"
    assert not (out / "hospital_report.json").exists()


def test_the_cli_refuses_a_config_breaking_a_cross_check_with_one_line(tmp_path, capsys):
    from emc import hospital
    bad = tmp_path / "BAD.toml"
    bad.write_text("[perceptor]\nproximity_radius = 2.0\n")
    assert hospital.main(["0", "1", "3", "--config", str(bad), "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "perceptor.surroundings_radius" in err[0] and "proximity_radius" in err[0]
