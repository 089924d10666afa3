"""Init position and locate: odometry relative to the pose at start-up.

PICO's odometry reports the distance driven since power-on, so the first reading of a
run is the origin of the robot's own frame (the zero frame); every later pose is the
odometry seen from there.
"""
from __future__ import annotations

from emc.geometry import Pose
from emc.io import OdometryData


def odometry_pose(reading: OdometryData) -> Pose:
    return Pose(reading.x, reading.y, reading.a)


def locate(reading: OdometryData, zero: Pose) -> Pose:
    """The robot's pose in the zero frame."""
    return odometry_pose(reading).relative_to(zero)
