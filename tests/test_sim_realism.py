"""The realism keys, `scenario.profile` and `scenario.compute`: each does what the contract says,
measured from outside through the IO; the pico profile's values agree with the PICO recording;
and the ideal profile is today's simulator, draw for draw."""
from __future__ import annotations

import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import drive, make_sim, make_world, pose, square_room
from emc.global_map import WorldFileError
from emc.loop import run
from emc.world_model import WorldModel
from sim import realism
from sim.laser import cast, cast_swept
from sim.scenario import LaserSpec, OdometrySpec
from emc.map.world import load_any_world
from sim.world import with_profile

RECORDING = Path(__file__).resolve().parents[1] / "maps" / "reference" / "pico_real_scans_2019-05-07.npz"
DT = 0.01            # the simulator's default physics sub-step
CLEAN = {"noise": 0.0}
BIG_ROOM = 10.0      # a 10 m room: the robot at its centre sees the x = 10 wall 5 m ahead


def _record(sim, until: float):
    """Run sub-step by sub-step up to `until`: the true pose after each sub-step by time, and
    every scan and odometry reading with the time it was first returned (those that were
    ready before the start are dropped: when they were first readable is not known)."""
    sim.read_laser_data()
    sim.read_odometry_data()
    truth, scans, odometry = {round(sim.time, 6): sim.true_pose()}, [], []
    start = sim.time
    while sim.time < until - 1e-9:
        sim.run_until(sim.time + DT)
        truth[round(sim.time, 6)] = sim.true_pose()
        for store, reading in ((scans, sim.read_laser_data()), (odometry, sim.read_odometry_data())):
            if reading is not None and reading.timestamp >= start - 1e-9:
                store.append((sim.time, reading))
    return truth, scans, odometry


def _centre_beam(scan) -> float:
    return float(scan.ranges[int(np.argmin(np.abs(scan.angles())))])


# ------------------------------------------------------------------------- ideal profile: unchanged
# Recorded from the simulator before the realism keys existed (seed 7, the drive below).
GOLDEN_SCANS = {
    1: (0.09999999999999999, [1.0241879224777222, 1.0485738515853882, 2.834196090698242, 3.1362123489379883,
                              3.0224099159240723, 1.510828971862793], "0b0f956ef1e5122a"),
    25: (1.3000000000000005, [-math.inf, 1.3070590496063232, 1.7969154119491577, 3.5341076850891113,
                              2.895418643951416, 1.1981451511383057], "f781428ffbff38e5"),
    58: (2.9499999999999806, [1.2121089696884155, 1.3683198690414429, 3.220223903656006, 3.651421308517456,
                              2.7950000762939453, 1.0055979490280151], "56959032baf4693e"),
}
GOLDEN_ODOMETRY = {
    1: (-0.18853330193123474, -4.413903910620499, -1.7396985509809924, 0.09999999999999999),
    25: (-0.08823266720497697, -4.4711348218351965, -1.4775225437461597, 1.3000000000000005),
    58: (0.08158891436269367, -4.332333105225083, -1.5383657043401553, 2.939999999999981),
}
GOLDEN_BEAMS = (0, 101, 333, 500, 777, 999)


def test_the_ideal_profile_draws_exactly_what_it_always_drew():
    world = square_room(4.0, start=pose(1.0, 1.0, 0.3), time_limit=3.0,
                        people=[{"path": [[3.0, 0.5], [3.0, 3.5]], "speed": 0.3}], odometry={"drift": 0.005},
                        faults={"laser_invalid": 0.05})
    for profile in (None, "ideal"):
        sim = make_sim(world if profile is None else {**world, "scenario": {**world["scenario"], "profile": profile}},
                       seed=7)
        for tick in range(60):
            sim.send_base_reference(0.3 * math.cos(tick / 10), 0.1, 0.4 * math.sin(tick / 7))
            sim.run_until(sim.time + 0.05)
            scan, odo = sim.read_laser_data(), sim.read_odometry_data()
            if tick in GOLDEN_SCANS:
                stamp, beams, digest = GOLDEN_SCANS[tick]
                assert scan.timestamp == stamp
                assert [float(scan.ranges[k]) for k in GOLDEN_BEAMS] == beams
                assert hashlib.sha256(np.nan_to_num(scan.ranges, nan=-7.0).tobytes()).hexdigest()[:16] == digest
                assert (odo.x, odo.y, odo.a, odo.timestamp) == GOLDEN_ODOMETRY[tick]


