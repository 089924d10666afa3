"""What a run leaves behind for its operator: videos people can share (H.264 MP4 read back
with PyAV, an animated GIF, any other suffix refused), the plots of `--plots`, `--help` with
the exit codes, an output folder that never mixes two runs, and a log without blank lines."""
from __future__ import annotations

import json

import numpy as np
import pytest

from emc import escape, hospital
from emc.app import EXIT_BAD_INPUT
from emc.run_log import nearest_obstacle

av = pytest.importorskip("av")


def test_a_hospital_run_records_h264_and_writes_its_plots(tmp_path, capsys):
    out, video = tmp_path / "out", tmp_path / "run.mp4"
    assert hospital.main(["0", "--out", str(out), "--record", str(video), "--record-speed", "4", "--plots"]) == 0
    said = capsys.readouterr()
    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        frames = sum(1 for _ in container.decode(video=0))
    report = json.loads((out / "hospital_report.json").read_text())
    # 20 frames a second of video, each 4 simulated seconds apart... of 20: sim time / (4 / 20)
    assert frames == pytest.approx(report["sim_time_s"] * 20 / 4, abs=2)
    assert f"video {video} (H.264)" in said.out
    for name in ("localization_error.png", "speed.png", "clearance.png"):
        png = out / "plots" / name
        assert png.is_file() and png.stat().st_size > 10_000, name
        assert str(png) in said.out
    assert "" not in said.err.splitlines()      # no stray blank lines in the run's log
    assert sorted(p.name for p in out.glob("visit_*.json")) == [p.stem + ".json" for p in sorted(out.glob("visit_*.png"))]
    assert all(".json" in p.name and p.name.count(".") == 2 for p in out.glob("visit_*.json"))  # t23.30.json


def test_an_escape_run_records_a_small_animated_gif(tmp_path):
    from PIL import Image
    gif = tmp_path / "run.gif"
    assert escape.main(["--out", str(tmp_path / "out"), "--record", str(gif), "--record-speed", "2", "--quiet"]) == 0
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames > 10
        assert image.size[0] <= 640


@pytest.mark.parametrize("name", ["run.avi", "run", "run.mkv"])
def test_a_video_of_another_kind_is_refused_with_exit_2_and_nothing_run(tmp_path, capsys, name):
    out = tmp_path / "out"
    assert escape.main(["--out", str(out), "--record", str(tmp_path / name)]) == EXIT_BAD_INPUT
    assert ".mp4 or .gif" in capsys.readouterr().err
    assert not (out / "escape_report.json").exists()


def test_a_bad_record_speed_is_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        escape.main(["--record-speed", "0"])
    assert exc.value.code == EXIT_BAD_INPUT


def test_help_gives_the_exit_codes(capsys):
    for entry in (escape.main, hospital.main):
        with pytest.raises(SystemExit) as exc:
            entry(["--help"])
        assert exc.value.code == 0
        text = capsys.readouterr().out
        assert "exit status:" in text and "0  won" in text and "2  bad input" in text


def test_an_earlier_runs_files_are_removed_from_out_first(tmp_path):
    out = tmp_path / "out"
    (out / "plots").mkdir(parents=True)
    stale = [out / "visit_07_cabinet_3_t99.00.json", out / "visit_07_cabinet_3_t99.00.png",
             out / "plots" / "speed.png", out / "hospital_end.png"]
    for path in stale:
        path.write_text("old")
    mine = out / "notes.txt"
    mine.write_text("the user's own file")
    assert escape.main(["--out", str(out), "--quiet"]) == 0
    assert not any(p.exists() for p in stale)
    assert mine.read_text() == "the user's own file"
    assert (out / "escape_end.png").is_file()


def test_nearest_obstacle_measures_from_the_footprint_not_the_centre():
    footprint = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])
    wall = np.array([[[0.5, -1.0], [0.5, 1.0]]])
    assert nearest_obstacle(footprint, wall, np.empty((0, 3))) == pytest.approx(0.4)
    person = np.array([[0.0, 0.9, 0.2]])        # 0.7 m from the front edge, minus the radius
    assert nearest_obstacle(footprint, wall, person) == pytest.approx(0.4)
    assert nearest_obstacle(footprint, np.empty((0, 2, 2)), person) == pytest.approx(0.5)
