"""Localisation on maps/hospital_2019.json: how fast the fit and the alignment are, and how
well the alignment tracks a full-speed drive.

- global_fit from one scan in the start area (1 x 1 m, heading unknown) and on the whole map;
- align per tick;
- the tracking errors against ground truth of a drive out of the start room through its top
  door, along the corridor, down the hallway towards the box and the walking person, and
  back, at full speed (0.5 m/s per axis: 0.71 m/s on the diagonal legs, spinning at 1.2
  rad/s on the others) with 1 % odometry drift, aligning on every 50 ms tick.

`track_drive` is also what tests/test_localize.py runs.

    python benchmarks/localize.py [--repeats R] [--seeds S]
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import statistics
import time
from dataclasses import dataclass, field as dataclass_field
from pathlib import Path

import sys
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # benchmarks/timing.py, also when loaded by path
from timing import median_time  # noqa: E402

from emc.config import Config, load_config
from emc.geometry import Pose, wrap_angle
from emc.perceptor.localize import DistanceField, align, build_distance_field, global_fit, map_segments
from emc.perceptor.proximity import scan_points
from sim.world import parse_world

ROOT = Path(__file__).resolve().parent.parent
HOSPITAL = ROOT / "maps" / "hospital_2019.json"
TICK = 0.05  # s: the stack's 20 Hz

# (x, y, mode): drive to (x, y); "spin" turns at full rate all the way, "diagonal" holds the
# heading 45 deg off the direction of travel so both axes run at their 0.5 m/s cap.
ROUTE = (
    (5.5, 3.7, "spin"),       # across the start room
    (5.5, 5.45, "diagonal"),  # through the top door (door 4) into the corridor
    (4.0, 5.45, "spin"),      # along the corridor
    (3.95, 4.25, "diagonal"), # down the hallway towards the box, the person walking beside
    (3.95, 5.45, "spin"),     # back up
    (6.2, 5.45, "diagonal"),  # to the corridor's far end
    (5.5, 5.45, "spin"),
    (5.5, 3.3, "diagonal"),   # back through the door into the start room
)


def hospital_data(**scenario) -> dict:
    """The hospital world file as a dict, with scenario keys replaced."""
    data = json.loads(HOSPITAL.read_text())
    data["scenario"].update(copy.deepcopy(scenario))
    return data


def hospital_field(config: Config) -> tuple[DistanceField, np.ndarray]:
    """The distance field of the hospital map (what the robot is handed) and its start area."""
    gmap = parse_world(hospital_data(), str(HOSPITAL), "hospital").map
    return build_distance_field(map_segments(gmap), config.localize.resolution, config.localize.margin), \
        gmap.start_area


def _command(pose: Pose, target: tuple[float, float], mode: str, config: Config) -> tuple[float, float, float]:
    """Full speed towards target: the robot-frame velocity scaled until one axis is at its cap."""
    dx, dy = target[0] - pose.x, target[1] - pose.y
    c, s = math.cos(pose.a), math.sin(pose.a)
    vx, vy = c * dx + s * dy, -s * dx + c * dy
    scale = min(config.robot.max_vx / max(abs(vx), 1e-9), config.robot.max_vy / max(abs(vy), 1e-9))
    if mode == "spin":
        va = config.robot.max_va
    else:
        want = math.atan2(dy, dx) - math.pi / 4
        va = max(-config.robot.max_va, min(config.robot.max_va, 4.0 * float(wrap_angle(want - pose.a))))
    return vx * scale, vy * scale, va


@dataclass
class Track:
    """One tracked drive: per tick errors against ground truth, and what happened."""
    times: list[float] = dataclass_field(default_factory=list)
    position_errors: list[float] = dataclass_field(default_factory=list)
    heading_errors: list[float] = dataclass_field(default_factory=list)
    prediction_errors: list[float] = dataclass_field(default_factory=list)  # m, before align
    accepted: list[bool] = dataclass_field(default_factory=list)
    align_seconds: list[float] = dataclass_field(default_factory=list)
    speeds: list[float] = dataclass_field(default_factory=list)
    turn_rates: list[float] = dataclass_field(default_factory=list)
    fit_unique: bool = False
    fit_error: tuple[float, float] = (math.inf, math.inf)
    reason: str | None = None   # the simulator's end reason (None: the drive ended normally)
    finished: bool = False      # the whole route was driven

    def summary(self) -> dict:
        p, h = np.array(self.position_errors), np.array(self.heading_errors)
        return {"ticks": len(p), "mean_pos_m": float(p.mean()), "max_pos_m": float(p.max()),
                "mean_heading_rad": float(h.mean()), "max_heading_rad": float(h.max()),
                "accepted_share": float(np.mean(self.accepted)), "max_speed": max(self.speeds),
                "max_turn_rate": max(self.turn_rates)}


def track_drive(config: Config, seed: int = 0, field: DistanceField | None = None, route=ROUTE,
                steer_by_truth: bool = True, **scenario) -> Track:
    """Drive `route` at full speed in the hospital (scenario keys override the file's, e.g.
    odometry={"drift": 0.01}), fit once from the first scan in the start area, then
    align every tick from the prediction previous estimate ⊕ odometry delta.

    Steering follows the true pose when steer_by_truth (the drive then does not depend on
    what is measured), else the estimate."""
    from sim.simulator import Simulator

    world = parse_world(hospital_data(**scenario), str(HOSPITAL), "hospital")
    if field is None:
        field = build_distance_field(map_segments(world.map), config.localize.resolution, config.localize.margin)
    sim = Simulator(world, seed, realtime=False)
    track = Track()
    scan, odom = sim.read_laser_data(), sim.read_odometry_data()
    fit = global_fit(scan_points(scan), field, world.map.start_area, config.localize)
    truth = sim.true_pose()
    track.fit_unique = fit.unique
    track.fit_error = (math.hypot(fit.pose.x - truth.x, fit.pose.y - truth.y),
                       abs(float(wrap_angle(fit.pose.a - truth.a))))
    estimate, last_odom = fit.pose, Pose(odom.x, odom.y, odom.a)
    leg = 0
    previous_truth = truth
    while sim.ok() and leg < len(route):
        steer = sim.true_pose() if steer_by_truth else estimate
        x, y, mode = route[leg]
        if math.hypot(x - steer.x, y - steer.y) < 0.15:
            leg += 1
            continue
        sim.send_base_reference(*_command(steer, (x, y), mode, config))
        sim.clock.sleep_until(sim.time + TICK)
        odom = sim.read_odometry_data()
        if odom is not None:
            now = Pose(odom.x, odom.y, odom.a)
            estimate = estimate.compose(now.relative_to(last_odom))
            last_odom = now
        truth = sim.true_pose()
        track.prediction_errors.append(math.hypot(estimate.x - truth.x, estimate.y - truth.y))
        scan = sim.read_laser_data()
        if scan is not None:
            t0 = time.perf_counter()
            estimate, _, ok, *_ = align(scan_points(scan), field, estimate, config.localize)
            track.align_seconds.append(time.perf_counter() - t0)
            track.accepted.append(ok)
        track.times.append(sim.time)
        track.position_errors.append(math.hypot(estimate.x - truth.x, estimate.y - truth.y))
        track.heading_errors.append(abs(float(wrap_angle(estimate.a - truth.a))))
        track.speeds.append(math.hypot(truth.x - previous_truth.x, truth.y - previous_truth.y) / TICK)
        track.turn_rates.append(abs(float(wrap_angle(truth.a - previous_truth.a))) / TICK)
        previous_truth = truth
    sim.send_base_reference(0.0, 0.0, 0.0)
    track.reason = sim.reason
    track.finished = leg >= len(route)
    return track


_median = median_time


def first_scan_points(config: Config, start: Pose, seed: int = 0, **scenario) -> tuple[np.ndarray, Pose]:
    """Robot-frame points of the first scan of a simulator started at `start`, and its true pose."""
    from sim.simulator import Simulator
    data = hospital_data(start={"x": start.x, "y": start.y, "a": start.a}, **scenario)
    sim = Simulator(parse_world(data, str(HOSPITAL), "hospital"), seed, realtime=False)
    return scan_points(sim.read_laser_data()), sim.true_pose()


def _print_fit(label: str, seconds: float, target: str, fit, truth: Pose) -> None:
    pos = math.hypot(fit.pose.x - truth.x, fit.pose.y - truth.y)
    heading = abs(float(wrap_angle(fit.pose.a - truth.a)))
    print(f"{label:<36} median {seconds * 1000:7.1f} ms  (target {target}); error {pos * 100:.2f} cm / "
          f"{math.degrees(heading):.2f} deg, unique {fit.unique}, score {fit.score:.4f} vs runner-up "
          f"{fit.runner_up_score:.4f}")


def _print_track(label: str, track: Track) -> None:
    s = track.summary()
    print(f"  {label}: {s['ticks']} ticks, position mean {s['mean_pos_m'] * 100:.2f} cm max "
          f"{s['max_pos_m'] * 100:.2f} cm, heading mean {math.degrees(s['mean_heading_rad']):.3f} deg max "
          f"{math.degrees(s['max_heading_rad']):.3f} deg, accepted {s['accepted_share'] * 100:.0f} %, "
          f"top speed {s['max_speed']:.2f} m/s, top turn {s['max_turn_rate']:.2f} rad/s"
          + ("" if track.finished and track.reason is None else f"  [ended: {track.reason}]"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20, help="timed calls of each global fit")
    parser.add_argument("--seeds", type=int, default=3, help="tracked drives (seeds 0..S-1)")
    args = parser.parse_args()
    config = load_config()
    cfg = config.localize
    t0 = time.perf_counter()
    field, area = hospital_field(config)
    print(f"distance field {field.distance.shape[1]} x {field.distance.shape[0]} cells at "
          f"{field.resolution * 100:g} cm: built in {(time.perf_counter() - t0) * 1000:.1f} ms")

    start_pts, start_truth = first_scan_points(config, Pose(5.1, 2.4, 2.5))
    hall_pts, hall_truth = first_scan_points(config, Pose(3.6, 1.5, 1.57))
    global_fit(hall_pts, field, None, cfg)  # the field's regions are cached on first use
    fit_start = _median(lambda: global_fit(start_pts, field, area, cfg), args.repeats)
    fit_whole = _median(lambda: global_fit(hall_pts, field, None, cfg), max(5, args.repeats // 4))
    _print_fit("global_fit, start area (1 x 1 m):", fit_start, "<= 300 ms",
               global_fit(start_pts, field, area, cfg), start_truth)
    _print_fit("global_fit, whole map (hallway):", fit_whole, "<= 3 s",
               global_fit(hall_pts, field, None, cfg), hall_truth)

    tracks = [track_drive(config, seed, field, odometry={"drift": 0.01}) for seed in range(args.seeds)]
    align_all = [s for t in tracks for s in t.align_seconds]
    print(f"align per tick (1000 beams):         median {statistics.median(align_all) * 1000:7.3f} ms  "
          f"(max {max(align_all) * 1000:.2f} ms over {len(align_all)} ticks)")
    off = Pose(start_truth.x + 0.2, start_truth.y - 0.15, start_truth.a + 0.1)
    recover = _median(lambda: align(start_pts, field, off, cfg), args.repeats)
    print(f"align after an odometry jump:        median {recover * 1000:7.3f} ms  "
          f"(0.25 m / 5.7 deg off: a large correction is verified by searching every plausible one)")
    print("full-speed drive, drift 0.01 (bounds: mean <= 3 cm / 1 deg, max <= 8 cm / 3 deg):")
    for seed, track in enumerate(tracks):
        _print_track(f"seed {seed}", track)
    for label, faults in (("10 % invalid beams", {"laser_invalid": 0.1}),
                          ("odometry jump at 4 s", {"odometry_jump": [{"t": 4.0, "dx": 0.2, "dy": -0.15, "da": 0.1}]}),
                          ("odometry jump at 9.5 s", {"odometry_jump": [{"t": 9.5, "dx": 0.2, "dy": -0.15,
                                                                          "da": 0.1}]})):
        _print_track(f"seed 0, {label}", track_drive(config, 0, field, odometry={"drift": 0.01}, faults=faults))


if __name__ == "__main__":
    main()