# ------------------------------------------------------------------------- the pico values vs the recording

@pytest.fixture(scope="module")
def recording():
    data = np.load(RECORDING)
    return {k: data[k] for k in data.files}


def test_pico_constants_agree_with_the_recording(recording):
    from emc.replay import scan_stats
    r, rmin, rmax = recording["ranges"].astype(float), float(recording["range_min"]), float(recording["range_max"])
    spacing = scan_stats.stamp_spacing(recording["stamps"])
    assert 1000.0 / spacing.median_ms == pytest.approx(realism.PICO_LASER_RATE_HZ, rel=0.02)
    noise = scan_stats.range_noise(r, rmin, rmax)
    assert noise.median_std_mm / 1000.0 == pytest.approx(realism.PICO_LASER_NOISE, rel=0.10)
    # mixed pixels per edge beam: M / (2 (J - M)), J the jumps between valid neighbours
    valid = np.where(scan_stats.valid_mask(r, rmin, rmax), r, np.nan)
    with np.errstate(invalid="ignore"):
        jumps = int((np.abs(np.diff(valid, axis=1)) > scan_stats.EDGE_JUMP).sum())
    mixed = int(scan_stats.mixed_pixel_mask(r, rmin, rmax).sum())
    assert mixed / (2 * (jumps - mixed)) == pytest.approx(realism.PICO_LASER_MIXED_PIXELS, rel=0.15)
    # the geometry is the recording's, the sweep the Hokuyo's
    assert r.shape[1] == realism.PICO_LASER_BEAMS
    assert float(recording["angle_min"]) == pytest.approx(realism.PICO_LASER_ANGLE_MIN, abs=1e-6)
    assert float(recording["angle_max"]) == pytest.approx(realism.PICO_LASER_ANGLE_MAX, abs=1e-6)
    assert (rmin, rmax) == pytest.approx((realism.PICO_LASER_RANGE_MIN, realism.PICO_LASER_RANGE_MAX), abs=1e-6)
    assert realism.PICO_LASER_SWEEP_TIME == pytest.approx(
        (realism.PICO_LASER_BEAMS - 1) / realism.HOKUYO_STEPS_PER_REVOLUTION * realism.HOKUYO_REVOLUTION_S)
    assert realism.PICO_LASER_SWEEP_TIME <= realism.PICO_LASER_LATENCY   # no scan is read before its last beam


# ------------------------------------------------------------------------- parsing

def _scenario(**keys):
    return make_world(square_room(4.0, **keys)).scenario


def test_profile_defaults_ideal_and_free():
    s = _scenario()
    assert (s.profile, s.compute) == ("ideal", "free")
    assert s.laser == LaserSpec() and s.odometry == OdometrySpec()
    assert (s.laser.rate_hz, s.laser.latency, s.laser.sweep_time, s.laser.mixed_pixels) == (0, 0, 0, 0)
    assert s.laser.noise_model == "uniform" and (s.odometry.noise, s.odometry.redraw_s, s.odometry.latency) == (0, 0, 0)


def test_pico_fills_every_absent_key_and_explicit_keys_win():
    s = _scenario(profile="pico")
    for key, value in realism.PICO_LASER.items():
        assert getattr(s.laser, key) == value, key
    for key, value in realism.PICO_ODOMETRY.items():
        assert getattr(s.odometry, key) == value, key
    assert s.odometry.drift == OdometrySpec.drift
    s = _scenario(profile="pico", laser={"beams": 500, "latency": 0.0, "noise_model": "uniform"},
                  odometry={"redraw_s": 0.0, "noise": 0.1})
    assert (s.laser.beams, s.laser.latency, s.laser.noise_model) == (500, 0.0, "uniform")
    assert s.laser.rate_hz == realism.PICO_LASER_RATE_HZ and s.laser.angle_min == realism.PICO_LASER_ANGLE_MIN
    assert (s.odometry.redraw_s, s.odometry.noise, s.odometry.latency) == (0.0, 0.1, realism.PICO_ODOMETRY_LATENCY)


