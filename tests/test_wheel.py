"""A wheel built from the repository installs into a fresh virtual environment and runs a
shipped scenario by name from a folder that is not the repository (models and scenarios found
through the package)."""

from __future__ import annotations

import json
import os
import subprocess
import zipfile
from pathlib import Path

import pytest
from wheel_build import clean_env

REPO = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.slow


def _check(args: list[str], cwd: Path, timeout: float) -> subprocess.CompletedProcess:
    out = subprocess.run(args, cwd=cwd, env=clean_env(), capture_output=True, text=True,
                         timeout=timeout)
    assert out.returncode == 0, f"{args}: {out.stdout[-2000:]}\n{out.stderr[-4000:]}"
    return out


def test_the_wheel_holds_models_and_extensions_and_runs_from_anywhere(tmp_path, wheel_build):
    wheel = next((wheel_build / "dist").glob("apf_mj-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "apf_mj/models/ddmr_xl430/robot.xml" in names
    assert "apf_mj/models/castor_wmr/robot.xml" in names
    shipped = {f"apf_mj/{p.relative_to(REPO / 'apf_mj').as_posix()}"
               for p in (REPO / "apf_mj" / "scenarios").rglob("*.toml")}
    assert "apf_mj/scenarios/paper_b_env4.toml" in shipped and shipped <= set(names)
    assert not [n for n in names if n.endswith(".c")], "generated C in the wheel"
    assert any(n.startswith("apf_mj/sim/simulation.") and n.endswith((".so", ".pyd"))
               for n in names)
    assert "apf_mj/studio/session.py" in names

    env_dir = wheel_build / "env"
    bin_dir = env_dir / ("Scripts" if os.name == "nt" else "bin")

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    # a shipped scenario by its name: no checkout needed
    out = _check([str(bin_dir / "apf-mj"), "run", "paper_b_env1", "--out", "run", "--no-plot"],
                 elsewhere, 300)
    assert out.stdout.startswith("PASS")
    summary = json.loads((elsewhere / "run" / "summary.json").read_text())
    assert summary["reached"] and summary["collisions"] == 0
    listed = _check([str(bin_dir / "apf-mj"), "scenarios"], elsewhere, 120).stdout
    assert "paper_b_env4 " in listed and "failures/gnron " in listed
    version = _check([str(bin_dir / "apf-mj"), "--version"], elsewhere, 120).stdout
    assert version.startswith("apf-mj ") and "unknown" not in version
    where = _check([str(bin_dir / "python"), "-c",
                    "import apf_mj.sim.driver as l, apf_mj.sim.names as n; "
                    "print(l.COMPILED, n.MODELS_DIR)"],
                   elsewhere, 120).stdout.split()
    assert where[0] == "True" and str(env_dir) in where[1]
