"""What the real PICO is like: the values the `"pico"` profile gives every realism key
(and the laser's geometry and noise) that a world file leaves out.

One place for all of them, each with its source. Measured values come from the 243 scans
a standing PICO recorded on 2019-05-07 (`shared/reference/pico_real_scans_2019-05-07.npz`,
measured with `emc.replay.scan_stats`; `tests/test_sim_realism.py` re-measures them, so they
cannot drift from the recording). Published values come from the Hokuyo UTM-30LX's data
sheet and its SCIP 2.0 protocol specification, or from the course simulator
(`tue-robotics/emc_simulator`). Values that are chosen, not measured, say so.

The ideal profile needs no table: there every realism key absent means 0 / off, and the
laser keeps the 2019 course simulator's geometry (`sim.scenario.LaserSpec`'s defaults).
"""
from __future__ import annotations

import math

PROFILES = ("ideal", "pico")
COMPUTE_MODES = ("free", "charged")
NOISE_MODELS = ("uniform", "gaussian")

# ---------------------------------------------------------------- laser (Hokuyo UTM-30LX)
# Scans per second. Recording: median stamp spacing 27.75 ms over 242 spacings (p5 25.9 ms,
# p95 30.7 ms), i.e. 36.0 Hz; (scans - 1) / span gives 35.6 Hz. (The data sheet's 25 ms a
# revolution would be 40 Hz: the robot's computer did not keep up with every scan.)
PICO_LASER_RATE_HZ = 36.0
# The Hokuyo's mirror turns once in 25 ms (data sheet: "scan time 25 msec/scan"), in 1440
# steps (SCIP 2.0 spec, UTM-30LX: slit division 1440; the 270 deg field is steps 0..1080).
# The first beam to the last is 1080 of those steps: 1080 / 1440 * 25 ms = 18.75 ms.
HOKUYO_REVOLUTION_S = 0.025
HOKUYO_STEPS_PER_REVOLUTION = 1440
PICO_LASER_BEAMS = 1081                       # recording (and PICO.md): 1081 beams, 0.25 deg apart
PICO_LASER_SWEEP_TIME = 0.01875               # (PICO_LASER_BEAMS - 1) / HOKUYO_STEPS_PER_REVOLUTION * HOKUYO_REVOLUTION_S
# Chosen: one revolution (the scan is complete after 18.75 ms and sent over USB during the rest
# of the turn; the Hokuyo stamps step 0, the first beam) plus 5 ms for the driver, ROS and
# emc_system to pass it on. Not measured: the recording has no second clock to compare with.
PICO_LASER_LATENCY = 0.030                   # HOKUYO_REVOLUTION_S + 5 ms
PICO_LASER_ANGLE_MAX = 3.0 * math.pi / 4.0    # recording: angle_min -2.3561945, angle_max 2.3561945 (±135 deg)
PICO_LASER_ANGLE_MIN = -PICO_LASER_ANGLE_MAX
PICO_LASER_RANGE_MIN = 0.023                  # recording: range_min 0.023 m
PICO_LASER_RANGE_MAX = 60.0                   # recording: range_max 60 m (the data sheet guarantees 30 m)
# Range noise: the median over 1074 beams (away from edges, valid in most scans) of each beam's
# standard deviation over the 243 scans is 5.08 mm. Its shape is Gaussian, not uniform: the
# deviations' kurtosis is 3.7 (Gaussian 3, uniform 1.8) and mean |dev| / std 0.78 (0.80, 0.87).
PICO_LASER_NOISE = 0.005
PICO_LASER_NOISE_MODEL = "gaussian"
# Mixed pixels: the recording has J = 934 range jumps > 0.1 m between valid neighbours and
# M = 319 mixed pixels (`scan_stats.mixed_pixel_mask`). A mixed pixel turns one jump into two,
# so there are J - M = 615 edges, 2 (J - M) = 1230 edge beams in the simulator's sense (one on
# each side of a jump), and M / (2 (J - M)) = 0.26 of them come back between the two surfaces.
PICO_LASER_MIXED_PIXELS = 0.26

# ---------------------------------------------------------------- odometry (three omni wheels)
# Chosen, not measured (the project has no recording of PICO's odometry against ground truth):
# 5 % white noise on each wheel's speed every physics step. Its effect depends on the step: at
# sim.physics_dt = 10 ms, 10 m driven straight at 0.5 m/s gives a random walk of about 8 mm
# along the track and 0.023 rad in heading (standard deviations), less than the fixed ±0.2 %
# wheel mismatch can give over the same drive (up to 0.06 rad).
PICO_ODOMETRY_NOISE = 0.05
# The course simulator redrew the wheel mismatch whenever the simulated second was a multiple
# of 6 (tue-robotics/emc_simulator, src/main.cpp: `time.sec % 6 == 0` ->
# `updateWheelUncertaintyFactors()`): once every 6 s here.
PICO_ODOMETRY_REDRAW_S = 6.0
# Chosen: the base's encoder reading passes the same driver / ROS / emc_system chain as the
# laser's, without the sweep: 10 ms.
PICO_ODOMETRY_LATENCY = 0.010

# What the pico profile gives each absent key, by the key's name in the world file.
PICO_LASER = {
    "beams": PICO_LASER_BEAMS, "angle_min": PICO_LASER_ANGLE_MIN, "angle_max": PICO_LASER_ANGLE_MAX,
    "range_min": PICO_LASER_RANGE_MIN, "range_max": PICO_LASER_RANGE_MAX, "noise": PICO_LASER_NOISE,
    "rate_hz": PICO_LASER_RATE_HZ, "latency": PICO_LASER_LATENCY, "sweep_time": PICO_LASER_SWEEP_TIME,
    "noise_model": PICO_LASER_NOISE_MODEL, "mixed_pixels": PICO_LASER_MIXED_PIXELS,
}
PICO_ODOMETRY = {
    "noise": PICO_ODOMETRY_NOISE, "redraw_s": PICO_ODOMETRY_REDRAW_S, "latency": PICO_ODOMETRY_LATENCY,
}
