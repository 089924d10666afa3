"""IR-SIM's bare simulator on the 2019 map, as the side-by-side anchor of benchmarks/scale.py.

IR-SIM is never a dependency of this project: its benchmark script
(`../shared/bench/irsim_hospital.py`) runs as a subprocess on the Python of a separate venv
that has `pip install ir-sim`, and prints its median step time and real-time factor.
"""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
IRSIM_SCRIPT = ROOT.parent / "shared" / "bench" / "irsim_hospital.py"
IRSIM_STEPS = 200                  # steps per IR-SIM run (its script's own default)
IRSIM_TIMEOUT_S = 300.0
RTF_LINE = re.compile(r"RTF\s+([0-9.]+)")  # "... median 2.56 ms/step, RTF 19.6 at 20 Hz"


class IrsimError(Exception):
    """IR-SIM could not be run, or printed no RTF."""


def check_irsim(python: str, script: str, python_from: str = "--irsim-python") -> str | None:
    """What is wrong with these IR-SIM options (one line), or None; python_from names where
    the Python came from."""
    if not Path(script).is_file():
        return f"--irsim-script {script}: no such file"
    if not (Path(python).is_file() and os.access(python, os.X_OK)):
        return f"{python_from} {python}: not an executable file"
    probe = subprocess.run([python, "-c", "import irsim"], capture_output=True, text=True)
    if probe.returncode != 0:
        return f"{python_from} {python}: cannot import irsim (pip install ir-sim in that venv)"
    return None


def irsim_rtf(python: str, script: str, steps: int = IRSIM_STEPS) -> float:
    """The real-time factor IR-SIM's script reports for its bare simulator on the 2019 map."""
    try:
        done = subprocess.run([python, script, str(steps)], capture_output=True, text=True,
                              timeout=IRSIM_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise IrsimError(f"no answer within {IRSIM_TIMEOUT_S:.0f} s") from None
    found = RTF_LINE.search(done.stdout)
    if done.returncode != 0 or found is None:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise IrsimError(f"exit {done.returncode}, no RTF printed ({tail})")
    return float(found.group(1))
