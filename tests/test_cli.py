"""The entry points: bad input refused with exit 2 before anything runs, reports, determinism."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from emc import escape, hospital

ROOT = Path(__file__).resolve().parent.parent
HOSPITAL = ROOT / "maps" / "hospital_2019.json"
ESCAPE = ROOT / "maps" / "escape_2019.json"


def short_world(tmp_path: Path, source: Path, seconds: float = 1.0, **scenario) -> Path:
    data = json.loads(source.read_text())
    data["scenario"] = {**data.get("scenario", {}), "time_limit": seconds, **scenario}
    path = tmp_path / source.name
    path.write_text(json.dumps(data))
    return path


def test_unknown_cabinet_is_refused(tmp_path, capsys):
    code = hospital.main(["0", "7", "--out", str(tmp_path / "out"), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err
    assert "cabinet 7" in err and "0..3" in err
    assert not (tmp_path / "out" / "hospital_report.json").exists()


def test_non_integer_cabinet_is_refused(tmp_path, capsys):
    assert hospital.main(["zero", "--out", str(tmp_path), "--quiet"]) == 2
    assert "'zero'" in capsys.readouterr().err


def test_broken_world_file_is_refused_naming_key_and_index(tmp_path, capsys):
    data = json.loads(HOSPITAL.read_text())
    data["walls"][3] = [0, 999]
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps(data))
    assert hospital.main(["0", "--world", str(broken), "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "walls[3]" in err and "999" in err
    assert not (tmp_path / "hospital_report.json").exists()


def test_missing_world_file_is_refused(tmp_path, capsys):
    assert escape.main(["--world", str(tmp_path / "nope.json"), "--out", str(tmp_path), "--quiet"]) == 2
    assert "nope.json" in capsys.readouterr().err


def test_bad_config_key_is_refused(tmp_path, capsys):
    config = tmp_path / "bad.toml"
    config.write_text("[loop]\nrate_hz = 10.0\nspeed = 3\n")
    assert escape.main(["--config", str(config), "--out", str(tmp_path), "--quiet"]) == 2
    assert "loop.speed" in capsys.readouterr().err


def test_map_without_cabinets_is_refused_for_the_hospital(tmp_path, capsys):
    assert hospital.main(["0", "--world", str(ESCAPE), "--out", str(tmp_path), "--quiet"]) == 2
    assert "cabinets" in capsys.readouterr().err


def test_a_run_cut_short_ends_lost_by_timeout_with_a_full_report(tmp_path):
    world = short_world(tmp_path, HOSPITAL, seconds=1.5)
    report_path = tmp_path / "r.json"
    code = hospital.main(["0", "1", "3", "--world", str(world), "--report", str(report_path),
                          "--out", str(tmp_path / "out"), "--quiet"])
    assert code == 1
    report = json.loads(report_path.read_text())
    assert report["challenge"] == "hospital" and report["seed"] == 0
    assert report["success"] is False and report["reason"] == "timeout"
    assert report["sim_time_s"] == pytest.approx(1.5)
    assert report["ticks"] == 30  # 20 Hz for 1.5 s
    assert report["requested"] == [0, 1, 3] and report["visited"] == []
    assert report["collisions"] == 0 and report["distance_m"] > 0.3  # it fitted and set off
    assert report["max_standstill_s"] < 1.0
    loc = report["localization"]
    assert loc["ticks"] >= 25 and loc["max_pos_err_m"] < 0.05  # fitted on the first scans
    assert (tmp_path / "out" / "hospital_end.png").stat().st_size > 0


def test_same_seed_gives_the_same_report_twice(tmp_path):
    world = short_world(tmp_path, ESCAPE, seconds=1.0)
    reports = []
    for run in range(2):
        path = tmp_path / f"r{run}.json"
        escape.main(["--world", str(world), "--seed", "3", "--report", str(path), "--out", str(tmp_path), "--quiet"])
        report = json.loads(path.read_text())
        report.pop("wall_time_s")
        report.pop("tick_ms")      # wall clock too
        reports.append(report)
    assert reports[0] == reports[1]


def test_record_writes_a_video(tmp_path):
    import cv2
    world = short_world(tmp_path, ESCAPE, seconds=0.5)
    video = tmp_path / "run.mp4"
    escape.main(["--world", str(world), "--record", str(video), "--out", str(tmp_path), "--quiet"])
    capture = cv2.VideoCapture(str(video))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 10  # 0.5 s at 20 frames per second
    capture.release()


def test_record_into_a_missing_folder_is_refused(tmp_path, capsys):
    assert escape.main(["--record", str(tmp_path / "no" / "run.mp4"), "--out", str(tmp_path), "--quiet"]) == 2
    assert "--record" in capsys.readouterr().err


def test_python_dash_m_entry_point_runs_and_exits_lost(tmp_path):
    world = short_world(tmp_path, ESCAPE, seconds=0.5)
    done = subprocess.run([sys.executable, "-m", "emc.escape", "--world", str(world), "--out", str(tmp_path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert done.returncode == 1
    assert "escape: LOST (timeout)" in done.stdout
    assert json.loads((tmp_path / "escape_report.json").read_text())["reason"] == "timeout"


def test_help_names_every_option():
    done = subprocess.run([sys.executable, "-m", "emc.hospital", "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    for option in ("--world", "--seed", "--config", "--report", "--record", "--out", "--realtime", "--profile",
                   "CABINET"):
        assert option in done.stdout


def test_the_report_carries_the_robots_message_its_tick_times_and_door_requests(tmp_path, capsys):
    from emc.app import print_summary, run_trial
    from emc.config import load_config
    from sim.world import load_world
    world = load_world(short_world(tmp_path, HOSPITAL, seconds=1.0), "hospital")
    trial = run_trial("hospital", world, 0, load_config(), [0, 1, 3])
    report = trial.report
    assert list(report) == ["challenge", "world", "seed", "success", "reason", "sim_time_s", "wall_time_s",
                            "ticks", "collisions", "distance_m", "max_standstill_s", "requested", "visited",
                            "localization", "spoken", "message", "tick_ms", "door_requests"]
    assert report["message"] == trial.model.message and isinstance(report["message"], str)
    ticks = report["tick_ms"]
    assert 0.0 < ticks["median"] <= ticks["p99"] <= ticks["max"]
    assert ticks["max"] < report["wall_time_s"] * 1000.0   # a part of the loop's wall time
    assert report["door_requests"] == []                   # the 2019 map has no request doors
    json.dumps(report)

    print_summary(report, trial.model, tmp_path / "end.png", tmp_path / "r.json")
    out = capsys.readouterr().out
    assert f"tick compute: median {ticks['median']:.2f} ms, p99 {ticks['p99']:.2f} ms" in out
    assert "door requests" not in out                      # only shown when there were any
    asked = dict(report, door_requests=[{"t": 12.34, "door": 2}, {"t": 20.0, "door": None}],
                 message="no path to cabinet 3")
    print_summary(asked, trial.model, tmp_path / "end.png", tmp_path / "r.json")
    out = capsys.readouterr().out
    assert "door requests: t=12.3 s door 2, t=20.0 s no door" in out
    assert "robot: no path to cabinet 3" in out


def test_a_cabinet_twice_in_a_row_is_refused(tmp_path, capsys):
    assert hospital.main(["0", "0", "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "cabinet 0: requested twice in a row" in err, err
    assert not (tmp_path / "out").exists()
    # back to a cabinet later is a fine order: visited, and won
    assert hospital.main(["0", "1", "0", "--out", str(tmp_path / "o2"), "--quiet", "--report",
                          str(tmp_path / "r.json")]) == 0
    assert json.loads((tmp_path / "r.json").read_text())["visited"] == [0, 1, 0]


@pytest.mark.parametrize("seed, words", [("-5", "-5 is negative"), ("1.5", "'1.5' is not an integer")])
def test_a_bad_seed_is_refused(tmp_path, capsys, seed, words):
    with pytest.raises(SystemExit) as exit_:
        hospital.main(["0", "1", "--seed", seed, "--out", str(tmp_path / "out"), "--quiet"])
    assert exit_.value.code == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_profile_pico_runs_the_real_picos_laser_and_is_won(tmp_path, capsys):
    # the shipped escape room has no profile: --profile pico gives it the real PICO's 1081 beams
    # over +-2.356 rad at 36 Hz with latency and sweep, and the stack still leaves the room
    report = tmp_path / "r.json"
    status = escape.main(["--profile", "pico", "--out", str(tmp_path), "--report", str(report), "--quiet"])
    assert status == 0, json.loads(report.read_text())["reason"]
    from emc.map.world import load_any_world
    world = load_any_world(Path(escape.__file__).resolve().parents[1] / "maps" / "escape_2019.json", "escape",
                           profile="pico")
    assert world.scenario.laser.beams == 1081 and world.scenario.laser.rate_hz > 30
    assert world.scenario.odometry.noise > 0


def test_an_unknown_profile_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        escape.main(["--profile", "real", "--out", str(tmp_path)])
    assert exit_.value.code == 2 and "--profile" in capsys.readouterr().err