@pytest.mark.parametrize("keys,message", [
    ({"profile": "real"}, "scenario.profile: expected one of 'ideal', 'pico'"),
    ({"profile": 1}, "scenario.profile: expected one of"),
    ({"compute": "wall"}, "scenario.compute: expected one of 'free', 'charged'"),
    ({"laser": {"rate_hz": -1}}, "scenario.laser.rate_hz: must be >= 0"),
    ({"laser": {"rate_hz": 5000}}, "scenario.laser.rate_hz: must be <= 1000"),
    ({"laser": {"latency": -0.1}}, "scenario.laser.latency: must be >= 0"),
    ({"laser": {"latency": 5}}, "scenario.laser.latency: must be <= 1"),
    ({"laser": {"sweep_time": "fast"}}, "scenario.laser.sweep_time: expected a number"),
    ({"laser": {"sweep_time": 0.1, "rate_hz": 20}}, "scenario.laser.sweep_time: a sweep of 0.1 s is longer"),
    ({"laser": {"noise_model": "laplace"}}, "scenario.laser.noise_model: expected one of 'uniform', 'gaussian'"),
    ({"laser": {"mixed_pixels": 1.5}}, "scenario.laser.mixed_pixels: must be <= 1"),
    ({"laser": {"mixed_pixels": -0.1}}, "scenario.laser.mixed_pixels: must be >= 0"),
    ({"laser": {"sweeptime": 0.1}}, "scenario.laser.sweeptime: unknown key"),
    ({"odometry": {"noise": -0.1}}, "scenario.odometry.noise: must be >= 0"),
    ({"odometry": {"noise": 2}}, "scenario.odometry.noise: must be <= 1"),
    ({"odometry": {"redraw_s": -6}}, "scenario.odometry.redraw_s: must be >= 0"),
    ({"odometry": {"latency": True}}, "scenario.odometry.latency: expected a number"),
    ({"profile": "pico", "laser": {"mixed_pixels": 2}}, "scenario.laser.mixed_pixels: must be <= 1"),
])
def test_bad_realism_values_are_refused_naming_the_key(keys, message):
    with pytest.raises(WorldFileError, match=message.replace("(", r"\(").replace(")", r"\)")):
        _scenario(**keys)


def test_with_profile_sets_the_profile_even_for_a_file_without_one(tmp_path):
    data = square_room(4.0, finish_line=[[0.0, 5.0], [4.0, 5.0]])     # its scenario has no profile
    path = tmp_path / "w.json"
    path.write_text(json.dumps(data))
    assert load_any_world(path, "escape").scenario.profile == "ideal"
    assert load_any_world(path, "escape", profile="pico").scenario.laser.beams == realism.PICO_LASER_BEAMS
    bare = {k: v for k, v in data.items() if k != "scenario"}
    assert with_profile(bare, "pico")["scenario"] == {"profile": "pico"} and "scenario" not in bare
    assert with_profile(data, None) is data
    pico_file = {**data, "scenario": {**data["scenario"], "profile": "pico"}}
    assert with_profile(pico_file, "ideal")["scenario"]["profile"] == "ideal"  # the command line wins
    with pytest.raises(WorldFileError, match="--profile"):
        with_profile(data, "real")


# ------------------------------------------------------------------------- rate and latency

def test_rate_hz_sets_the_scan_rate():
    sim = make_sim(square_room(4.0, laser={"rate_hz": 36.0}))
    _, scans, _ = _record(sim, 3.0)
    stamps = np.array([s.timestamp for _, s in scans])
    assert len(stamps) == 108                                  # 0, 1/36, ... < 3 s
    assert np.mean(np.diff(stamps)) == pytest.approx(1 / 36, rel=0.01)
    assert np.all(np.abs(stamps - np.round(stamps / DT) * DT) < 1e-9)   # on the physics sub-steps
    _, default, _ = _record(make_sim(square_room(4.0)), 1.0)
    assert len(default) == 20                                   # sim.laser_rate_hz, 20 Hz


def test_a_scan_is_first_returned_latency_after_it_was_taken_with_the_ranges_of_then():
    latency = 0.04
    sim = make_sim(square_room(BIG_ROOM, laser={**CLEAN, "latency": latency}))
    drive(sim, 0.5, 0.0, 0.0, 0.5)                               # at full speed towards the x = 10 wall
    truth, scans, _ = _record(sim, 1.5)
    assert len(scans) >= 19
    for returned, scan in scans:
        assert returned - scan.timestamp == pytest.approx(latency, abs=1e-9)
        then, now = truth[round(scan.timestamp, 6)], truth[round(returned, 6)]
        assert _centre_beam(scan) == pytest.approx(BIG_ROOM - then.x, abs=1e-5)
        assert BIG_ROOM - now.x < _centre_beam(scan) - 0.019    # 2 cm nearer by the time it is read


