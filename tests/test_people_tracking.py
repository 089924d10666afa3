"""People tracking (perceptor/people.py): blobs of the laser points the map does not
explain, followed from scan to scan; someone walking has a velocity and is told from a box
whose centre jumps as the robot sees other faces of it."""
from __future__ import annotations

import math

import numpy as np
import pytest

from emc.config import load_config
from emc.perceptor.people import Blob, Track, blobs, track, velocity

P = load_config().people


def arc(centre: tuple[float, float], radius: float, seen_from: tuple[float, float], points: int = 40) -> np.ndarray:
    """The half of a round body that a laser at `seen_from` sees, in beam order."""
    c = np.asarray(centre, dtype=float)
    facing = math.atan2(seen_from[1] - c[1], seen_from[0] - c[0])
    angles = facing + np.linspace(-math.pi / 2, math.pi / 2, points)
    return c + radius * np.column_stack((np.cos(angles), np.sin(angles)))


def step(tracks, found, now, ident):
    return track(tracks, found, now, ident, P.gate, P.window, P.forget_after, P.moving_speed, P.walk_time,
                 P.shape_change, P.straightness, P.walker_size)


def test_a_round_body_seen_from_one_side_is_one_blob_centred_on_it():
    found = blobs(arc((2.0, 1.0), 0.2, (0.0, 0.0)), np.zeros(2), P.join, P.min_points, P.max_size)
    assert len(found) == 1
    assert math.hypot(found[0].x - 2.0, found[0].y - 1.0) < 0.02      # behind the points' mean, by 2r/pi
    assert found[0].radius == pytest.approx(0.2, abs=0.02)


def test_two_bodies_apart_are_two_blobs_and_a_long_wall_is_none():
    two = np.vstack((arc((2.0, 0.0), 0.2, (0.0, 0.0)), arc((2.0, 1.5), 0.2, (0.0, 0.0))))
    assert len(blobs(two, np.zeros(2), P.join, P.min_points, P.max_size)) == 2
    wall = np.column_stack((np.full(200, 1.0), np.linspace(-1.0, 1.0, 200)))       # 2 m the map lacks
    assert blobs(wall, np.zeros(2), P.join, P.min_points, P.max_size) == []
    stray = np.array([[1.0, 0.0], [1.0, 0.01]])                                     # two stray beams
    assert blobs(stray, np.zeros(2), P.join, P.min_points, P.max_size) == []


def test_the_velocity_is_the_slope_of_a_straight_walk_and_a_jump_fits_it_badly():
    walk = tuple((t, 1.0 + 0.4 * t, 2.0 - 0.3 * t, 0.2) for t in np.arange(0.0, 0.45, 0.1))
    vx, vy, residual = velocity(walk, 0.2)
    assert (vx, vy) == (pytest.approx(0.4), pytest.approx(-0.3))
    assert residual < 1e-9
    jump = tuple((t, 1.0 if t < 0.2 else 1.2, 2.0, 0.2) for t in np.arange(0.0, 0.45, 0.1))
    assert velocity(jump, 0.2)[2] > P.straightness
    assert velocity(walk[:2], 0.2) is None                     # 0.1 s of centres: no velocity yet


def test_someone_walking_is_one_track_with_their_velocity_and_walks_after_walk_time():
    tracks, ident = [], 0
    for k in range(15):                         # 1.5 s, a scan looked at every 0.1 s, at 0.4 m/s
        t = 0.1 * k
        tracks, ident = step(tracks, [Blob(1.0, 3.0 - 0.4 * t, 0.2)], t, ident)
    assert [tr.ident for tr in tracks] == [0]
    person = tracks[0]
    assert (person.vx, person.vy) == (pytest.approx(0.0, abs=1e-6), pytest.approx(-0.4))
    assert person.walking(1.4, P.walk_time) and person.moved
    assert not person.walking(person.moving_since + P.walk_time / 2, P.walk_time)


def test_a_box_whose_centre_jumps_as_its_faces_come_into_view_never_walks():
    tracks, ident = [], 0
    for k in range(30):
        t = 0.1 * k
        # one face seen (a narrow blob), then two (a wider one, its centre 0.15 m off), by turns
        blob = Blob(2.0, 1.0, 0.2) if (k // 3) % 2 == 0 else Blob(2.15, 1.05, 0.28)
        tracks, ident = step(tracks, [blob], t, ident)
        assert not any(tr.walking(t, P.walk_time) for tr in tracks)
    assert not any(tr.moved for tr in tracks)


def test_a_sliver_that_moves_does_not_walk():
    tracks, ident = [], 0
    for k in range(15):
        t = 0.1 * k
        tracks, ident = step(tracks, [Blob(1.0, 3.0 - 0.4 * t, 0.05)], t, ident)   # 0.1 m across
    assert tracks[0].speed == pytest.approx(0.4) and not tracks[0].walking(1.4, P.walk_time)


def test_a_track_not_seen_for_forget_after_is_dropped_and_one_seen_again_keeps_its_ident():
    tracks, ident = step([], [Blob(1.0, 1.0, 0.2)], 0.0, 0)
    tracks, ident = step(tracks, [], P.forget_after / 2, ident)
    assert [tr.ident for tr in tracks] == [0]
    tracks, ident = step(tracks, [Blob(1.02, 1.0, 0.2)], P.forget_after * 0.9, ident)
    assert [tr.ident for tr in tracks] == [0]
    tracks, ident = step(tracks, [], P.forget_after * 2.1, ident)
    assert tracks == []


def test_the_nearest_blob_goes_to_each_track():
    a = Track(0, 0.0, 0.0, 0.4, 0.0, 0.2, 0.0, True, 0.0, ((0.0, 0.0, 0.0, 0.2),))
    b = Track(1, 0.0, 1.0, -0.4, 0.0, 0.2, 0.0, True, 0.0, ((0.0, 0.0, 1.0, 0.2),))
    out, _ = step([a, b], [Blob(-0.04, 1.0, 0.2), Blob(0.04, 0.0, 0.2)], 0.1, 2)
    assert [(tr.ident, tr.y) for tr in out] == [(0, 0.0), (1, 1.0)]
