"""The fixed-rate loop over the simulator's IO: one Rate period per tick, sensors in, command,
speech and door requests out, each tick's compute time kept, and whatever stops it (an
exception, the task finishing, the IO shutting down) the last base reference sent is zero."""
from __future__ import annotations

import time

import pytest

from conftest import make_sim, pose, square_room
from emc.io import Rate
from emc.loop import read_sensors, run, tick_summary
from emc.world_model import Twist, WorldModel


class RecordingIO:
    """The simulator as IO, remembering every base reference and speech."""

    def __init__(self, sim):
        self.sim = sim
        self.clock = sim.clock
        self.commands: list[tuple[float, float, float]] = []
        self.spoken: list[tuple[float, str]] = []
        self.door_requests: list[float] = []

    def read_laser_data(self):
        return self.sim.read_laser_data()

    def read_odometry_data(self):
        return self.sim.read_odometry_data()

    def send_base_reference(self, vx, vy, va):
        self.commands.append((vx, vy, va))
        self.sim.send_base_reference(vx, vy, va)

    def speak(self, text):
        self.spoken.append((self.sim.time, text))
        self.sim.speak(text)

    def send_open_door_request(self):
        self.door_requests.append(self.sim.time)
        self.sim.send_open_door_request()

    def ok(self):
        return self.sim.ok()


class Driver:
    """A block that drives forward, records what it saw, and misbehaves on request."""

    def __init__(self, raise_at=None, finish_at=None, give_up_at=None, say_at=None):
        self.raise_at, self.finish_at, self.give_up_at, self.say_at = raise_at, finish_at, give_up_at, say_at
        self.times: list[float] = []
        self.new_laser: list[bool] = []
        self.new_odometry: list[bool] = []

    def step(self, world: WorldModel) -> None:
        self.times.append(world.time)
        self.new_laser.append(world.laser_is_new)
        self.new_odometry.append(world.odometry_is_new)
        if world.tick == self.raise_at:
            raise RuntimeError("block failed")
        world.command = Twist(0.3, 0.0, 0.1)
        if world.tick == self.finish_at:
            world.finished = True
        if world.tick == self.give_up_at:
            world.gave_up = True
        if world.tick == self.say_at:
            world.speech.append(f"tick {world.tick}")


def _setup(**scenario):
    scenario.setdefault("start", pose(5.0, 5.0, 0.0))
    sim = make_sim(square_room(10.0, **scenario))
    return sim, RecordingIO(sim)


def test_an_exception_in_a_block_is_returned_and_the_robot_is_stopped():
    sim, io = _setup()
    block = Driver(raise_at=4)
    result = run(io, WorldModel(), [block], 20.0)
    assert isinstance(result.error, RuntimeError) and str(result.error) == "block failed"
    assert result.ticks == 4
    assert io.commands[:4] == [(0.3, 0.0, 0.1)] * 4
    assert io.commands[-1] == (0.0, 0.0, 0.0)
    assert len(io.commands) == 5  # one per finished tick, then the stop
    assert sim.command == (0.0, 0.0, 0.0)
    assert sim.time == pytest.approx(4 * 0.05, abs=1e-9)
    # the stop reaches the robot: it comes to rest
    sim.run_until(sim.time + 1.0)
    assert all(v == 0.0 for v in sim.velocity)


def test_a_keyboard_interrupt_also_stops_the_robot():
    class Interrupt:
        def step(self, world):
            world.command = Twist(0.5, 0.0, 0.0)
            if world.tick == 2:
                raise KeyboardInterrupt

    sim, io = _setup()
    result = run(io, WorldModel(), [Interrupt()], 20.0)
    assert isinstance(result.error, KeyboardInterrupt)
    assert io.commands[-1] == (0.0, 0.0, 0.0) and sim.command == (0.0, 0.0, 0.0)


