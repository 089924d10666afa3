"""The README stays true: its world file to copy is the shipped one and is won, the picture it
shows exists, its console scripts resolve, and every `maps/` or `docs/` path it names exists."""
from __future__ import annotations

import importlib
import json
import re
import tomllib
from pathlib import Path

from emc.app import run_trial
from emc.config import load_config
from sim.world import load_world

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_the_world_to_copy_is_the_shipped_example_and_it_is_won():
    block = README.split("### Your own world", 1)[1].split("```json\n", 1)[1].split("```", 1)[0]
    shipped = ROOT / "maps" / "example_hospital.json"
    assert json.loads(block) == json.loads(shipped.read_text())
    assert len(block.strip().splitlines()) <= 20
    trial = run_trial("hospital", load_world(shipped, "hospital"), 0, load_config(), [0, 1])
    assert trial.report["success"] is True and trial.report["collisions"] == 0


def test_the_picture_and_every_path_the_readme_names_exist():
    for path in sorted(set(re.findall(r"\b((?:maps|docs|benchmarks|emc|sim|tests)/[\w./-]+\.(?:json|png|py|md|yaml))", README))):
        assert (ROOT / path).exists(), path
    assert "docs/images/hospital_run.png" in README


def test_the_console_scripts_resolve():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert {"emc-hospital", "emc-escape", "emc-campaign"} <= set(scripts)
    for name, target in scripts.items():
        module, _, function = target.partition(":")
        assert callable(getattr(importlib.import_module(module), function)), name
        assert name in README