def test_odometry_is_first_returned_latency_after_its_pose():
    latency = 0.03
    sim = make_sim(square_room(BIG_ROOM, odometry={"drift": 0.0, "offset": pose(0, 0, 0), "latency": latency}))
    assert sim.read_odometry_data() is None                     # the reading of t = 0 is still on its way
    drive(sim, 0.5, 0.0, 0.0, 0.5)
    truth, _, readings = _record(sim, 1.5)
    assert len(readings) >= 45
    for returned, odo in readings:
        assert returned - odo.timestamp == pytest.approx(latency, abs=1e-9)
        assert odo.x == pytest.approx(truth[round(odo.timestamp, 6)].x - BIG_ROOM / 2, abs=1e-9)


# ------------------------------------------------------------------------- sweep

def test_a_forward_sweep_sees_each_beam_from_the_pose_of_its_own_instant():
    sweep = 0.04                                               # the centre beam at +20 ms, on a sub-step
    sim = make_sim(square_room(BIG_ROOM, laser={**CLEAN, "sweep_time": sweep, "beams": 1001}))
    drive(sim, 0.5, 0.0, 0.0, 0.5)
    truth, scans, _ = _record(sim, 1.2)
    assert scans
    for returned, scan in scans:
        assert returned == pytest.approx(scan.timestamp + sweep, abs=1e-9)  # not before its last beam
        assert scan.time_increment == pytest.approx(sweep / 1000)
        mid = truth[round(scan.timestamp + sweep / 2, 6)]
        assert _centre_beam(scan) == pytest.approx(BIG_ROOM - mid.x, abs=1e-6)
        assert _centre_beam(scan) < BIG_ROOM - truth[round(scan.timestamp, 6)].x - 0.009


def test_a_turning_robot_sees_a_wall_rotated_by_its_turn_during_the_sweep():
    sweep, turn_rate = 0.05, 1.0
    laser = {**CLEAN, "sweep_time": sweep, "rate_hz": 10.0, "beams": 1081, "angle_min": -2.356, "angle_max": 2.356}
    sim = make_sim(square_room(BIG_ROOM, laser=laser))
    drive(sim, 0.0, 0.0, turn_rate, 0.6)                       # turning steadily at 1 rad/s
    truth, scans, _ = _record(sim, 1.0)
    assert len(scans) == 4
    for _, scan in scans:
        heading = truth[round(scan.timestamp, 6)].a
        a = scan.angles()
        use = np.abs(a + heading) < 0.2                        # beams around the x = 10 wall's normal
        x, y = scan.ranges[use] * np.cos(a[use]), scan.ranges[use] * np.sin(a[use])
        slope = np.polyfit(y, x, 1)[0]                         # the wall as x = slope * y + c, robot frame
        seen = math.atan(slope)                                # its tilt (clockwise), 0 when seen square on
        true_tilt = heading                                    # the wall's tilt in the robot frame at the stamp
        # the beams that see it were cast this long after the first one: by then the robot had
        # turned on (counter-clockwise), so the wall is drawn turned back (clockwise) by as much
        beam_time = (-heading - scan.angle_min) / (scan.angle_max - scan.angle_min) * sweep
        assert seen - true_tilt == pytest.approx(turn_rate * beam_time, rel=0.1)


def test_the_swept_cast_equals_the_plain_cast_for_a_robot_standing_still():
    rng = np.random.default_rng(1)
    segments = rng.uniform(-5, 5, (60, 2, 2))
    circles = np.column_stack((rng.uniform(-4, 4, (5, 2)), rng.uniform(0.1, 0.3, 5)))
    beams, amin = 721, -2.356
    inc = -2 * amin / (beams - 1)
    plain = cast((0.3, 0.1), 0.7, amin, inc, beams, segments, circles)
    swept = cast_swept(np.tile([0.3, 0.1], (beams, 1)), np.full(beams, 0.7), amin, inc, segments, circles)
    assert np.array_equal(np.isinf(plain), np.isinf(swept))
    assert np.allclose(plain[np.isfinite(plain)], swept[np.isfinite(plain)], atol=1e-9)


