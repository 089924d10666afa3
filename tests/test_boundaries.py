"""The house's boundaries, read from the code: the robot's package never imports the simulator
(only the entry points' wiring, emc/app.py, chooses the IO)."""
from __future__ import annotations

import ast
from pathlib import Path

EMC = Path(__file__).resolve().parents[1] / "emc"
# the entry points that choose the IO or read whole worlds: the runs, the course-map tool
# (`python -m emc.map`, whose worlds carry a scenario for the simulator: `--world` reads them),
# and the campaigns (`python -m emc.campaign`, which draws the worlds it runs)
WIRING = {EMC / "app.py", *(EMC / "map" / name for name in ("__main__.py", "show.py", "world.py", "twin.py")),
          EMC / "campaign" / "runs.py"}


def _imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            roots |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


def test_nothing_under_emc_but_the_wiring_imports_sim():
    offenders = [str(p.relative_to(EMC.parent)) for p in sorted(EMC.rglob("*.py"))
                 if p not in WIRING and "sim" in _imported_roots(p)]
    assert offenders == []


def test_the_check_sees_an_import_of_sim(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from sim.simulator import Simulator\n    return Simulator\n")
    assert "sim" in _imported_roots(probe)
