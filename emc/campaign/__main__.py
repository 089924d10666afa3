"""python -m emc.campaign: many randomized headless runs, and a report people read.

    python -m emc.campaign --escape 500 --hospital 500 --workers 2 --out DIR
    python -m emc.campaign --worlds maps/ --out DIR --scheduler tcp://HOST:8786

Writes OUT/runs/<run>.json (each run's report, emc/campaign/runs.py) and its end PNG,
OUT/summary.md, OUT/plots/*.png and OUT/index.html. Runs go through the
concurrent.futures interface: a local process pool (`--workers`), or a Dask distributed
cluster (`--scheduler`; `pip install .[campaign]`, every worker with this project
installed). `--resume` keeps the runs whose reports are already in OUT.

Exit status: 0 every run won, 1 some run lost, 2 bad input (nothing was run).
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import os
import shlex
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from emc.campaign.runs import RUNS_DIR, RunSpec, check_world_file, load_records, lost_record, plan, run_one
from emc.config import ConfigError, load_config

EXIT_WON, EXIT_LOST, EXIT_BAD_INPUT = 0, 1, 2
MAX_RUNS = 1_000_000


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line and exit 2, as the other entry points
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {message}\n")


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m emc.campaign", description=__doc__.split("\n\n")[0],
                epilog="exit status: 0 every run won, 1 some run lost, 2 bad input (nothing was run)")
    p.add_argument("--escape", type=int, default=0, metavar="N", help="generated escape rooms (2019 rules)")
    p.add_argument("--hospital", type=int, default=0, metavar="N",
                   help="generated hospitals; every fifth a variant of the 2019 map")
    p.add_argument("--worlds", nargs="+", default=[], metavar="PATH", help="world files, or folders of them (*.json)")
    p.add_argument("--seed", type=int, default=0, help="first seed (run k uses seed + k; default 0)")
    p.add_argument("--faults", action="store_true", help="also draw faults into every run")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local worker processes")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler (tcp://host:port) instead of the local pool")
    p.add_argument("--out", required=True, help="folder for the reports, pictures, summary.md, plots and index.html")
    p.add_argument("--resume", action="store_true", help="skip the runs whose reports are already in --out")
    p.add_argument("--record-failures", action="store_true", help="film every lost run again as OUT/runs/<run>.mp4")
    p.add_argument("--config", help="robot config override (TOML), as for the entry points")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--report-only", action="store_true",
                   help="run nothing: write summary.md, the plots and index.html from the reports in --out "
                        "(an interrupted campaign's, say)")
    return p


def _world_files(paths: list[str]) -> list[str]:
    """The world files named, folders expanded to their *.json (sorted); missing ones are bad input."""
    out: list[str] = []
    for path in map(Path, paths):
        if path.is_dir():
            found = sorted(str(p) for p in path.glob("*.json"))
            if not found:
                raise ValueError(f"--worlds: {path} holds no *.json world file")
            out += found
        elif path.is_file():
            out.append(str(path))
        else:
            raise ValueError(f"--worlds: {path} does not exist")
    return out


def check(args: argparse.Namespace) -> list[RunSpec]:
    """The runs the arguments ask for; ValueError naming the problem (bad input)."""
    for name in ("escape", "hospital"):
        if not 0 <= getattr(args, name) <= MAX_RUNS:
            raise ValueError(f"--{name}: expected 0 to {MAX_RUNS} runs, got {getattr(args, name)}")
    if args.seed < 0:
        raise ValueError(f"--seed: expected a seed of 0 or more, got {args.seed}")
    if args.workers < 1:
        raise ValueError(f"--workers: expected 1 or more, got {args.workers}")
    if args.scheduler is not None and "://" not in args.scheduler:
        raise ValueError(f"--scheduler: expected an address like tcp://127.0.0.1:8786, got {args.scheduler!r}")
    if args.config is not None:
        try:
            load_config(args.config)
        except ConfigError as exc:
            raise ValueError(str(exc)) from None
    files = _world_files(args.worlds)
    for path in files:   # a world handed in is checked before anything runs
        check_world_file(path)
    specs = plan(args.escape, args.hospital, files, args.seed, args.faults, args.config)
    if not specs:
        raise ValueError("no runs asked for: give --escape N, --hospital N or --worlds PATH")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out: {out} is a file, not a folder")
    if not args.resume and load_records(out):
        raise ValueError(f"--out: {out} already holds run reports: give --resume to go on with them, "
                         "or another folder")
    return specs


@contextmanager
def executor(workers: int, scheduler: str | None) -> Iterator[cf.Executor]:
    """A concurrent.futures executor: a local process pool, or a Dask cluster's."""
    if scheduler is None:
        with cf.ProcessPoolExecutor(max_workers=workers) as pool:
            yield pool
        return
    try:
        from distributed import Client
    except ImportError:
        raise RuntimeError("--scheduler needs Dask's distributed: pip install .[campaign]") from None
    with Client(scheduler) as client:
        # pure=False: two runs are never one task, whatever their arguments look like
        with client.get_executor(pure=False) as pool:
            yield pool


