"""People tracking: the laser points the map does not explain, grouped scan by scan into
blobs and followed from scan to scan, so that the planner knows what moves, where and how
fast (a box stays where it is; a person walks on, or waits for the robot).

A blob is a run of consecutive beams whose points lie within `join` of each other (a laser
leg detector's segmentation: the beams come in angle order) and whose chord (first point to
last) is no more than `max_size`. It stands for a disc, its diameter that chord: a laser sees the near half of a round body, and the mean of
points spread evenly over a half circle of radius r lies 2r/pi in front of its centre, so
the centre is put that far behind the mean, away from the robot.

Tracks are matched to blobs greedily, nearest first, within `gate` of where each track is
predicted to be by now. A track's velocity is the least-squares slope of its last
`window` seconds of centres (a straight-line fit damps the centimetre jitter of a blob's
centre without the lag of a filter's tuning); until the centres fitted span half of that,
the velocity known stands (zero for a new track: two centres a few scans apart, each a
centimetre off, would make a box walk). A track not matched for `forget_after`
seconds is dropped. A track faster than `moving_speed`, its centres within `straightness`
(root mean square) of the fitted line and its blob at least `walker_size` across (the centre
of a sliver, a box's corner or a person nearly hidden, wanders), for `walk_time` without a
break is walking, and `moved` from then on. A track's velocity is fitted only to the centres of blobs whose radius is within
`shape_change` of the newest one's: a blob wider or narrower than that shows another part of
the thing (a box's other face), and its centre jumped or slid without the thing moving. A person who stops to wait for the robot stays a person (`moved`).

Pure functions on plain arrays; the perceptor block calls `track` once per scan."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

HALF_CIRCLE_CENTROID = 2.0 / math.pi   # mean of a half circle's points, in radii from its centre
MIN_SPAN = 0.5   # share of the window a track's centres must span before it has a velocity


@dataclass(frozen=True)
class Blob:
    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class Track:
    """One thing that the map does not explain, followed over scans (map frame)."""
    ident: int
    x: float
    y: float
    vx: float
    vy: float
    radius: float
    last_seen: float
    moved: bool                      # at some time walking (faster than moving_speed for walk_time): a person
    moving_since: float | None       # since when it has gone faster than moving_speed without a break
    history: tuple[tuple[float, float, float, float], ...] = field(default=(), repr=False)  # (t, x, y, radius), oldest first

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    def walking(self, now: float, walk_time: float) -> bool:
        """Faster than moving_speed for walk_time by `now`: someone walking (a blob's centre
        that jumps as the robot sees other parts of a box goes fast for a moment only)."""
        return self.moving_since is not None and now - self.moving_since >= walk_time

    def at(self, t: float) -> tuple[float, float]:
        """Where the track is predicted to be at time t (straight on at its velocity)."""
        dt = t - self.last_seen
        return self.x + self.vx * dt, self.y + self.vy * dt


def blobs(points: np.ndarray, origin: np.ndarray, join: float, min_points: int, max_size: float) -> list[Blob]:
    """Blobs among `points` (N, 2), in beam order, seen from `origin` (2,)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) < min_points:
        return []
    gaps = np.hypot(*np.diff(points, axis=0).T) > join
    starts = np.concatenate(([0], np.flatnonzero(gaps) + 1))
    ends = np.concatenate((starts[1:], [len(points)]))
    out = []
    for s, e in zip(starts.tolist(), ends.tolist()):
        if e - s < min_points:
            continue
        run = points[s:e]
        size = float(np.hypot(*(run[-1] - run[0])))     # the chord: a seen half circle's is its diameter
        if size > max_size:
            continue
        mean = run.mean(axis=0)
        radius = max(size / 2.0, join / 2.0)
        away = mean - origin
        norm = float(np.hypot(*away))
        centre = mean + away / norm * radius * HALF_CIRCLE_CENTROID if norm > 1e-9 else mean
        out.append(Blob(float(centre[0]), float(centre[1]), radius))
    return out


def velocity(history: tuple[tuple[float, ...], ...], min_span: float) -> tuple[float, float, float] | None:
    """Least-squares slope of x(t) and y(t) over `history`'s (t, x, y, ...), and the root mean
    square distance of the centres from the fitted line; None over less than `min_span`
    seconds (two centres a scan apart, each a centimetre off, would make a box walk at 0.4 m/s)."""
    if len(history) < 2 or history[-1][0] - history[0][0] < min_span:
        return None
    # plain floats: a few centres a call, where numpy's per-call cost outweighs the sums
    n = len(history)
    t0 = sum(h[0] for h in history) / n
    x0 = sum(h[1] for h in history) / n
    y0 = sum(h[2] for h in history) / n
    t = [h[0] - t0 for h in history]
    x = [h[1] - x0 for h in history]
    y = [h[2] - y0 for h in history]
    spread = sum(a * a for a in t)
    if spread <= 1e-12:
        return None
    vx = sum(a * b for a, b in zip(t, x)) / spread
    vy = sum(a * b for a, b in zip(t, y)) / spread
    residual = math.sqrt(sum((b - vx * a) ** 2 + (c - vy * a) ** 2 for a, b, c in zip(t, x, y)) / n)
    return vx, vy, residual


def track(tracks: list[Track], found: list[Blob], now: float, next_ident: int, gate: float, window: float,
          forget_after: float, moving_speed: float, walk_time: float, shape_change: float,
          straightness: float, walker_size: float) -> tuple[list[Track], int]:
    """The tracks after this scan's blobs (`found`, seen at time `now`), and the next free ident."""
    pairs = []
    for i, tr in enumerate(tracks):
        px, py = tr.at(now)
        for j, b in enumerate(found):
            d = math.hypot(b.x - px, b.y - py)
            if d <= gate:
                pairs.append((d, i, j))
    pairs.sort()
    used_tracks, used_blobs, out = set(), set(), []
    for _, i, j in pairs:
        if i in used_tracks or j in used_blobs:
            continue
        used_tracks.add(i)
        used_blobs.add(j)
        tr, b = tracks[i], found[j]
        # only the centres of blobs of about this one's size are fitted: another part of the same
        # thing seen (a box's second face, a person half hidden) moved the centre without the
        # thing moving, at once, or a little at a time as it grew into view
        history = tuple(h for h in tr.history if h[0] >= now - window and abs(h[3] - b.radius) <= shape_change) \
            + ((now, b.x, b.y, b.radius),)
        fit = velocity(history, MIN_SPAN * window)
        whole = 2.0 * b.radius >= walker_size      # a sliver's centre wanders: it walks no one
        if fit is None:      # too few such centres yet: the velocity known stands
            vx, vy, since = tr.vx, tr.vy, tr.moving_since if whole else None
        else:
            vx, vy, residual = fit
            # someone walking goes straight on at an even pace; a centre that jumps (other parts
            # of a box coming into view) is fitted by a line only loosely
            fast = math.hypot(vx, vy) > moving_speed and residual <= straightness and whole
            since = (tr.moving_since if tr.moving_since is not None else now) if fast else None
        out.append(Track(tr.ident, b.x, b.y, vx, vy, b.radius, now,
                         tr.moved or (since is not None and now - since >= walk_time), since, history))
    for i, tr in enumerate(tracks):
        if i not in used_tracks and now - tr.last_seen <= forget_after:
            out.append(tr)
    for j, b in enumerate(found):
        if j not in used_blobs:
            out.append(Track(next_ident, b.x, b.y, 0.0, 0.0, b.radius, now, False, None, ((now, b.x, b.y, b.radius),)))
            next_ident += 1
    out.sort(key=lambda tr: tr.ident)
    return out, next_ident
