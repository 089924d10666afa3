"""Does the perceptor see the same walls scan after scan on real data, and what is the
real laser like? Measured on a recording of a standing PICO (by default the shared 243
scans of 2019-05-07), so that any spread is the laser's and the perceptor's, not motion.

Walls: every scan goes through the escape perceptor (emc.replay.play); each scan's
fitted walls are matched to the first scan's (same line: angles within the merge's
`max_angle`, or its allowance for a short wall, midpoint within its `max_offset` of the reference's line, overlapping along
it: the perceptor's own notion of one wall). For each reference wall: in how many scans
it was found, in how many it came in more than one piece (its extent is then the
pieces' union, its line the longest piece's), and the spread over those scans (std, and the largest deviation from the
mean) of its two endpoints (mm), of its line's offset from the robot (mm) and of its
angle (degrees).

The laser: stamp spacing and rate, per-beam range noise, invalid readings and mixed
pixels, by emc.replay.scan_stats (the simulator team cites those functions).

    python benchmarks/replay_stability.py [RECORDING]
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emc.config import Config, MergeConfig, load_config
from emc.perceptor.types import Wall
from emc.replay import play
from emc.replay import scan_stats
from emc.replay.recording import RecordingError, load

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_RECORDING = ROOT / "maps" / "reference" / "pico_real_scans_2019-05-07.npz"
MM = 1000.0


@dataclass(frozen=True)
class Line:
    """A wall as its endpoints (in beam order) and its infinite line in normal form:
    offset = the distance of the line from the robot, normal = the angle of its normal."""
    start: np.ndarray
    end: np.ndarray
    offset: float
    normal: float

    @staticmethod
    def of(wall: Wall) -> "Line":
        d = wall.direction
        n = np.array((-d[1], d[0]))
        rho = float(np.dot(n, wall.start))
        if rho < 0:
            n, rho = -n, -rho
        return Line(np.array(wall.start, float), np.array(wall.end, float), rho, math.atan2(n[1], n[0]))


def pieces(reference: Line, walls: list[Wall], cfg: MergeConfig) -> list[Wall]:
    """The walls of `walls` on the reference's line (see the module's docstring): split and
    merge may cut a wall that is not quite straight in two, at a point that varies by scan."""
    u = (reference.end - reference.start) / max(float(np.hypot(*(reference.end - reference.start))), 1e-12)
    n = np.array((-u[1], u[0]))
    length = float(np.dot(reference.end - reference.start, u))
    found = []
    for wall in walls:
        d = wall.direction
        short = min(length, wall.length)   # a short piece's angle is noisy: the merge's allowance
        if abs(d[0] * u[1] - d[1] * u[0]) > max(math.sin(cfg.max_angle), cfg.end_noise / math.hypot(cfg.end_noise, short)):
            continue
        mid = (wall.start + wall.end) / 2.0
        t = sorted((float(np.dot(wall.start - reference.start, u)), float(np.dot(wall.end - reference.start, u))))
        if abs(float(np.dot(mid - reference.start, n))) <= cfg.max_offset and t[1] >= 0.0 and t[0] <= length:
            found.append(wall)
    return found


def as_seen(reference: Line, found: list[Wall]) -> Line:
    """One wall from its pieces: the extent of them all along the reference (ends in the
    reference's order), the line of the longest."""
    u = reference.end - reference.start
    ends = np.array([p for w in found for p in (w.start, w.end)])
    t = ends @ u
    line = Line.of(max(found, key=lambda w: w.length))
    return Line(ends[int(t.argmin())], ends[int(t.argmax())], line.offset, line.normal)


def spread(values: np.ndarray) -> tuple[float, float]:
    """(std, max deviation from the mean); values (N,) or (N, 2) points (radial)."""
    v = np.asarray(values, float)
    dev = np.abs(v - v.mean(axis=0)) if v.ndim == 1 else np.hypot(*(v - v.mean(axis=0)).T)
    return float(np.sqrt(np.mean(dev ** 2))), float(dev.max())


def wall_stability(recording_walls: list[list[Wall]], config: Config) -> None:
    counts = np.array([len(w) for w in recording_walls])
    values, freq = np.unique(counts, return_counts=True)
    median = float(np.median(counts))
    near = float(np.mean(np.abs(counts - median) <= 1))
    print(f"walls per scan: median {median:g}, min {counts.min()}, max {counts.max()}; "
          f"{near:.1%} of scans within ±1 of the median")
    print("  histogram: " + ", ".join(f"{v}: {f}" for v, f in zip(values, freq)))
    first = next((k for k, w in enumerate(recording_walls) if w), None)
    if first is None:
        print("no scan has walls: nothing to match")
        return
    refs = [Line.of(w) for w in recording_walls[first]]
    scans = len(recording_walls)
    print(f"\nwalls of scan {first + 1} matched in every scan ({scans} scans); spread = std / max deviation "
          "from the mean:")
    print(f"  {'wall':>4} {'length':>7} {'found':>9} {'split':>5} {'start mm':>13} {'end mm':>13} {'offset mm':>13} "
          f"{'angle deg':>15}")
    for i, ref in enumerate(refs):
        on_line = [pieces(ref, walls, config.merge) for walls in recording_walls]
        found = [as_seen(ref, p) for p in on_line if p]
        split = sum(len(p) > 1 for p in on_line)
        s = spread(np.array([m.start for m in found]))
        e = spread(np.array([m.end for m in found]))
        o = spread(np.array([m.offset for m in found]))
        a = spread(np.degrees(np.unwrap(np.array([m.normal for m in found]))))
        length = float(np.hypot(*(ref.end - ref.start)))
        print(f"  {i:>4} {length:>6.2f}m {len(found):>4}/{scans:<4} {split:>5} {s[0] * MM:>6.1f}/{s[1] * MM:<6.1f} "
              f"{e[0] * MM:>6.1f}/{e[1] * MM:<6.1f} {o[0] * MM:>6.1f}/{o[1] * MM:<6.1f} {a[0]:>7.3f}/{a[1]:<7.3f}")
    others = [[w for w in walls if not any(pieces(Line.of(w), [r], config.merge) for r in recording_walls[first])]
              for walls in recording_walls]
    extra = [w for o in others for w in o]
    print(f"  walls on none of scan {first + 1}'s lines: {len(extra)} in {sum(bool(o) for o in others)} scans", end="")
    if extra:
        mids = np.array([(w.start + w.end) / 2.0 for w in extra])
        dist = np.hypot(mids[:, 0], mids[:, 1])
        print(f" (midpoints {dist.min():.2f}-{dist.max():.2f} m from the robot, "
              f"{min(w.length for w in extra):.2f}-{max(w.length for w in extra):.2f} m long)")
    else:
        print()

def laser_figures(recording) -> None:
    ranges, rmin, rmax = scan_stats.ranges_of([scan for scan, _ in recording.frames])
    if len(recording.frames) >= 2:
        sp = scan_stats.stamp_spacing(recording.stamps)
        print(f"stamp spacing: median {sp.median_ms:.2f} ms, p{scan_stats.P_LOW} {sp.p5_ms:.2f} ms, "
              f"p{scan_stats.P_HIGH} {sp.p95_ms:.2f} ms; {sp.rate_hz:.2f} scans/s over the recording "
              f"({scan_stats.MS / sp.median_ms:.2f} at the median spacing)")
        noise = scan_stats.range_noise(ranges, rmin, rmax)
        print(f"range noise: median per-beam std {noise.median_std_mm:.2f} mm over {noise.beams_used} of "
              f"{noise.beams} beams (valid in >= {scan_stats.MIN_VALID_SHARE:.0%} of {noise.scans} scans, "
              f"no neighbour > {scan_stats.EDGE_JUMP:g} m off)")
    quality = scan_stats.reading_quality(ranges, rmin, rmax)
    print(f"invalid readings (NaN, inf, < {rmin:g} m, > {rmax:g} m): {quality.invalid} of {quality.readings} "
          f"= {quality.invalid_fraction:.4%}")
    print(f"mixed pixels (between the surfaces of an edge > {scan_stats.EDGE_JUMP:g} m, > "
          f"{scan_stats.MIXED_MARGIN:g} m from both): {quality.mixed} = {quality.mixed_fraction:.4%}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", nargs="?", default=str(DEFAULT_RECORDING))
    parser.add_argument("--laser-topic")
    parser.add_argument("--odom-topic")
    args = parser.parse_args(argv)
    try:
        recording = load(args.recording, args.laser_topic, args.odom_topic)
    except RecordingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    config = load_config()
    print(f"{recording.path.name}: {len(recording.frames)} scans over {recording.duration:.2f} s")
    if recording.has_odometry:
        print("note: the recording has odometry; the noise and wall spread assume the robot stood still")
    print()
    try:
        laser_figures(recording)
    except ValueError as exc:      # e.g. scans of different beam counts: no per-beam figures
        print(f"no laser figures: {exc}")
    print()
    walls = [list(world.current_scan) for world in play(recording, config)]
    wall_stability(walls, config)
    return 0


if __name__ == "__main__":
    sys.exit(main())
