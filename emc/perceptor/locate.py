"""Init position and locate: odometry relative to the pose at start-up.

PICO's odometry reports the distance driven since power-on, so the first reading of a
run is the origin of the robot's own frame (the zero frame); every later pose is the
odometry seen from there. An odometry jump (a reading further from the last one than the
base can move in between) is not believed: the zero frame absorbs it.
"""
from __future__ import annotations

import math

from emc.geometry import Pose, wrap_angle
from emc.io import OdometryData


def odometry_pose(reading: OdometryData) -> Pose:
    return Pose(reading.x, reading.y, reading.a)


def locate(reading: OdometryData, zero: Pose) -> Pose:
    """The robot's pose in the zero frame."""
    return odometry_pose(reading).relative_to(zero)


def is_odometry_jump(previous: OdometryData, reading: OdometryData, max_speed: float, max_turn: float,
                     slack: float, slack_turn: float) -> bool:
    """Whether `reading` moved further from `previous` than the base can in the time between
    them (its speed caps, plus slack for noise and wheel slip): a glitch of the odometry
    (a reset, a wrapped counter, a bad packet), not a motion of the robot."""
    dt = max(reading.timestamp - previous.timestamp, 0.0)
    step = odometry_pose(reading).relative_to(odometry_pose(previous))
    return (math.hypot(step.x, step.y) > max_speed * dt + slack
            or abs(float(wrap_angle(step.a))) > max_turn * dt + slack_turn)


def rebased_zero(zero: Pose, previous: OdometryData, reading: OdometryData, motion: Pose) -> Pose:
    """The zero frame in which `reading` lies `motion` (robot frame) on from where `previous`
    was: an odometry jump is absorbed into the frame, so the robot's pose, its local map
    and its fit on the global map all carry on as if the jump had not happened."""
    return odometry_pose(reading).compose(motion.inverse()).compose(odometry_pose(previous).inverse()).compose(zero)
