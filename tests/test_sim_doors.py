"""Request doors in the simulator (sim/doors.py): shut at the start, opening on
`send_open_door_request()` only from in front (within 1 m of the doorway's line, within half
its width along it, either side), sliding open in 1 s while the laser and the collision check
follow, every request recorded, and shut again by a `close_door` fault."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import beam_nearest, drive, make_sim, pose, square_room
from sim.doors import OPENING_TIME, REQUEST_REACH, in_front_of_doorway, shut_part

# A 4 m room split by a wall at x = 3 with a 1 m doorway from (3, 1.5) to (3, 2.5): door 0.
DOORWAY = dict(extra_points=[(3.0, 0.0), (3.0, 1.5), (3.0, 2.5), (3.0, 4.0)],
               extra_walls=[[4, 5], [6, 7]], doors=[[5, 6]])
DOOR = np.array([[3.0, 1.5], [3.0, 2.5]])
NOISE = 0.01 + 1e-5  # the default laser's uniform noise, and float32


def _sim(start, challenge="hospital", **scenario):
    scenario.setdefault("request_doors", [0])
    data = square_room(4.0, start=start, **DOORWAY, **scenario)
    if challenge == "hospital":  # a hospital needs a cabinet; this one stands in the far corner
        data["points"] += [{"x": x, "y": y} for x, y in [(0.4, 3.6), (0.0, 3.6), (0.0, 4.0), (0.4, 4.0)]]
        data["cabinets"] = [[[8, 9], [9, 10], [10, 11], [11, 8]]]
    return make_sim(data, challenge)


def _door_parts(sim) -> list[np.ndarray]:
    """The door's pieces the laser sees now: segments on the doorway's line."""
    return [s for s in sim.truth().segments if np.allclose(s[:, 0], 3.0) and s[:, 1].min() >= 1.5 - 1e-9
            and s[:, 1].max() <= 2.5 + 1e-9]


def _assert_parts(sim, expected) -> None:
    parts = _door_parts(sim)
    assert len(parts) == len(expected) and all(np.allclose(p, e) for p, e in zip(parts, expected)), parts


def _range_towards(sim, point) -> float:
    """The range of the beam nearest the direction of `point` in a scan taken now."""
    sim.read_laser_data()
    sim.run_until(sim.time + 0.05)
    scan = sim.read_laser_data()
    p = sim.true_pose()
    bearing = np.arctan2(point[1] - p.y, point[0] - p.x) - p.a
    return float(scan.ranges[beam_nearest(scan, bearing)])


# ------------------------------------------------------------------------- the rule

@pytest.mark.parametrize("centre,expected", [
    ((2.5, 2.0), True),    # 0.5 m in front, on the axis
    ((1.8, 2.0), False),   # 1.2 m in front
    ((2.5, 2.6), False),   # in front, but beyond half the width along the line
    ((2.5, 2.45), True),   # in front, within half the width
    ((3.6, 2.0), True),    # behind, 0.6 m: either side counts
    ((2.0, 2.0), True),    # exactly 1 m
])
def test_in_front_of_a_doorway(centre, expected):
    assert in_front_of_doorway(np.array(centre), DOOR) is expected
    assert in_front_of_doorway(np.array(centre), DOOR[::-1]) is expected  # whichever way it is drawn


def test_the_shut_part_shrinks_from_the_first_point():
    assert np.allclose(shut_part(DOOR, 0.0), DOOR)
    assert np.allclose(shut_part(DOOR, 0.25), [[3.0, 1.75], [3.0, 2.5]])
    assert np.allclose(shut_part(DOOR, 1.0), [[3.0, 2.5], [3.0, 2.5]])


# ------------------------------------------------------------------------- in the simulator

def test_a_request_door_is_shut_at_the_start_and_solid():
    sim = _sim(pose(2.0, 2.0, 0.0))
    _assert_parts(sim, [DOOR])
    assert abs(_range_towards(sim, (3.0, 2.0)) - 1.0) <= NOISE   # the laser sees the door
    drive(sim, 0.5, 0.0, 0.0, 4.0)                                # and it is solid
    assert sim.reason == "collision"
    assert sim.footprint_world()[:, 0].max() == pytest.approx(3.0, abs=0.01)


def test_a_request_from_in_front_slides_the_door_open_in_one_second():
    sim = _sim(pose(2.5, 2.0, 0.0))   # 0.5 m in front, on the axis
    sim.send_open_door_request()
    assert sim.door_requests == [{"t": 0.0, "door": 0}]
    through_shut, through_open = (3.0, 2.25), (3.0, 1.75)   # the half that opens last, and first
    far_wall = float(np.hypot(1.5, 0.75))                     # beyond the doorway, at x = 4
    sim.run_until(0.45)
    # half way (t = 0.5): the first half of the doorway is open, the second still blocks
    assert abs(_range_towards(sim, through_shut) - float(np.hypot(0.5, 0.25))) <= NOISE
    _assert_parts(sim, [[[3.0, 2.0], [3.0, 2.5]]])
    sim.read_laser_data()
    assert abs(_range_towards(sim, through_open) - far_wall) <= NOISE
    sim.run_until(OPENING_TIME - 0.05)
    assert _door_parts(sim)   # a sliver is left just before the second is up
    assert abs(_range_towards(sim, through_shut) - far_wall) <= NOISE   # t = 1.0: all open
    assert _door_parts(sim) == []
    sim.run_until(3.0)
    assert _door_parts(sim) == []   # and it stays open
    drive(sim, 0.5, 0.0, 0.0, 2.0)  # the robot drives through
    assert sim.collisions == 0 and sim.true_pose().x > 3.3


def test_the_opening_door_is_solid_where_it_still_blocks():
    # the robot (y 2.05 to 2.45) reaches the doorway after about 0.5 s, when the upper half
    # (y 2.0 to 2.5) still blocks: it collides with it
    sim = _sim(pose(2.75, 2.25, 0.0))
    sim.send_open_door_request()
    drive(sim, 0.5, 0.0, 0.0, 1.0)
    assert sim.reason == "collision" and sim.time < OPENING_TIME
    assert sim.footprint_world()[:, 0].max() == pytest.approx(3.0, abs=0.01)


@pytest.mark.parametrize("start", [pose(1.8, 2.0, 0.0),    # 1.2 m in front
                                   pose(2.5, 3.1, 0.0)])   # beside it: 1.1 m along the line
def test_a_request_from_elsewhere_does_nothing(start):
    sim = _sim(start)
    sim.send_open_door_request()
    sim.run_until(2.0)
    _assert_parts(sim, [DOOR])
    assert sim.result()["door_requests"] == [{"t": 0.0, "door": None}]


def test_a_request_from_behind_within_reach_opens_it():
    sim = _sim(pose(3.0 + 0.6, 2.0, np.pi))
    assert 0.6 < REQUEST_REACH
    sim.run_until(0.3)
    sim.send_open_door_request()
    sim.run_until(0.3 + OPENING_TIME + 0.05)
    assert _door_parts(sim) == []
    assert sim.result()["door_requests"] == [{"t": 0.3, "door": 0}]


def test_every_request_is_recorded_and_a_door_opens_once():
    sim = _sim(pose(1.8, 2.0, 0.0))
    sim.send_open_door_request()                 # too far
    drive(sim, 0.5, 0.0, 0.0, 1.0)               # now about 0.5 m in front
    drive(sim, 0.0, 0.0, 0.0, 0.5)
    sim.send_open_door_request()
    t = round(sim.time, 3)
    sim.send_open_door_request()                 # opening already: nothing more to open
    assert sim.result()["door_requests"] == [{"t": 0.0, "door": None}, {"t": t, "door": 0},
                                             {"t": t, "door": None}]


def test_a_closed_door_does_not_open_on_request():
    sim = _sim(pose(2.5, 2.0, 0.0), request_doors=[], closed_doors=[0])
    sim.send_open_door_request()
    sim.run_until(2.0)
    _assert_parts(sim, [DOOR])
    assert sim.door_requests == [{"t": 0.0, "door": None}]


def test_the_escape_report_has_no_door_requests_key():
    sim = _sim(pose(2.5, 2.0, 0.0), challenge="escape")
    sim.send_open_door_request()
    assert "door_requests" not in sim.result()


def test_a_close_door_fault_shuts_an_opened_request_door_again_but_never_onto_the_robot():
    # opened at t = 0; the fault at t = 2.5 finds the robot in the doorway, it backs out at 3 s
    sim = _sim(pose(2.5, 2.0, 0.0), faults={"close_door": [{"t": 2.5, "door": 0}]})
    sim.send_open_door_request()
    sim.run_until(1.1)
    drive(sim, 0.5, 0.0, 0.0, 1.0)              # into the doorway
    drive(sim, 0.0, 0.0, 0.0, 0.9)
    assert 2.8 < sim.footprint_world()[:, 0].max() and sim.footprint_world()[:, 0].min() < 3.0
    assert _door_parts(sim) == [] and not sim.ended   # past t = 2.5, but the robot is in the way
    drive(sim, -0.5, 0.0, 0.0, 1.5)              # backs out
    drive(sim, 0.0, 0.0, 0.0, 0.5)
    _assert_parts(sim, [DOOR])
    assert sim.collisions == 0
    assert abs(_range_towards(sim, (3.0, 2.0)) - (3.0 - sim.true_pose().x)) <= NOISE + 1e-3
