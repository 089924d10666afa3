"""benchmarks/scale.py's own logic (no timing is asserted: speed is the benchmark's to print):
the growth exponent, which perceptor steps count as tracking, reading IR-SIM's figure, and
bad IR-SIM options refused before anything runs."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import CONFIG
from emc.geometry import Pose
from emc.perceptor.perceptor import Perceptor
from emc.world_model import Mode, WorldModel

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("benchmarks_scale", ROOT / "benchmarks" / "scale.py")
scale = sys.modules.setdefault("benchmarks_scale", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(scale)


def test_growth_exponent_recovers_a_power_law():
    faces = [100, 300, 1000, 3000]
    assert scale.growth_exponent(faces, [2e-3 * f ** 0.7 for f in faces]) == pytest.approx(0.7)
    assert scale.growth_exponent(faces, [5e-3] * 4) == pytest.approx(0.0, abs=1e-12)
    # least squares: one outlier pulls the slope, it does not decide it
    assert 0.9 < scale.growth_exponent(faces, [1.0 * f for f in faces[:3]] + [2.0 * faces[3]]) < 1.3


class _Idle(Perceptor):
    """A perceptor whose step does nothing: only the wrapper's bookkeeping is under test."""

    def step(self, world: WorldModel) -> None:
        pass


class _Other:
    def step(self, world: WorldModel) -> None:
        pass


def test_only_fitted_execute_steps_on_a_new_scan_count_as_tracking():
    log = scale.TickLog()
    perceptor = scale.TimedBlock(_Idle(CONFIG), log, first=True)
    other = scale.TimedBlock(_Other(), log, first=False)
    world = WorldModel()
    cases = [  # (laser_is_new, fitted, mode) -> tracking?
        ((True, False, Mode.PC_MODE_FIT), False),
        ((True, True, Mode.MODE_EXECUTE), True),
        ((False, True, Mode.MODE_EXECUTE), False),
        ((True, True, Mode.MODE_IDLE), False),
        ((True, True, Mode.MODE_EXECUTE), True),
    ]
    for (new, fitted, mode), _ in cases:
        world.laser_is_new, world.perceptor_mode = new, mode
        world.map_from_zero = Pose() if fitted else None
        perceptor.step(world)
        other.step(world)  # never tracking: not the perceptor
    assert len(log.tracking) == sum(tracked for _, tracked in cases)
    assert len(log.starts) == len(log.compute) == len(cases)  # one tick per step of the first block
    assert len(log.ticks()) == len(cases) - 1
    assert np.all(np.array(log.ticks()) >= 0.0) and all(c >= 0.0 for c in log.compute)


def _fake_python(tmp_path: Path, body: str) -> tuple[str, str]:
    script = tmp_path / "irsim_bench.py"
    script.write_text(body)
    return sys.executable, str(script)


def test_irsim_rtf_reads_the_scripts_figure(tmp_path):
    python, script = _fake_python(tmp_path, "import sys\nprint('irsim 2.12 hospital_2019 (56 segments, 1000 beams): "
                                            "median 2.56 ms/step, RTF 19.6 at 20 Hz', sys.argv[1])\n")
    assert scale.irsim_rtf(python, script) == pytest.approx(19.6)


def test_irsim_rtf_failing_or_silent_script_is_an_error(tmp_path):
    python, script = _fake_python(tmp_path, "import sys\nprint('no figure here')\nsys.exit(3)\n")
    with pytest.raises(scale.IrsimError, match="exit 3"):
        scale.irsim_rtf(python, script)


def test_bad_irsim_python_exits_2_with_one_line_before_running(tmp_path, capsys):
    missing = tmp_path / "no-python"
    assert scale.main(["--irsim-python", str(missing)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.strip().count("\n") == 0 and str(missing) in err and "--irsim-python" in err


def test_bad_irsim_python_from_the_environment_is_named_as_such(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(scale.IRSIM_ENV, str(tmp_path / "nothing"))
    assert scale.main([]) == 2
    assert "$IRSIM_PYTHON" in capsys.readouterr().err


def test_python_without_irsim_is_refused(tmp_path, capsys):
    python = tmp_path / "python"          # an interpreter on which every import fails
    python.write_text("#!/bin/sh\nexit 1\n")
    python.chmod(0o755)
    script = tmp_path / "bench.py"
    script.write_text("print('RTF 1.0')\n")
    assert scale.main(["--irsim-python", str(python), "--irsim-script", str(script)]) == 2
    assert "cannot import irsim" in capsys.readouterr().err


def test_missing_irsim_script_is_refused(tmp_path, capsys):
    assert scale.main(["--irsim-python", sys.executable, "--irsim-script", str(tmp_path / "none.py")]) == 2
    err = capsys.readouterr().err
    assert "--irsim-script" in err and "no such file" in err
