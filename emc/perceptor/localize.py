"""Localisation on the global map: where the robot is (fit), and where it stays (align).

The 2019 perceptor fitted the global map by pairing wall lines of the local map with wall
lines of the map, and aligned it every tick by averaging the offsets of lines "on top of"
each other. Both needed walls extracted first: the first fit failed until the robot had
turned far enough to see enough walls, and the alignment only held while the robot drove
slowly. Here both work on the raw laser points against a distance field of the map:

- `build_distance_field`: the distance from every grid node to the nearest wall or cabinet
  edge (rasterised, `cv2.distanceTransform`, exact within a band around the walls).
- `global_fit`: an exhaustive search over position and heading (every 5 cm and 2 degrees of
  the area where the robot may be) scoring the mean *truncated* distance of ~120 points, so
  boxes and people cost a constant instead of dragging the answer; the best local minima
  are refined and compared, a point the map says cannot be seen from a pose (its beam
  crosses a wall first) counting against that pose. The answer is `unique` only if no
  clearly different pose scores nearly as well: a symmetric room is reported as
  ambiguous, never guessed.
- `refine`: robust Gauss-Newton (Levenberg-Marquardt damped) on the distance field; points
  far from the map at the estimate (clutter, people, shut doors) get no weight, Huber
  weights the rest, and a point on the far face of a thick wall (which its beam could not
  reach) is matched to the near face.
- `align`: per tick, `refine` from the odometry prediction with a few iterations; a large
  correction is checked by searching every plausible one, and a result with too few
  inliers, an implausible correction or an ambiguous search keeps the prediction.

Everything is a pure function of numpy arrays and `Pose`; the perceptor owns the state.
The field lives in `distance_field.py` (which caches, per DistanceField object, which of its
nodes are wall material and which are inside the map), `refine` in `refine.py`, the global
fit in `global_fit.py`; `align` here, and every public name is importable from here.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from emc.config import LocalizeConfig
from emc.geometry import Pose, wrap_angle
from emc.perceptor.distance_field import OUTSIDE, DistanceField, build_distance_field, map_segments
from emc.perceptor.global_fit import FitResult, _fit, global_fit, pose_score
from emc.perceptor.refine import refine

# localisation's public names, each from the module that holds it
__all__ = ["OUTSIDE", "Alignment", "DistanceField", "FitResult", "align", "build_distance_field", "global_fit",
           "map_segments", "refine"]


def _plausible(pose: Pose, predicted: Pose, config: LocalizeConfig) -> bool:
    return (math.hypot(pose.x - predicted.x, pose.y - predicted.y) <= config.max_jump
            and abs(float(wrap_angle(pose.a - predicted.a))) <= config.max_jump_angle)


class Alignment(NamedTuple):
    pose: Pose
    inliers: float      # share of the points on the map
    accepted: bool      # the pose is a measured one (else it is the prediction)
    searched: bool      # the cheap refinement was not enough: the correction was searched for
    consistent: bool = False  # the scan agrees with the prediction (at least `confirm_inliers` of it on
                              # the map there), if too weakly to correct it: clutter, not being lost


def align(points: np.ndarray, field: DistanceField, predicted: Pose, config: LocalizeConfig,
          search_when_unclear: bool = True) -> Alignment:
    """One tick of tracking from the odometry-predicted pose.

    `refine` from the prediction with `align_iterations` steps; accepted when at least
    `min_inliers` of the points are on the map and the correction is small (within
    `verify_jump` and `verify_jump_angle`: a tick's odometry error at full speed is a few
    mm and below a degree). Otherwise (an odometry jump, a scan mostly of clutter) a larger
    correction may be a wrong local minimum, so every plausible correction is searched:
    the exhaustive search of `global_fit` over positions within `max_jump` and headings
    within `max_jump_angle` of the prediction, taken only if it is unique there and scores
    better than the prediction by `search_margin`. If it is not, the pose is the prediction:
    one bad scan never throws the estimate off. With
    `search_when_unclear` False (the odometry has hardly moved since the last good alignment),
    a scan with too few points on the map (a person filling the view) keeps the prediction
    without searching; a scan that fits well with a large correction is still searched.
    A scan not taken whose refinement stays near the prediction with at least
    `confirm_inliers` of its points on the map is `consistent`: boxes and people fill the
    view, and what is left of the map lies where the odometry says."""
    pose, share, _ = refine(points, field, predicted, config, config.align_iterations)
    near = (math.hypot(pose.x - predicted.x, pose.y - predicted.y) <= config.verify_jump
            and abs(float(wrap_angle(pose.a - predicted.a))) <= config.verify_jump_angle)
    if share >= config.min_inliers and near:
        return Alignment(pose, share, True, False, True)
    consistent = near and share >= config.confirm_inliers
    if share < config.min_inliers and not search_when_unclear:
        return Alignment(predicted, share, False, False, consistent)
    r = config.max_jump
    window = np.array([[predicted.x - r, predicted.y - r], [predicted.x + r, predicted.y - r],
                       [predicted.x + r, predicted.y + r], [predicted.x - r, predicted.y + r]])
    fit = _fit(points, field, window, config, headings=(predicted.a, config.max_jump_angle))
    # the search's answer must also explain the scan clearly better than the prediction: unique
    # says no other pose in the window does as well, not that the odometry was wrong (campaign
    # h2019-00169: beside a box the best in the window lay 0.33 m off and scored worse than the
    # prediction, and the searches walked the estimate 41.5 cm away)
    if (fit.unique and _plausible(fit.pose, predicted, config)
            and pose_score(points, field, predicted, config) - fit.score >= config.search_margin):
        return Alignment(fit.pose, fit.inliers, True, True, True)
    return Alignment(predicted, share, False, True, consistent)
