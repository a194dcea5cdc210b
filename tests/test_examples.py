"""The README's own controller (examples/pure_pursuit.py), used as a user would: copied to a
folder outside the repository and run through the Python API, ``apf-mj run --controller``, a
registered kind under pytest and ``apf-mj sweep`` over one of its own parameters."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
ENV4 = REPO / "scenarios" / "paper_b_env4.toml"
BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def user_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("user")
    for name in ("pure_pursuit.py", "pursuit_env4.toml", "conftest.py"):
        shutil.copy(EXAMPLES / name, folder / name)
    return folder


def _run(args: list[str], cwd: Path, timeout: float = 240) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(cwd)}
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


def test_the_python_api_runs_it_and_its_first_observation_is_the_robots_own(user_dir):
    code = f"""
import json, apf_mj
from pure_pursuit import PurePursuit, PursuitParams
seen = []
class Watch(PurePursuit):
    def step(self, obs):
        if not seen:
            seen.append(obs)
        return super().step(obs)
s = apf_mj.load_scenario({str(ENV4)!r})
r = apf_mj.run_scenario(s, controller=Watch(PursuitParams(cruise_mps=0.08)))
o = seen[0]
print(json.dumps({{"reached": r.summary["reached"], "collisions": r.summary["collisions"],
    "counts": [type(c).__name__ for c in o.encoder_counts], "gyro": type(o.gyro_radps).__name__,
    "obstacles": len(o.obstacles), "modes": list(r.trace.modes)}}))
"""
    out = _run([sys.executable, "-c", code], user_dir)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["reached"] and got["collisions"] == 0
    assert got["counts"] == ["int", "int"] and got["gyro"] == "float"
    assert got["obstacles"] == 4
    assert {"pursue", "avoid", "arrived"} <= set(got["modes"])


def test_apf_mj_run_with_an_import_path_writes_its_diagnostics(user_dir):
    out_dir = user_dir / "run"
    out = _run([str(BIN / "apf-mj"), "run", str(ENV4), "--controller",
                "pure_pursuit:PurePursuit", "--set", "controller.cruise_mps=0.08",
                "--out", str(out_dir)], user_dir)
    assert out.returncode == 0, out.stderr + out.stdout
    assert "its keys" in out.stderr and "dropped" in out.stderr  # the one-line note
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["passed"] and summary["controller"] == "pure_pursuit:PurePursuit"
    assert summary["scenario"]["controller"]["cruise_mps"] == 0.08
    assert (out_dir / "plots.png").stat().st_size > 10_000
    with open(out_dir / "run.mcap", "rb") as f:
        modes = {json.loads(m.data)["mode"]["name"] for _, _, m in make_reader(f).iter_messages(
            topics=["/telemetry"])}
    assert {"avoid", "pursue", "arrived"} <= modes


def test_a_registered_kind_in_a_scenario_file_runs_under_pytest(user_dir):
    out = _run([str(BIN / "pytest"), "-q", "-p", "no:cacheprovider", "pursuit_env4.toml"],
               user_dir)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "5 passed" in out.stdout


def test_a_sweep_over_one_of_its_own_parameters(user_dir):
    out_dir = user_dir / "sweep"
    out = _run([str(BIN / "apf-mj"), "sweep", str(ENV4), "--controller",
                "pure_pursuit.py:PurePursuit", "--grid", "controller.push_gain=0.1,0.3",
                "--seeds", "0-1", "--workers", "2", "--out", str(out_dir)], user_dir)
    assert out.returncode == 0, out.stderr + out.stdout
    rows = [json.loads(line) for line in (out_dir / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 4
    assert {r["cell"]["controller.push_gain"] for r in rows} == {0.1, 0.3}
    assert all(r["error"] is None and r["summary"]["controller"] == "pure_pursuit.py:PurePursuit"
               for r in rows)


def test_stepping_a_simulation_by_hand_from_outside_the_repository(tmp_path):
    shutil.copy(EXAMPLES / "step_by_hand.py", tmp_path / "step_by_hand.py")
    out = _run([sys.executable, "step_by_hand.py", str(ENV4), "--seed", "1"], tmp_path)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[-1].startswith("PASS: goal error") and len(lines) >= 5
    assert lines[0].startswith("t =  10.0 s  odometry (")
