"""How the simulator judges a run: collisions with everything solid, cabinet visits when the
robot speaks, the escape finish line, and the time limit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import drive, make_sim, pose, square_room


# ------------------------------------------------------------------------- collisions

def _assert_collided(sim):
    assert sim.ended and not sim.ok()
    assert sim.reason == "collision" and sim.success is False
    assert sim.collisions == 1
    result = sim.result()
    assert result["reason"] == "collision" and result["success"] is False and result["collisions"] == 1


def test_driving_into_a_wall_ends_the_run_as_a_collision():
    sim = make_sim(square_room(4.0, start=pose(3.5, 2.0, 0.0)))
    drive(sim, 0.5, 0.0, 0.0, 5.0)
    _assert_collided(sim)
    # it stopped at the wall (front face at x = 4), well before the 5 s ran out
    front = sim.footprint_world()[:, 0].max()
    assert front == pytest.approx(4.0, abs=0.01)
    assert sim.time < 2.0
    assert np.all(sim.velocity == 0.0)
    ended_at = sim.time
    drive(sim, 0.5, 0.0, 0.0, 1.0)  # nothing moves after the end
    assert sim.time == ended_at and sim.collisions == 1


def test_driving_backwards_into_a_wall_is_a_collision_too():
    sim = make_sim(square_room(4.0, start=pose(2.0, 0.5, math.pi / 2)))
    drive(sim, -0.5, 0.0, 0.0, 3.0)
    _assert_collided(sim)
    assert sim.footprint_world()[:, 1].min() == pytest.approx(0.0, abs=0.01)


def test_a_robot_that_stops_short_of_the_wall_does_not_collide():
    sim = make_sim(square_room(4.0, start=pose(3.0, 2.0, 0.0), time_limit=3.0))
    drive(sim, 0.5, 0.0, 0.0, 1.0)  # about 0.45 m: the front stops some 0.4 m short
    drive(sim, 0.0, 0.0, 0.0, 5.0)
    assert sim.reason == "timeout" and sim.collisions == 0
    assert sim.footprint_world()[:, 0].max() < 3.8


@pytest.mark.parametrize("what", ["object", "person", "cabinet", "shut door"])
def test_every_solid_thing_collides(what):
    extra = {}
    if what == "object":
        extra["objects"] = [{"polygon": [[3.0, 1.5], [3.5, 1.5], [3.5, 2.5], [3.0, 2.5]]}]
    elif what == "person":
        extra["people"] = [{"path": [[3.2, 2.0]], "radius": 0.2}]
    elif what == "cabinet":
        extra["extra_points"] = [(3.0, 1.8), (3.0, 2.2), (3.4, 2.2), (3.4, 1.8)]
        extra["cabinets"] = [[[4, 5], [5, 6], [6, 7], [7, 4]]]
    else:
        extra["extra_points"] = [(3.0, 0.0), (3.0, 1.5), (3.0, 2.5), (3.0, 4.0)]
        extra["extra_walls"] = [[4, 5], [6, 7]]
        extra["doors"] = [[5, 6]]
        extra["closed_doors"] = [0]
    challenge = "hospital" if what == "cabinet" else "escape"
    sim = make_sim(square_room(4.0, start=pose(2.0, 2.0, 0.0), **extra), challenge)
    drive(sim, 0.5, 0.0, 0.0, 4.0)
    _assert_collided(sim)
    assert sim.footprint_world()[:, 0].max() == pytest.approx(3.0, abs=0.01)


def test_an_open_doorway_is_driven_through():
    sim = make_sim(square_room(4.0, start=pose(2.0, 2.0, 0.0), time_limit=2.5,
                               extra_points=[(3.0, 0.0), (3.0, 1.5), (3.0, 2.5), (3.0, 4.0)],
                               extra_walls=[[4, 5], [6, 7]], doors=[[5, 6]]))
    drive(sim, 0.5, 0.0, 0.0, 5.0)
    assert sim.reason == "timeout" and sim.collisions == 0
    assert sim.true_pose().x > 3.0


# ------------------------------------------------------------------------- cabinet visits

def _hospital(start: dict, **scenario) -> dict:
    """4 m room, one 0.4 m cabinet against the top wall; its front (first segment) at y = 3.6
    from x 2.2 to 1.8, so the visit square is x 1.8..2.2, y 3.2..3.6."""
    return square_room(4.0, start=start, **scenario,
                       extra_points=[(2.2, 3.6), (1.8, 3.6), (1.8, 4.0), (2.2, 4.0)],
                       cabinets=[[[4, 5], [5, 6], [6, 7], [7, 4]]])


def test_speaking_in_the_visit_square_facing_the_front_is_a_visit():
    sim = make_sim(_hospital(pose(2.0, 3.4, math.pi / 2)), "hospital", requested=(0,))
    sim.speak("I arrived at cabinet 0")
    assert sim.result()["visited"] == [0]
    assert sim.reason == "finished" and sim.success is True and not sim.ok()
    result = sim.result()
    assert result["success"] is True and result["requested"] == [0]
    assert result["spoken"] == [{"t": 0.0, "text": "I arrived at cabinet 0"}]


def test_a_visit_without_a_request_counts_but_does_not_end_the_run():
    sim = make_sim(_hospital(pose(2.0, 3.4, math.pi / 2)), "hospital")
    sim.speak("here")
    assert sim.result()["visited"] == [0]
    assert not sim.ended and sim.ok()


def test_a_visit_after_driving_into_the_square():
    sim = make_sim(_hospital(pose(2.0, 2.4, math.pi / 2)), "hospital", requested=(0,))
    sim.speak("too early")
    assert sim.visited == [] and not sim.ended
    drive(sim, 0.5, 0.0, 0.0, 2.0)
    drive(sim, 0.0, 0.0, 0.0, 0.5)
    assert 3.2 < sim.true_pose().y < 3.5 and sim.collisions == 0
    sim.speak("I arrived at cabinet 0")
    assert sim.visited == [0] and sim.reason == "finished" and sim.success


@pytest.mark.parametrize("where", [pose(2.0, 3.1, math.pi / 2),        # below the square
                                   pose(2.45, 3.4, math.pi / 2 + 0.9),  # beside it, facing the front
                                   pose(1.55, 3.4, math.pi / 2 - 0.9)])
def test_speaking_outside_the_visit_square_is_no_visit(where):
    sim = make_sim(_hospital(where), "hospital", requested=(0,))
    sim.speak("I arrived at cabinet 0")
    assert sim.result()["visited"] == []
    assert not sim.ended and sim.ok() and sim.reason is None


@pytest.mark.parametrize("off,visit", [(0.30, True), (-0.30, True), (0.40, False), (-0.40, False),
                                       (math.pi, False)])
def test_the_heading_must_be_within_0_35_rad_of_the_front(off, visit):
    sim = make_sim(_hospital(pose(2.0, 3.4, math.pi / 2 + off)), "hospital", requested=(0,))
    sim.speak("I arrived at cabinet 0")
    assert sim.result()["visited"] == ([0] if visit else [])
    assert sim.success is visit


def test_visits_must_follow_the_requested_order():
    data = square_room(4.0, start=pose(2.0, 3.4, math.pi / 2),
                       extra_points=[(2.2, 3.6), (1.8, 3.6), (1.8, 4.0), (2.2, 4.0),   # cabinet 0, top
                                     (1.8, 0.4), (2.2, 0.4), (2.2, 0.0), (1.8, 0.0)],  # cabinet 1, bottom
                       cabinets=[[[4, 5], [5, 6], [6, 7], [7, 4]], [[8, 9], [9, 10], [10, 11], [11, 8]]])
    sim = make_sim(data, "hospital", requested=(1, 0))
    sim.speak("cabinet 0")  # the wrong one first
    assert sim.visited == [0] and not sim.ended
    data["scenario"]["start"] = pose(2.0, 0.7, -math.pi / 2)  # room to turn round: corners at 0.224 m
    sim = make_sim(data, "hospital", requested=(1, 0))
    sim.speak("cabinet 1")
    assert sim.visited == [1] and not sim.ended
    sim.speak("cabinet 1 again")  # a repeated speak counts once
    assert sim.visited == [1, 1] and not sim.ended
    # turn round and drive up to cabinet 0
    drive(sim, 0.0, 0.0, 1.0, math.pi)
    drive(sim, 0.0, 0.0, 0.0, 1.0)
    assert abs((sim.true_pose().a - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi) < 0.05
    assert sim.collisions == 0
    drive(sim, 0.5, 0.0, 0.0, 5.4)
    drive(sim, 0.0, 0.0, 0.0, 0.5)
    assert 3.2 < sim.true_pose().y < 3.5, sim.true_pose()
    sim.speak("cabinet 0")
    assert sim.visited == [1, 1, 0] and sim.reason == "finished" and sim.success


# ------------------------------------------------------------------------- escape finish line

def test_escape_is_won_only_once_the_whole_footprint_is_past_the_finish_line():
    data = square_room(8.0, start=pose(2.0, 4.0, 0.0), finish_line=[[3.0, 0.0], [3.0, 8.0]])
    sim = make_sim(data, "escape")
    sim.send_base_reference(0.5, 0.0, 0.0)
    crossing_seen = False
    while not sim.ended and sim.time < 10.0:
        sim.step(0.01)
        xs = sim.footprint_world()[:, 0]
        if not sim.ended:
            assert xs.min() <= 3.0 + 1e-12  # some of it is still on the start side
            crossing_seen |= xs.max() > 3.0 and xs.min() < 3.0
    assert crossing_seen  # it straddled the line without winning
    assert sim.reason == "finished" and sim.success is True and not sim.ok()
    assert sim.footprint_world()[:, 0].min() > 3.0
    assert sim.true_pose().x == pytest.approx(3.1, abs=0.006)  # the back edge just crossed


def test_escape_finish_line_works_sideways_and_backwards():
    # finish line behind the robot: it backs over it, sideways-rotated frame
    data = square_room(8.0, start=pose(4.0, 4.0, math.pi / 2), finish_line=[[0.0, 3.0], [8.0, 3.0]])
    sim = make_sim(data, "escape")
    drive(sim, -0.5, 0.0, 0.0, 4.0)
    assert sim.reason == "finished" and sim.success
    assert sim.footprint_world()[:, 1].max() < 3.0
    assert sim.true_pose().y == pytest.approx(3.0 - 0.1, abs=0.006)


def test_a_robot_that_never_reaches_the_finish_line_times_out():
    data = square_room(8.0, start=pose(2.0, 4.0, 0.0), finish_line=[[3.0, 0.0], [3.0, 8.0]], time_limit=2.0)
    sim = make_sim(data, "escape")
    drive(sim, -0.3, 0.0, 0.0, 5.0)  # the wrong way
    assert sim.reason == "timeout" and sim.success is False


# ------------------------------------------------------------------------- time limit

@pytest.mark.parametrize("challenge", ["escape", "hospital"])
def test_an_idle_run_times_out_at_the_time_limit(challenge):
    data = _hospital(pose(2.0, 2.0, 0.0), time_limit=2.0)
    sim = make_sim(data, challenge)
    sim.run_until(1.99)
    assert not sim.ended and sim.ok()
    sim.run_until(100.0)
    assert sim.ended and not sim.ok()
    assert sim.reason == "timeout" and sim.success is False and sim.collisions == 0
    assert sim.time == pytest.approx(2.0, abs=1e-6)
    result = sim.result()
    assert result["reason"] == "timeout" and result["sim_time_s"] == 2.0
