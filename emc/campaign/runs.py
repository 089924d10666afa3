"""A campaign's runs: what each one is (`RunSpec`), the list of them a command line asks for
(`plan`), and one whole headless run (`run_one`), which never raises.

A run is fully determined by its spec (family, seed, source, faults) and the robot's config:
the world is drawn from the seed (sim/randomize.py) and the simulator is seeded with it, so
the same spec gives the same record on one worker, on many, or on a Dask cluster (only
`wall_time_s`, `tick_ms` and `rtf`, which are measured, differ).
"""
from __future__ import annotations

import json
import math
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path

from emc.config import load_config

FAMILIES = ("escape", "hospital", "hospital_2019", "file")
VARIANT_SHARE = 5          # of the --hospital runs, every fifth is a 2019 variant
RUNS_DIR = "runs"
MEASURED_KEYS = ("wall_time_s", "tick_ms", "rtf")   # measured on the worker's clock, not simulated


@dataclass(frozen=True)
class RunSpec:
    run: str                   # id: the stem of its files in OUT/runs/
    family: str                # one of FAMILIES
    seed: int                  # draws the world (generated families), the randomization and the simulator
    source: str | None = None  # family "file": the world file's path
    faults: bool = False       # also draw faults
    config: str | None = None  # the robot's config override (TOML), as `--config`


def plan(escape: int, hospital: int, files: list[str], seed: int = 0, faults: bool = False,
         config: str | None = None) -> list[RunSpec]:
    """The runs asked for: `escape` generated rooms and `hospital` hospitals (every
    VARIANT_SHARE-th of them a variant of the 2019 map), seeds from `seed` on, then each file."""
    specs = [RunSpec(f"escape-{seed + k:05d}", "escape", seed + k, None, faults, config) for k in range(escape)]
    for k in range(hospital):
        family = "hospital_2019" if k % VARIANT_SHARE == VARIANT_SHARE - 1 else "hospital"
        prefix = "h2019" if family == "hospital_2019" else "hospital"
        specs.append(RunSpec(f"{prefix}-{seed + k:05d}", family, seed + k, None, faults, config))
    for k, path in enumerate(files):
        specs.append(RunSpec(f"file-{k:05d}-{Path(path).stem}", "file", seed + k, str(path), faults, config))
    return specs


