"""Which blocks make up the stack for each challenge, in the order the loop calls them:
perceptor → path planner → drive controller → task manager."""
from __future__ import annotations

from emc.config import Config
from emc.drive.drive_controller import DriveController
from emc.perceptor.perceptor import Perceptor
from emc.planner.path_planner import PathPlanner
from emc.tasks.escape import EscapeTaskManager


def build_blocks(challenge: str, config: Config) -> list:
    if challenge == "escape":
        return [Perceptor(config), PathPlanner(config.escape), DriveController(config.drive, config.robot),
                EscapeTaskManager(config.escape)]
    # the hospital's planner and task manager arrive with their issue: until then the
    # perceptor runs alone (init position, locate, close proximity) and the robot stands still
    return [Perceptor(config)]
