"""The README's pictures, made from real runs so that they stay true:

    python docs/make_pictures.py

writes docs/images/hospital_run.png (the end of `python -m emc.hospital 0 1 3`, seed 0) and
docs/images/escape_run.png (the end of `python -m emc.escape`, seed 0). Run it again after a
change to the stack or to the drawing, and commit the pictures with the change.
"""
from __future__ import annotations

import sys
from pathlib import Path

from emc.app import run_trial
from emc.config import load_config
from sim.world import load_world

ROOT = Path(__file__).resolve().parent.parent
IMAGES = ROOT / "docs" / "images"
RUNS = (("hospital", "hospital_2019.json", [0, 1, 3], "hospital_run.png"),
        ("escape", "escape_2019.json", [], "escape_run.png"))


def main() -> int:
    IMAGES.mkdir(parents=True, exist_ok=True)
    config = load_config()
    for challenge, world_file, cabinets, picture in RUNS:
        world = load_world(ROOT / "maps" / world_file, challenge)
        trial = run_trial(challenge, world, 0, config, cabinets, end_png=IMAGES / picture)
        verdict = "won" if trial.report["success"] else f"LOST ({trial.report['reason']})"
        print(f"{IMAGES / picture}: {challenge} {verdict} in {trial.report['sim_time_s']:.1f} s")
        if not trial.report["success"]:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
