"""``apf-mj benchmark``: the files it writes, identical rows when run twice, resuming a killed
benchmark, a user's controller and folder in the table, and one-line errors before any run."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from apf_mj.cli import main
from apf_mj.errors import UsageError
from apf_mj.experiments.benchmark import benchmark
from apf_mj.experiments.scenario import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
SMALL = dict(families="forest,crossings", controllers="apf_robust,apf_force", worlds=2,
             seeds=[0], workers=2, stills=1)


def _rows(out: Path) -> list[dict]:
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    for r in rows:
        r.pop("wall_time_s")
        r["summary"].pop("wall_time_s")
        r["summary"].pop("real_time_factor")
    return sorted(rows, key=lambda r: (r["family"], r["world"], r["controller"], r["seed"]))


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "a"
    rows = benchmark(out=out, **SMALL)
    return out, rows


def test_it_writes_the_table_the_worlds_and_the_stills(first):
    out, rows = first
    assert len(rows) == 2 * 2 * 2  # families x worlds x controllers (one seed)
    assert [(r["family"], r["controller"]) for r in rows[:2]] == [
        ("forest", "apf_robust"), ("forest", "apf_force")]
    for r in rows:
        assert set(r) >= {"family", "world", "controller", "seed", "summary", "difficulty"}
        assert (out / r["world_file"]).is_file()
    board = (out / "leaderboard.md").read_text()
    assert "apf-mj benchmark forest,crossings --controllers apf_robust,apf_force" in board
    assert "### forest" in board and "### crossings" in board
    assert (out / "leaderboard.png").stat().st_size > 10_000
    assert json.loads((out / "benchmark.json").read_text())["worlds"] == 2
    if any(not r["summary"]["passed"] for r in rows):
        stills = list((out / "failures").glob("*/*/plots.png"))
        assert len(stills) == 1
        assert "Rerun from this folder: `apf-mj run worlds/" in board


def test_the_same_benchmark_twice_gives_identical_rows(first, tmp_path):
    out, _ = first
    again = tmp_path / "b"
    benchmark(out=again, **SMALL)
    assert _rows(again) == _rows(out)


def test_a_killed_benchmark_resumes(first, tmp_path):
    out, _ = first
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "apf_mj.cli", "benchmark", "forest,crossings", "--controllers",
           "apf_robust,apf_force", "--worlds", "2", "--seeds", "0", "--workers", "1",
           "--stills", "1", "--quiet", "--out", str(killed)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    results = killed / "results.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (
            not results.exists() or len(results.read_text().splitlines()) < 2):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(results.read_text().splitlines())
    assert 2 <= done < 8
    with results.open("a") as f:
        f.write('{"family": "forest", "wor')  # a line cut short by the kill
    assert main(cmd[3:]) == 0
    assert _rows(killed) == _rows(out)


def test_a_users_controller_and_folder_enter_the_table(tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    shutil.copy(ROOT / "scenarios" / "paper_b_env1.toml", folder)
    shutil.copy(ROOT / "scenarios" / "paper_b_env4.toml", folder)
    rows = benchmark(str(folder), f"apf_robust,{ROOT / 'examples' / 'pure_pursuit.py'}"
                     ":PurePursuit", worlds=5, seeds=[0], out=tmp_path / "o", workers=1,
                     stills=0)
    assert {r["family"] for r in rows} == {"mine"}
    assert {r["world"] for r in rows} == {"paper_b_env1", "paper_b_env4"}
    assert len(rows) == 4 and all(r["error"] is None for r in rows)
    assert "pure_pursuit.py:PurePursuit" in (tmp_path / "o" / "leaderboard.md").read_text()


ROOM = """\
name = "room"
robot = "ddmr_xl430"
duration_s = 1.0

[goal]
x_m = 2.0
y_m = 0.0

[controller]
kind = "apf_force"
max_speed_mps = 0.05

