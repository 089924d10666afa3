"""Which blocks make up the stack for each challenge, in the order the loop calls them:
perceptor → path planner → drive controller → task manager."""
from __future__ import annotations

from emc.config import Config
from emc.perceptor.perceptor import Perceptor


def build_blocks(challenge: str, config: Config) -> list:
    """The task blocks arrive with the escape and hospital issues; until then only the
    perceptor runs (init position, locate, close proximity) and the robot stands still."""
    return [Perceptor(config.perceptor)]