class Progress:
    """A progress bar (tqdm) with the wins and losses so far; silent without tqdm or when off."""

    def __init__(self, total: int, done: int, enabled: bool):
        self.won = self.lost = 0
        self.bar = None
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, initial=done, unit="run", dynamic_ncols=True, file=sys.stderr)

    def add(self, record: dict) -> None:
        if record.get("success"):
            self.won += 1
        else:
            self.lost += 1
        if self.bar is not None:
            self.bar.set_postfix_str(f"won {self.won}, lost {self.lost}", refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_campaign(specs: list[RunSpec], out: Path, workers: int = 1, scheduler: str | None = None,
                 resume: bool = False, record_failures: bool = False, progress: bool = False) -> list[dict]:
    """Every run's record, in the order of `specs` (resumed ones read back from `out`)."""
    (out / RUNS_DIR).mkdir(parents=True, exist_ok=True)
    kept = load_records(out) if resume else {}
    records = {s.run: kept[s.run] for s in specs if s.run in kept}
    todo = [s for s in specs if s.run not in records]
    bar = Progress(len(specs), len(records), progress)
    try:
        with executor(workers, scheduler) as pool:
            futures = {pool.submit(run_one, s, str(out), record_failures): s for s in todo}
            for future in cf.as_completed(futures):
                spec = futures[future]
                try:
                    record = future.result()
                except Exception as exc:  # noqa: BLE001 - a worker lost (killed, out of memory): that run is lost
                    record = lost_record(spec, out, "the worker failed", exc)
                records[spec.run] = record
                bar.add(record)
    finally:
        bar.close()
    return [records[s.run] for s in specs]


def write_report(records: list[dict], out: Path, command: str) -> list[Path]:
    """summary.md, the plots (when matplotlib is there) and index.html."""
    from emc.campaign.page import write_index
    from emc.campaign.summary import write_summary
    written = [write_summary(records, out, command)]
    try:
        from emc.campaign.plots import write_plots
        written += write_plots(records, out)
    except RuntimeError as exc:  # matplotlib is an optional extra: the rest of the report stands
        print(f"campaign: no plots: {exc}", file=sys.stderr)
    written.append(write_index(records, out))
    return written


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parser().parse_args(argv)
    out = Path(args.out)
    if args.report_only:
        records = [r for _, r in sorted(load_records(out).items())]
        if not records:
            print(f"campaign: --report-only: {out / RUNS_DIR} holds no run reports", file=sys.stderr)
            return EXIT_BAD_INPUT
        return _report_and_verdict(records, out, argv)
    try:
        specs = check(args)
    except ValueError as exc:
        print(f"campaign: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    records = run_campaign(specs, out, args.workers, args.scheduler, args.resume, args.record_failures,
                           progress=not args.no_progress)
    return _report_and_verdict(records, out, argv)


def _report_and_verdict(records: list[dict], out: Path, argv: list[str]) -> int:
    command = "python -m emc.campaign " + " ".join(shlex.quote(a) for a in argv)
    write_report(records, out, command)
    won = sum(1 for r in records if r.get("success"))
    print(f"campaign: {won} of {len(records)} runs won; report {out / 'summary.md'}, page {out / 'index.html'}")
    return EXIT_WON if won == len(records) else EXIT_LOST


if __name__ == "__main__":
    sys.exit(main())