[[obstacles]]
x_m = 1.0
y_m = 0.5
radius_m = 0.1
"""


def test_controller_parameters_from_the_file_and_from_params(tmp_path):
    """A folder family keeps its file's [controller] keys for the kind it names; ``params``
    set a controller's parameters (after the file's), recorded in the rows, the definition,
    the command line and the reruns; other parameters make another benchmark."""
    from apf_mj.experiments.benchmark.report import rerun_command

    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "room.toml").write_text(ROOM)
    out = tmp_path / "o"
    args = dict(worlds=1, seeds=[0], out=out, workers=1, stills=0)
    params = ["apf_force.k_att=2", "apf_robust.max_speed_mps=0.07"]
    rows = benchmark(str(folder), "apf_force,apf_robust", params=params, **args)
    ran = {r["controller"]: r["summary"]["scenario"]["controller"] for r in rows}
    assert ran["apf_force"]["max_speed_mps"] == 0.05 and ran["apf_force"]["k_att"] == 2
    assert ran["apf_robust"]["max_speed_mps"] == 0.07
    by = {r["controller"]: r for r in rows}
    assert by["apf_force"]["params"] == ["controller.k_att=2"]
    assert rerun_command(by["apf_robust"], "x").endswith(
        "--set controller.max_speed_mps=0.07 --out x")
    spec = json.loads((out / "benchmark.json").read_text())
    assert spec["params"] == {"apf_force": {"k_att": 2}, "apf_robust": {"max_speed_mps": 0.07}}
    board = (out / "leaderboard.md").read_text()
    assert "--set apf_force.k_att=2 --set apf_robust.max_speed_mps=0.07" in board
    with pytest.raises(UsageError, match="its 'params' entry differs"):
        benchmark(str(folder), "apf_force,apf_robust", params=["apf_force.k_att=3"], **args)
    # the same benchmark resumes (nothing to run)
    again = benchmark(str(folder), "apf_force,apf_robust", params=params[::-1], **args)
    assert [r["summary"] for r in again] == [r["summary"] for r in rows]


@pytest.mark.parametrize(("params", "needle"), [
    (["apf_robust.max_sped_mps=1"], "--set apf_robust.max_sped_mps=1: controller.max_sped_mps: "
     "expected one of the keys"),
    (["apf_robust.max_sped_mps=1"], "(did you mean 'max_speed_mps'?)"),
    (["apf_robust.max_speed_mps=-1"], "--set apf_robust.max_speed_mps=-1: "
     "controller.max_speed_mps: expected a finite number > 0, got -1"),
    (["apf_robst.max_speed_mps=1"], "--set apf_robst.max_speed_mps=1: expected NAME.key=value "
     "with NAME one of the --controllers (apf_robust), got 'apf_robst' (did you mean "
     "'apf_robust'?)"),
    (["max_speed_mps=1"], "--set max_speed_mps=1: expected NAME.key=value"),
    (["apf_robust.map=sensed"], "the benchmark sets the kind (--controllers) and the map (--map)"),
    (["apf_robust.max_speed_mps=1", "apf_robust.max_speed_mps=2"], "got 'max_speed_mps' of "
     "'apf_robust' twice"),
])
def test_bad_controller_parameters_exit_2_with_one_line(tmp_path, capsys, params, needle):
    out = tmp_path / "out"
    sets = [w for p in params for w in ("--set", p)]
    assert main(["benchmark", "forest", "--controllers", "apf_robust", *sets, "--worlds", "1",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(("args", "needle"), [
    (["mazes", "--controllers", "apf_robust"], "FAMILIES: 'mazes': expected one of forest"),
    (["forest", "--controllers", "apf_rob"], "--controllers apf_rob: controller.kind"),
    (["forst", "--controllers", "apf_robust"], "(no such folder) (did you mean 'forest'?)"),
    (["forest", "--controllers", "apf_robus"], "got 'apf_robus' (did you mean 'apf_robust'?)"),
    (["forest", "--controllers", "apf_robust,"], "--controllers: expected controllers"),
    (["forest", "--controllers", "apf_robust", "--seeds", "3-1"], "--seeds"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "out"
    assert main(["benchmark", *args, "--worlds", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_library_errors():
    with pytest.raises(UsageError, match="^worlds: expected an integer >= 1, got 0$"):
        benchmark("forest", "apf_robust", worlds=0, out="/nonexistent/never")
    with pytest.raises(ScenarioError, match="controller.kind"):
        benchmark("forest", "nope", worlds=1, out="/nonexistent/never")


def test_another_benchmark_in_the_folder_is_refused(first):
    out, _ = first
    with pytest.raises(UsageError, match="describes a different benchmark"):
        benchmark(out=out, **{**SMALL, "controllers": "apf_robust"})


CRASH = '''import os
import apf_mj


class Crash(apf_mj.Controller):
    def step(self, obs):
        os._exit(3)
'''


def test_a_controller_that_kills_its_worker_is_a_row_not_the_end(tmp_path, monkeypatch, capsys):
    (tmp_path / "crash.py").write_text(CRASH)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    code = main(["benchmark", "forest", "--controllers", "crash.py:Crash,apf_robust",
                 "--worlds", "1", "--seeds", "0", "--workers", "1", "--quiet",
                 "--out", str(out)])
    assert code == 1  # a run's worker crashed; the others and the table stand
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    crashed = [r for r in rows if r["error"]]
    assert len(crashed) == 1 and crashed[0]["error"].startswith("worker crashed")
    # the file controller is recorded by its absolute path: the rerun works from anywhere
    assert crashed[0]["controller"] == f"{tmp_path / 'crash.py'}:Crash"
    assert (out / "leaderboard.md").is_file() and (out / "leaderboard.png").is_file()
    assert "2 runs, 1 errors" in capsys.readouterr().out


def test_two_families_of_one_name_are_refused(tmp_path, capsys):
    for parent in ("a", "b"):
        (tmp_path / parent / "mine").mkdir(parents=True)
        shutil.copy(ROOT / "scenarios" / "paper_b_env1.toml", tmp_path / parent / "mine")
    out = tmp_path / "out"
    code = main(["benchmark", f"{tmp_path / 'a' / 'mine'},{tmp_path / 'b' / 'mine'}",
                 "--controllers", "apf_robust", "--out", str(out)])
    assert code == 2 and "expected families of distinct names" in capsys.readouterr().err
    assert not out.exists()


def test_the_ray_backend_gives_the_same_rows(first, tmp_path):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'apf-mj[ray]')")
    out, _ = first
    benchmark(out=tmp_path / "ray", backend="ray", **{**SMALL, "stills": 0})
    assert _rows(tmp_path / "ray") == _rows(out)


def test_the_benchmark_fits_the_lidar_only_for_a_controller_that_needs_it():
    from apf_mj.experiments.benchmark.plan import LIDAR_ON, SENSED_OVERRIDES, sensor_overrides

    for law in ("apf_force", "distance_vector", "apf_robust", "dwa"):
        assert sensor_overrides(law, "known") == []
        assert sensor_overrides(law, "sensed") == list(SENSED_OVERRIDES)
    policy = "examples/learned_policy/policy.py:Policy"
    assert sensor_overrides(policy, "known") == [LIDAR_ON]
    assert sensor_overrides(policy, "sensed") == list(SENSED_OVERRIDES)
