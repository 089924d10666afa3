"""Campaigns (`python -m emc.campaign`): the runs planned, each run's randomized draw, bad
input refused before anything runs, a failing run recorded and the campaign going on,
`--resume`, and the same per-run results on one worker and on two."""
from __future__ import annotations

import json

import numpy as np
import pytest

from emc.campaign import runs
from emc.campaign.runs import simulated
from emc.campaign.__main__ import EXIT_BAD_INPUT, main, run_campaign
from emc.global_map import FREE_RADIUS
from sim.fault_gen import unreachable
from sim.hospital_gen import generate_hospital
from sim.randomize import PICO_LASER, randomize_escape, randomize_hospital
from sim.rooms import generate_room
from sim.variants import hospital_2019_variants
from sim.world import parse_world

def test_plan_names_every_run_and_makes_every_fifth_hospital_a_2019_variant(tmp_path):
    world = tmp_path / "room.json"
    world.write_text(json.dumps(generate_room(3)))
    specs = runs.plan(2, 5, [str(world)], seed=10)
    assert [s.run for s in specs] == ["escape-00010", "escape-00011", "hospital-00010", "hospital-00011",
                                      "hospital-00012", "hospital-00013", "h2019-00014", "file-00000-room"]
    assert [s.family for s in specs].count("hospital_2019") == 1
    assert specs[-1].source == str(world)
    assert len({s.run for s in specs}) == len(specs)


def test_the_2019_variants_take_turns():
    # every fifth hospital is a variant of the 2019 map: five in a row are the five variants
    # (seed % 5 had picked the same one, "2019-rotated", for every run of a campaign)
    specs = [s for s in runs.plan(0, 25, []) if s.family == "hospital_2019"]
    drawn = [runs.world_of(s)[3]["variant"] for s in specs]
    assert sorted(drawn) == sorted(hospital_2019_variants())


@pytest.mark.parametrize("seed", range(6))
def test_a_randomized_hospital_keeps_every_requested_cabinet_reachable(seed):
    base = generate_hospital(seed) if seed % 3 else hospital_2019_variants()["2019-no-nodes"]
    data, order, drawn = randomize_hospital(base, seed, faults=seed % 2 == 1)
    again = randomize_hospital(base, seed, faults=seed % 2 == 1)
    assert (data, order, drawn) == again                       # deterministic in (world, seed)
    w = parse_world(data, "<test>", "hospital")               # the simulator's checks pass (start included)
    assert 2 <= len(order) <= min(5, len(base["cabinets"]))
    assert all(a != b for a, b in zip(order, order[1:]))
    assert unreachable(w, order, radius=FREE_RADIUS) == []
    assert set(drawn["shut_drawn"]) <= set(w.scenario.closed_doors)
    assert drawn["laser"] in ("2019", "pico") and drawn["profile"] in ("ideal", "pico")
    assert w.scenario.laser.beams == (PICO_LASER["beams"] if drawn["laser"] == "pico" else 1000)
    assert (w.scenario.faults is not None and len(drawn["faults"]) >= 1) if seed % 2 else drawn["faults"] == []


def test_randomized_boxes_keep_off_every_persons_way():
    """People walk through boxes (they are kinematic): a box drawn on a person's path made a world
    no hospital has (campaign h2019-00074: a box 0.02 m from the path of a 0.2 m person)."""
    from emc.segments import segment_distance
    from sim.randomize import PATH_CLEAR
    checked = 0
    for seed in range(60):
        base = hospital_2019_variants()["2019-rotated"] if seed % 2 else generate_hospital(seed % 7)
        data, _, drawn = randomize_hospital(base, seed)
        w = parse_world(data, "<test>", "hospital")
        added = w.scenario.objects[len(w.scenario.objects) - drawn["boxes"]:] if drawn["boxes"] else ()
        for box in added:
            edges = np.stack((box, np.roll(box, -1, axis=0)), axis=1)
            for person in w.scenario.people:
                path = np.asarray(person.path, dtype=float).reshape(-1, 2)
                legs = np.stack((path[:-1], path[1:]), axis=1) if len(path) > 1 else np.stack((path, path), axis=1)
                gap = segment_distance(edges[:, None, 0], edges[:, None, 1], legs[None, :, 0], legs[None, :, 1]).min()
                assert gap >= person.radius + PATH_CLEAR - 1e-9, (seed, box, gap)
                checked += 1
    assert checked >= 20     # boxes and people met often enough for this to say something


def test_randomized_hospitals_differ_from_seed_to_seed():
    base = hospital_2019_variants()["2019-no-nodes"]
    draws = [randomize_hospital(base, s)[2] for s in range(8)]
    assert len({json.dumps(d["start"], sort_keys=True) for d in draws}) == 8
    assert len({tuple(d["order"]) for d in draws}) > 1
    assert {d["laser"] for d in draws} == {"2019", "pico"}


def test_a_randomized_escape_room_keeps_its_room_and_draws_the_sensors():
    room = generate_room(4)
    data, drawn = randomize_escape(room, 4, faults=True)
    assert data["points"] == room["points"] and data["walls"] == room["walls"]
    assert data["scenario"]["start"] == room["scenario"]["start"]
    assert len(drawn["faults"]) == 1
    parse_world(data, "<test>", "escape")


@pytest.mark.parametrize("argv, problem", [
    (["--escape", "-1"], "--escape"),
    ([], "no runs asked for"),
    (["--escape", "1", "--workers", "0"], "--workers"),
    (["--escape", "1", "--seed", "-3"], "--seed"),
    (["--worlds", "no/such/world.json"], "does not exist"),
    (["--escape", "1", "--scheduler", "localhost"], "--scheduler"),
])
def test_bad_input_is_refused_with_exit_2_and_nothing_run(tmp_path, capsys, argv, problem):
    out = tmp_path / "out"
    assert main(argv + ["--out", str(out), "--no-progress"]) == EXIT_BAD_INPUT
    assert problem in capsys.readouterr().err
    assert not out.exists()