def world_of(spec: RunSpec) -> tuple[dict, str, list[int], dict]:
    """(world dict, challenge, cabinet order, what was drawn) of a run."""
    from sim import randomize
    if spec.family == "escape":
        from sim.rooms import generate_room
        world, drawn = randomize.randomize_escape(generate_room(spec.seed), spec.seed, spec.faults)
        return world, "escape", [], drawn
    if spec.family == "hospital":
        from sim.hospital_gen import generate_hospital
        base = generate_hospital(spec.seed)
    elif spec.family == "hospital_2019":
        from sim.variants import hospital_2019_variants
        variants = hospital_2019_variants()
        # the variant family's seeds are VARIANT_SHARE apart (every fifth hospital): step through
        # the variants with them (seed % 5 would pick the same variant every time)
        name = sorted(variants)[(spec.seed // VARIANT_SHARE) % len(variants)]
        base = variants[name]
    else:
        base = check_world_file(spec.source)
        if "cabinets" not in base:
            world, drawn = randomize.randomize_escape(base, spec.seed, spec.faults)
            return world, "escape", [], drawn
    world, order, drawn = randomize.randomize_hospital(base, spec.seed, spec.faults)
    if spec.family == "hospital_2019":
        drawn["variant"] = name
    return world, "hospital", order, drawn


def check_world_file(path: str) -> dict:
    """The world dict of a file handed in, checked as the entry points check theirs (a
    hospital if it has cabinets, else an escape room); ValueError naming its problem."""
    from sim.world import load_world
    from emc.global_map import WorldFileError
    try:
        text = Path(path).read_text(encoding="utf-8")
        data = json.loads(text)
    except (OSError, ValueError) as exc:
        raise ValueError(f"--worlds: {path}: {exc}") from None
    challenge = "hospital" if isinstance(data, dict) and "cabinets" in data else "escape"
    try:
        load_world(path, challenge)
    except WorldFileError as exc:
        raise ValueError(str(exc)) from None
    return data


def bound_of(world, challenge: str, order: list[int]) -> float | None:
    """The physical bound (s) of a checked world: its shortest route at PICO's top speed, 0.71 m/s."""
    if challenge == "escape":
        from sim.bound import escape_bound
        bound = float(escape_bound(world)["bound_s"])
    else:
        from sim.hospital_bound import hospital_bound
        bound = float(hospital_bound(world, order)["bound_s"])
    return bound if math.isfinite(bound) else None   # no route at all: no bound


def run_one(spec: RunSpec, out_dir: str, record_failures: bool = False) -> dict:
    """One whole run of `spec`: its record (the contract's run report and the campaign's keys,
    emc/campaign/summary.py), written to OUT/runs/<run>.json with the end PNG beside it. A
    run that cannot be drawn, or whose stack raises, is a lost one with its traceback; this
    never raises (a campaign goes on)."""
    from emc.app import run_trial
    from sim.world import parse_world

    runs = Path(out_dir) / RUNS_DIR
    runs.mkdir(parents=True, exist_ok=True)
    png = runs / f"{spec.run}.png"
    record: dict = {"run": spec.run, "family": spec.family, "spec": asdict(spec)}
    try:
        config = load_config(spec.config)
        data, challenge, order, drawn = world_of(spec)
        world = parse_world(data, f"{spec.run}.json", challenge)
        bound = bound_of(world, challenge, order)
        trial = run_trial(challenge, world, spec.seed, config, order, end_png=png)
        if not trial.report["success"] and record_failures:
            # runs are deterministic: the lost one again, filmed (only failures pay for video)
            video = runs / f"{spec.run}.mp4"
            run_trial(challenge, world, spec.seed, config, order, record=video)
            record["video"] = video.name
        record.update(trial.report, randomized=drawn, bound_s=bound,
                      localization_trace=trial.localization_trace)
    except Exception as exc:  # noqa: BLE001 - a campaign records every failure and goes on
        return lost_record(spec, out_dir, "the run could not be done", exc)
    return finish_record(record, runs, png)


def lost_record(spec: RunSpec, out_dir: str | Path, what: str, exc: BaseException) -> dict:
    """The record (written) of a run that failed outside the stack's own loop: `what` failed,
    with `exc`'s traceback (the run could not be drawn or set up, or its worker died)."""
    runs = Path(out_dir) / RUNS_DIR
    runs.mkdir(parents=True, exist_ok=True)
    record = {"run": spec.run, "family": spec.family, "spec": asdict(spec),
              "challenge": "escape" if spec.family == "escape" else "hospital", "world": spec.source or spec.run,
              "seed": spec.seed, "success": False, "reason": "aborted", "sim_time_s": 0.0, "wall_time_s": 0.0,
              "ticks": 0, "collisions": 0, "message": f"{what}: {type(exc).__name__}: {exc}",
              "traceback": "".join(traceback.format_exception(exc)), "bound_s": None, "randomized": {},
              "localization_trace": []}
    return finish_record(record, runs, runs / f"{spec.run}.png")


def simulated(record: dict) -> dict:
    """A record without its MEASURED_KEYS: what must be the same for the same spec, on any worker."""
    return {k: v for k, v in record.items() if k not in MEASURED_KEYS}


def finish_record(record: dict, runs: Path, png: Path) -> dict:
    """Add the derived keys and the file links, and write the record."""
    bound, t = record.get("bound_s"), record.get("sim_time_s") or 0.0
    record["time_over_bound"] = round(t / bound, 4) if bound else None
    wall = record.get("wall_time_s") or 0.0
    record["rtf"] = round(t / wall, 2) if wall > 0 else None
    video = record.pop("video", None)
    record["files"] = {"report": f"{RUNS_DIR}/{record['run']}.json",
                       "png": f"{RUNS_DIR}/{png.name}" if png.exists() else None,
                       "video": f"{RUNS_DIR}/{video}" if video else None}
    (runs / f"{record['run']}.json").write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    return record


def load_records(out_dir: str | Path) -> dict[str, dict]:
    """The records already in OUT/runs (for --resume), by run id; unreadable ones are left out
    (their runs are done again)."""
    found: dict[str, dict] = {}
    for path in sorted((Path(out_dir) / RUNS_DIR).glob("*.json")):
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(record, dict) and record.get("run") == path.stem:
            found[path.stem] = record
    return found