# ------------------------------------------------------------------------- noise and mixed pixels

def _errors(laser: dict, scans: int = 10, **room) -> tuple[np.ndarray, np.ndarray]:
    """(noisy - true ranges, the true ranges) over `scans` scans of a standing robot."""
    noisy, exact = make_sim(square_room(4.0, laser=laser, **room)), make_sim(square_room(4.0, laser=CLEAN, **room))
    pairs = [(noisy.read_laser_data().ranges, exact.read_laser_data().ranges)]
    for _ in range(scans - 1):
        noisy.run_until(noisy.time + 0.05)
        exact.run_until(exact.time + 0.05)
        pairs.append((noisy.read_laser_data().ranges, exact.read_laser_data().ranges))
    a, b = (np.stack(x).astype(float) for x in zip(*pairs))
    return a - b, b


def test_gaussian_noise_has_the_given_standard_deviation():
    err, _ = _errors({"noise": 0.02, "noise_model": "gaussian"})
    assert err.std() == pytest.approx(0.02, rel=0.10)
    assert np.mean(np.abs(err) > 0.02) == pytest.approx(0.317, abs=0.02)   # beyond 1 sigma: a Gaussian's share
    assert np.abs(err).max() > 0.05
    uniform, _ = _errors({"noise": 0.02})
    assert np.abs(uniform).max() <= 0.02 + 1e-6


def test_mixed_pixels_appear_only_at_edges_between_the_two_surfaces():
    boxes = [{"polygon": [[2.6, y], [2.8, y], [2.8, y + 0.2], [2.6, y + 0.2]]} for y in (0.5, 1.2, 2.6, 3.2)]
    err, true = _errors({**CLEAN, "mixed_pixels": 0.5}, scans=20, objects=boxes)
    jump = np.abs(np.diff(true, axis=1)) > 0.1
    edge = np.zeros(true.shape, dtype=bool)
    edge[:, 1:] |= jump
    edge[:, :-1] |= jump
    changed = err != 0
    assert changed.any() and not (changed & ~edge).any()
    assert changed[edge].mean() == pytest.approx(0.5, abs=0.1)
    reading = true + err
    lo = np.minimum(np.minimum(np.roll(true, 1, axis=1), np.roll(true, -1, axis=1)), true)
    hi = np.maximum(np.maximum(np.roll(true, 1, axis=1), np.roll(true, -1, axis=1)), true)
    assert np.all((reading[changed] >= lo[changed] - 1e-6) & (reading[changed] <= hi[changed] + 1e-6))
    everything, _ = _errors({**CLEAN, "mixed_pixels": 1.0}, scans=3, objects=boxes)
    e3 = edge[:3]
    assert (everything[e3] != 0).mean() > 0.99


# ------------------------------------------------------------------------- odometry noise and redraw

def _odometry_error(seed: int, noise: float, until: float, vx: float = 0.5) -> float:
    """x of the odometry minus the truth after driving straight until `until` (no mismatch)."""
    sim = make_sim(square_room(BIG_ROOM, start=pose(1.0, 5.0), laser={"rate_hz": 1.0},
                               odometry={"drift": 0.0, "offset": pose(0, 0, 0), "noise": noise}), seed=seed)
    drive(sim, vx, 0.0, 0.0, until)
    odo = sim.read_odometry_data()
    return odo.x - (sim.true_pose().x - 1.0)


def test_odometry_noise_is_a_random_walk_that_grows_with_distance():
    errors = np.array([[_odometry_error(seed, 0.05, t) for t in (2.0, 8.0)] for seed in range(12)])
    short, long = errors.std(axis=0)
    assert short > 0
    assert 1.3 < long / short < 3.0                             # sqrt(4) = 2 for a random walk
    # along the track a wheel speed error of std noise * |w| per 10 ms step: ~3.4 mm after 8 s at 0.5 m/s
    assert long == pytest.approx(0.0079 * math.sqrt(7.8 / 20.0), rel=0.5)
    assert _odometry_error(0, 0.0, 2.0) == pytest.approx(0.0, abs=1e-12)