def test_an_out_folder_holding_runs_needs_resume(tmp_path, capsys):
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "escape-00000.json").write_text(json.dumps({"run": "escape-00000"}))
    assert main(["--escape", "1", "--out", str(tmp_path), "--no-progress"]) == EXIT_BAD_INPUT
    assert "--resume" in capsys.readouterr().err


def test_a_run_that_cannot_be_done_is_lost_with_its_traceback_and_the_campaign_goes_on(tmp_path):
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps({"points": [], "walls": [[0, 1]], "cabinets": []}))
    specs = runs.plan(1, 0, [str(broken)])
    records = run_campaign(specs, tmp_path / "out", workers=1)
    assert [r["run"] for r in records] == ["escape-00000", "file-00000-broken"]
    assert records[0]["success"] is True
    lost = records[1]
    assert lost["success"] is False and lost["reason"] == "aborted"
    assert "points" in lost["message"] and "Traceback" in lost["traceback"]
    assert json.loads((tmp_path / "out" / "runs" / "file-00000-broken.json").read_text())["reason"] == "aborted"


def test_a_world_file_handed_in_is_checked_before_anything_runs(tmp_path, capsys):
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps({"points": [{"x": 0, "y": 0}], "walls": [[0, 3]], "cabinets": []}))
    out = tmp_path / "out"
    assert main(["--escape", "1", "--worlds", str(broken), "--out", str(out), "--no-progress"]) == EXIT_BAD_INPUT
    assert "walls[0]" in capsys.readouterr().err
    assert not out.exists()


def test_a_stack_that_raises_gives_an_aborted_record_with_the_traceback(tmp_path, monkeypatch):
    from emc.drive.drive_controller import DriveController

    def broken_step(self, world):
        if world.time > 1.0:
            raise ZeroDivisionError("a bug in the drive")
    monkeypatch.setattr(DriveController, "step", broken_step)
    record = runs.run_one(runs.plan(1, 0, [])[0], str(tmp_path))
    assert record["success"] is False and record["reason"] == "aborted"
    assert "a bug in the drive" in record["traceback"]
    assert json.loads((tmp_path / "runs" / "escape-00000.json").read_text())["traceback"] == record["traceback"]


def test_resume_runs_only_the_runs_without_a_report(tmp_path):
    out = tmp_path / "out"
    specs = runs.plan(2, 0, [])
    first = run_campaign(specs, out, workers=1)
    kept = out / "runs" / "escape-00000.json"
    kept_text = kept.read_text()
    (out / "runs" / "escape-00001.json").unlink()
    kept.write_text(kept_text.replace('"finished"', '"finished" '))   # a mark: a run done again loses it
    second = run_campaign(specs, out, workers=1, resume=True)
    assert kept.read_text() != kept_text                                 # read back, not run again
    assert simulated(second[1]) == simulated(first[1])                  # the missing one run again, the same


def test_one_worker_and_two_give_the_same_runs(tmp_path):
    specs = runs.plan(2, 1, [])
    one = run_campaign(specs, tmp_path / "one", workers=1)
    two = run_campaign(specs, tmp_path / "two", workers=2)
    assert [simulated(r) for r in one] == [simulated(r) for r in two]
    hospital = one[2]
    assert hospital["family"] == "hospital" and hospital["bound_s"] > 0
    assert hospital["time_over_bound"] == pytest.approx(hospital["sim_time_s"] / hospital["bound_s"], rel=1e-3)
    assert len(hospital["localization_trace"]) >= hospital["sim_time_s"] / 2   # about one sample a second
    assert all((tmp_path / "one" / r["files"]["png"]).is_file() for r in one)


def test_the_command_writes_the_report_and_says_how_many_won(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["--escape", "2", "--out", str(out), "--workers", "1", "--no-progress"])
    said = capsys.readouterr().out
    records = [json.loads(p.read_text()) for p in sorted((out / "runs").glob("*.json"))]
    won = sum(r["success"] for r in records)
    assert code == (0 if won == 2 else 1)
    assert f"{won} of 2 runs won" in said
    for name in ("summary.md", "index.html"):
        assert (out / name).is_file()
    assert "escape-00001" in (out / "index.html").read_text()
    # an interrupted campaign's report is made again from its runs alone
    (out / "summary.md").unlink()
    (out / "index.html").unlink()
    assert main(["--report-only", "--out", str(out)]) == code
    assert (out / "summary.md").is_file() and "escape-00001" in (out / "index.html").read_text()


def test_report_only_without_runs_is_exit_2(tmp_path, capsys):
    assert main(["--report-only", "--out", str(tmp_path)]) == EXIT_BAD_INPUT
    assert "holds no run reports" in capsys.readouterr().err


def test_a_lost_run_is_filmed_with_record_failures(tmp_path):
    room = generate_room(1)
    room["scenario"]["time_limit"] = 2.0       # no escape in 2 s: lost by timeout
    path = tmp_path / "short.json"
    path.write_text(json.dumps(room))
    spec = runs.plan(0, 0, [str(path)])[0]
    record = runs.run_one(spec, str(tmp_path / "out"), record_failures=True)
    assert record["reason"] == "timeout"
    video = tmp_path / "out" / record["files"]["video"]
    assert video.is_file() and video.stat().st_size > 0
