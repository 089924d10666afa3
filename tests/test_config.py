"""The one typed configuration: shipped values, partial overrides, and errors that name the key."""
from __future__ import annotations

import dataclasses

import pytest

from emc.config import Config, ConfigError, load_config, replace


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


@pytest.mark.parametrize("text,key", [("[loop]\nrate_hz = 0.0\n", "loop.rate_hz"),
                                      ("[robot]\nmax_vx = 0.0\n", "robot.max_vx"),
                                      ("[hospital]\ntrail_spacing = 0.0\n", "hospital.trail_spacing"),
                                      ("[perceptor]\nmemory_depth = -0.1\n", "perceptor.memory_depth"),
                                      ("[perceptor]\nsurroundings_radius = 0.5\n",
                                       "perceptor.surroundings_radius")])
def test_a_non_positive_rate_or_step_is_named(tmp_path, text, key):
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