def test_odometry_noise_is_zero_while_standing_still():
    sim = make_sim(square_room(4.0, odometry={"noise": 0.5}))
    first = sim.read_odometry_data()
    sim.run_until(2.0)
    last = sim.read_odometry_data()
    assert (first.x, first.y, first.a) == (last.x, last.y, last.a)


def _window_speeds(redraw_s: float, until: float = 3.0) -> dict[int, list[float]]:
    """Odometry speed over each 0.1 s window while driving straight, grouped by redraw period."""
    sim = make_sim(square_room(BIG_ROOM, start=pose(1.0, 5.0), laser={"rate_hz": 1.0},
                               odometry={"drift": 0.05, "redraw_s": redraw_s}), seed=3)
    drive(sim, 0.5, 0.0, 0.0, 0.5)
    sim.read_odometry_data()
    previous, speeds = None, {}
    while sim.time < until - 1e-9:
        sim.run_until(sim.time + 0.1)
        odo = sim.read_odometry_data()
        if previous is not None:
            period = int((odo.timestamp - 1e-6) // 1.0)
            if int((previous.timestamp + 1e-6) // 1.0) == period:   # the window lies in one period
                speeds.setdefault(period, []).append(math.hypot(odo.x - previous.x, odo.y - previous.y) / 0.1)
        previous = odo
    return speeds


def test_redraw_gives_a_new_wheel_mismatch_every_redraw_s():
    speeds = _window_speeds(1.0)
    means = [np.mean(v) for _, v in sorted(speeds.items())]
    assert len(means) >= 3
    for v in speeds.values():
        assert np.ptp(v) < 1e-4 * np.mean(v)                      # one mismatch within a period
    assert min(abs(a - b) for a, b in zip(means, means[1:])) > 1e-4   # and another in the next
    steady = [s for v in _window_speeds(0.0).values() for s in v]
    assert np.ptp(steady) < 1e-4 * np.mean(steady)                   # redraw_s 0: never


# ------------------------------------------------------------------------- compute

def test_charged_compute_moves_the_world_on_at_the_last_command():
    sim = make_sim(square_room(BIG_ROOM, compute="charged"))
    drive(sim, 0.5, 0.0, 0.0, 0.5)
    t0, x0 = sim.time, sim.true_pose().x
    sim.read_laser_data()
    time.sleep(0.03)
    sim.send_base_reference(0.0, 0.0, 0.0)
    elapsed = sim.time - t0
    assert 0.03 <= elapsed < 0.2
    assert sim.true_pose().x - x0 == pytest.approx(0.5 * elapsed, rel=1e-6)   # still at the old command
    free = make_sim(square_room(BIG_ROOM))
    free.read_laser_data()
    time.sleep(0.01)
    free.send_base_reference(0.5, 0.0, 0.0)
    assert free.time == 0.0


class SlowBlock:
    """A block that computes for longer than the loop's 50 ms period."""

    def __init__(self, seconds: float, ticks: int):
        self.seconds, self.ticks, self.times = seconds, ticks, []

    def step(self, world: WorldModel) -> None:
        self.times.append(world.time)
        time.sleep(self.seconds)
        world.finished = len(self.times) >= self.ticks


def test_a_tick_that_overruns_its_period_skips_to_the_next_slot():
    sim = make_sim(square_room(4.0, compute="charged"))
    block = SlowBlock(0.07, ticks=4)
    result = run(sim, WorldModel(), [block], rate_hz=20.0)
    assert result.error is None and result.ticks == 4
    gaps = np.diff(block.times)
    assert np.allclose(gaps / 0.05, np.round(gaps / 0.05), atol=1e-6)  # every tick on the 50 ms grid
    assert np.all(gaps >= 0.1 - 1e-9)                                  # the overrun slot was skipped


# ------------------------------------------------------------------------- determinism

def test_the_pico_profile_is_deterministic_with_free_compute():
    def once():
        sim = make_sim(square_room(4.0, profile="pico", objects=[{"polygon": [[3, 1.5], [3.4, 1.5], [3.4, 2.5]]}]),
                       seed=2)
        out = []
        for tick in range(30):
            drive(sim, 0.2, 0.0, 0.8 * math.sin(tick / 5), 0.05)
            scan, odo = sim.read_laser_data(), sim.read_odometry_data()
            out.append((None if scan is None else scan.ranges.tobytes(), None if odo is None else (odo.x, odo.y, odo.a)))
        return out
    assert once() == once()
