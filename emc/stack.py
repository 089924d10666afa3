"""Which blocks make up the stack for each challenge, in the order the loop calls them:
perceptor → path planner → drive controller → task manager."""
from __future__ import annotations

from emc.config import Config
from emc.drive.drive_controller import DriveController
from emc.perceptor.perceptor import Perceptor
from emc.planner.path_planner import PathPlanner
from emc.tasks.escape import EscapeTaskManager
from emc.tasks.hospital import HospitalTaskManager


def build_blocks(challenge: str, config: Config) -> list:
    perceptor = Perceptor(config)
    if challenge == "escape":
        task = EscapeTaskManager(config.escape)
    else:
        task = HospitalTaskManager(config.hospital)
    return [perceptor, PathPlanner(config), DriveController(config.drive, config.robot), task]