def test_each_tick_is_one_rate_period_of_sim_time():
    sim, io = _setup()
    block = Driver(finish_at=9)
    run(io, WorldModel(), [block], 20.0)
    assert block.times == pytest.approx([0.05 * k for k in range(10)], abs=1e-9)
    block = Driver(finish_at=4)
    sim, io = _setup()
    run(io, WorldModel(), [block], 10.0)
    assert block.times == pytest.approx([0.1 * k for k in range(5)], abs=1e-9)


def test_rate_sleep_advances_the_sim_clock_by_exactly_one_period():
    sim, _ = _setup()
    rate = Rate(20.0, sim.clock)
    for k in range(1, 21):
        rate.sleep()
        assert sim.clock.now() == pytest.approx(0.05 * k, abs=1e-9)
    rate = Rate(8.0, sim.clock)  # a period that is no multiple of the 10 ms physics step
    t0 = sim.time
    for k in range(1, 5):
        rate.sleep()
        assert sim.time == pytest.approx(t0 + 0.125 * k, abs=1e-9)


class FakeClock:
    def __init__(self):
        self.t = 0.0
        self.sleeps: list[float] = []

    def now(self):
        return self.t

    def sleep_until(self, t):
        self.sleeps.append(t)
        self.t = max(self.t, t)


def test_rate_does_not_make_up_an_overrun_tick():
    clock = FakeClock()
    rate = Rate(10.0, clock)
    rate.sleep()
    assert clock.t == pytest.approx(0.1)
    clock.t = 0.35  # the work took 2.5 periods
    rate.sleep()
    assert clock.t == pytest.approx(0.4)  # the next slot, not the missed ones
    rate.sleep()
    assert clock.t == pytest.approx(0.5)


def test_rate_rejects_a_non_positive_rate():
    with pytest.raises(ValueError):
        Rate(0.0, FakeClock())


def test_the_loop_stops_when_the_task_has_finished():
    sim, io = _setup()
    block = Driver(finish_at=5)
    world = WorldModel()
    result = run(io, world, [block], 20.0)
    assert result.error is None
    assert result.ticks == 6 and len(block.times) == 6
    assert world.finished
    # the finishing tick already sends zero, and so does the final stop
    assert io.commands == [(0.3, 0.0, 0.1)] * 5 + [(0.0, 0.0, 0.0)] * 2
    assert sim.time == pytest.approx(5 * 0.05, abs=1e-9)  # no sleep after the last tick
    assert sim.ok()  # the simulator itself has not ended the run


def test_the_loop_stops_when_the_task_gives_up():
    sim, io = _setup()
    result = run(io, WorldModel(), [Driver(give_up_at=2)], 20.0)
    assert result.error is None and result.ticks == 3
    assert io.commands[-1] == (0.0, 0.0, 0.0)


def test_the_loop_stops_when_the_io_is_no_longer_ok():
    sim, io = _setup(time_limit=0.5)
    block = Driver()
    result = run(io, WorldModel(), [block], 20.0)
    assert result.error is None
    assert sim.reason == "timeout"
    assert result.ticks == 10  # ticks at 0.00 .. 0.45; at 0.5 the simulator has ended
    assert io.commands[-1] == (0.0, 0.0, 0.0)


def test_the_loop_moves_sensors_in_and_speech_out():
    sim, io = _setup()
    block = Driver(finish_at=10, say_at=3)
    world = WorldModel()
    run(io, world, [block], 20.0)
    # the laser (20 Hz) is new every tick, and so is the odometry (50 Hz)
    assert all(block.new_laser) and all(block.new_odometry)
    assert world.laser is not None and world.laser.timestamp == pytest.approx(0.5, abs=1e-9)
    assert world.odometry is not None and world.odometry.timestamp == pytest.approx(0.5, abs=1e-9)
    assert io.spoken == [(pytest.approx(0.15), "tick 3")]
    assert world.speech == []
    assert [s["text"] for s in sim.result()["spoken"]] == ["tick 3"]


def test_a_loop_faster_than_the_laser_sees_old_scans_as_not_new():
    sim, io = _setup()
    block = Driver(finish_at=7)
    world = WorldModel()
    run(io, world, [block], 40.0)  # 25 ms ticks, 50 ms scans
    assert block.new_laser == [True, False] * 4
    assert world.laser is not None  # the last scan is kept


def test_read_sensors_keeps_the_last_readings():
    sim, io = _setup()
    world = WorldModel()
    read_sensors(io, world)
    scan, odo = world.laser, world.odometry
    assert world.laser_is_new and world.odometry_is_new
    read_sensors(io, world)  # nothing new
    assert not world.laser_is_new and not world.odometry_is_new
    assert world.laser is scan and world.odometry is odo


def test_the_robot_drives_under_the_loop():
    sim, io = _setup()
    run(io, WorldModel(), [Driver(finish_at=40)], 20.0)  # 2 s
    moved = sim.true_pose().relative_to(sim.scenario.start)
    assert 0.45 < moved.x < 0.6 and moved.a > 0.15


class DoorAsker:
    """A block that stands still and queues one open-door request at tick `ask_at`, and
    records whether the flag was cleared by the next tick."""

    def __init__(self, ask_at: int, finish_at: int):
        self.ask_at, self.finish_at = ask_at, finish_at
        self.flag_seen: list[bool] = []

    def step(self, world: WorldModel) -> None:
        self.flag_seen.append(world.door_request)
        if world.tick == self.ask_at:
            world.door_request = True
        world.finished = world.tick == self.finish_at


def test_a_door_request_goes_from_the_world_model_through_the_loop_to_the_simulator():
    # a 1 m doorway at x = 6 (door 0, a request door); the robot 0.5 m in front of it
    scenario = dict(extra_points=[(6.0, 0.0), (6.0, 4.5), (6.0, 5.5), (6.0, 10.0)],
                    extra_walls=[[4, 5], [6, 7]], doors=[[5, 6]], request_doors=[0])
    sim = make_sim(square_room(10.0, start=pose(5.5, 5.0, 0.0), **scenario))
    io = RecordingIO(sim)
    block = DoorAsker(ask_at=3, finish_at=30)
    world = WorldModel()
    run(io, world, [block], 20.0)
    assert io.door_requests == [pytest.approx(0.15)]           # sent once, in the tick that asked
    assert block.flag_seen == [False] * 31                      # and cleared before the next tick
    assert world.door_request is False
    assert sim.door_requests == [{"t": 0.15, "door": 0}]
    assert not any(abs(s[0, 0] - 6.0) < 1e-9 and abs(s[1, 0] - 6.0) < 1e-9 and
                   min(s[:, 1]) >= 4.5 - 1e-9 and max(s[:, 1]) <= 5.5 + 1e-9
                   for s in sim.truth().segments)              # 1.5 s later the door is open


def test_the_loop_times_each_tick_of_the_blocks():
    class Busy:
        def step(self, world):
            busy_until = time.perf_counter() + BUSY_S
            while time.perf_counter() < busy_until:
                pass
            world.finished = world.tick == 9

    BUSY_S = 0.004
    sim, io = _setup()
    result = run(io, WorldModel(), [Busy()], 20.0)
    assert len(result.tick_ms) == result.ticks == 10
    assert min(result.tick_ms) >= BUSY_S * 1000.0
    summary = tick_summary(result.tick_ms)
    assert set(summary) == {"median", "p99", "max"}
    assert BUSY_S * 1000.0 <= summary["median"] <= summary["p99"] <= summary["max"]
    assert summary["max"] == round(max(result.tick_ms), 3)


def test_tick_summary():
    assert tick_summary([1.0, 2.0, 3.0, 10.0]) == {"median": 2.5, "p99": 9.79, "max": 10.0}
    assert tick_summary([0.12345]) == {"median": 0.123, "p99": 0.123, "max": 0.123}
    assert tick_summary([]) == {"median": None, "p99": None, "max": None}
