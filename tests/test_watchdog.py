"""The watchdog (apf_mj.sim.watchdog, through run_simulation and the sweep's pool): a hung or
crawling controller ends its run as ``controller_timeout`` naming the tick, with its outputs
written; a sweep records the row and finishes; a controller stuck in native code holding the
GIL is killed with its worker."""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path

import pytest
import stubborn_controllers as stubborn
from sweep_helpers import run_cli

from apf_mj import cli
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.sweep.api import sweep_rows
from apf_mj.sim import watchdog
from apf_mj.sim.watchdog import Watchdog, wall_budget_s

ENV1 = "scenarios/paper_b_env1.toml"
STUBBORN = str(Path(__file__).with_name("stubborn_controllers.py"))


def _run(controller, *sets):
    scenario = load_scenario(ENV1, ["duration_s=20", *sets])
    began = time.perf_counter()
    result = run_scenario(scenario, controller=controller)
    return result, time.perf_counter() - began


def test_an_endless_loop_ends_the_run_as_controller_timeout_naming_the_tick():
    result, wall = _run(stubborn.LoopsForever(), "sim.step_timeout_s=0.5")
    failure = result.summary["failure"]
    assert failure["code"] == "controller_timeout"
    assert "sim.step_timeout_s = 0.5 s" in failure["text"] and "at tick 2 " in failure["text"]
    assert 0.5 <= wall < 3
    assert len(result.trace) == 2 and not result.passed  # the ticks before the hang are kept


def test_a_blocking_call_is_interrupted_too():
    result, wall = _run(stubborn.SleepsForever(), "sim.step_timeout_s=0.5")
    assert result.summary["failure"]["code"] == "controller_timeout"
    assert wall < 3


def test_a_crawling_controller_is_stopped_by_the_wall_clock_budget():
    result, wall = _run(stubborn.Crawls(), "sim.wall_timeout_s=1.2")
    failure = result.summary["failure"]
    assert failure["code"] == "controller_timeout"
    assert "wall-clock budget (sim.wall_timeout_s = 1.2 s)" in failure["text"]
    assert 1.2 <= wall < 2.5 and 2 <= len(result.trace) <= 4


def test_the_watchdog_works_off_the_main_thread():
    out = {}
    thread = threading.Thread(
        target=lambda: out.update(r=_run(stubborn.LoopsForever(), "sim.step_timeout_s=0.5")))
    thread.start()
    thread.join(10)
    assert not thread.is_alive()
    assert out["r"][0].summary["failure"]["code"] == "controller_timeout"


def test_a_run_within_its_limits_is_untouched_and_leaves_no_handler_behind():
    before = signal.getsignal(signal.SIGUSR2)
    result, _ = _run(None, "duration_s=2", "sim.step_timeout_s=0.5")
    assert result.summary["failure"]["code"] == "timeout"  # 2 s is too short to get there
    assert signal.getsignal(signal.SIGUSR2) is before
    assert not [t for t in threading.enumerate() if t.name == "apf-mj-watchdog"]


def test_the_default_wall_budget_is_sixty_seconds_plus_ten_times_the_duration():
    assert wall_budget_s(90.0, None) == 960.0
    assert wall_budget_s(90.0, 5.0) == 5.0
    dog = Watchdog(10.0, wall_budget_s(1.0, None), wall_default=True)
    assert "70 s, 60 s plus ten times duration_s; sim.wall_timeout_s sets it" in dog._wall_text()


def test_apf_mj_run_with_an_endless_loop_ends_within_the_limit_and_writes_its_outputs(
        tmp_path, capsys):
    out = tmp_path / "run"
    began = time.perf_counter()
    code = cli.main(["run", ENV1, "--out", str(out), "--set", "duration_s=20",
                     "--set", "sim.step_timeout_s=1", "--controller",
                     f"{STUBBORN}:LoopsForever", "--no-plot"])
    assert time.perf_counter() - began < 1 + 5
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failure"]["code"] == "controller_timeout"
    assert (out / "run.mcap").stat().st_size > 0
    assert "controller_timeout" in capsys.readouterr().out


def test_a_sweep_where_seed_0_hangs_finishes_with_every_row_and_its_table(tmp_path, capsys):
    out = tmp_path / "sweep"
    code = run_cli(["sweep", ENV1, "--out", str(out), "--seeds", "0-3", "--workers", "2",
                    "--controller", f"{STUBBORN}:LoopsForeverOnSeed0",
                    "--set", "duration_s=1", "--set", "sim.step_timeout_s=0.5"])
    captured = capsys.readouterr()
    text = captured.out
    assert code == 0, captured.err
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    runs = [r for r in rows if "seed" in r]
    assert sorted(r["seed"] for r in runs) == [0, 1, 2, 3]
    codes = {r["seed"]: (r["summary"]["failure"] or {}).get("code") for r in runs}
    assert codes[0] == "controller_timeout"
    assert all(codes[s] != "controller_timeout" for s in (1, 2, 3))
    assert "success" in text and "4 runs, 0 passed, 0 errors, 1 controller_timeout" in text


def test_a_controller_holding_the_gil_is_killed_with_its_worker(tmp_path, monkeypatch):
    monkeypatch.setattr(watchdog, "HARD_GRACE_S", 1.0)
    base = load_scenario(ENV1, ["duration_s=1", "sim.step_timeout_s=0.5"],
                         controller=f"{STUBBORN}:HoldsTheGil")
    began = time.perf_counter()
    rows = sweep_rows(base, {}, [0, 1], tmp_path / "s", workers=2)
    assert time.perf_counter() - began < 10
    by_seed = {r["seed"]: r for r in rows}
    hung = by_seed[0]["summary"]
    assert hung["failure"]["code"] == "controller_timeout"
    assert "tick 1 " in hung["failure"]["text"] and "killed" in hung["failure"]["text"]
    assert hung["passed"] is False and hung["final_goal_error_m"] is None
    assert hung["collisions"] is None and hung["mujoco_warnings"] is None  # nothing measured
    assert by_seed[0]["error"] is None
    assert by_seed[1]["summary"]["failure"] is None or \
        by_seed[1]["summary"]["failure"]["code"] != "controller_timeout"


@pytest.mark.parametrize("sets", [["sim.step_timeout_s=0"], ["sim.wall_timeout_s=-1"]])
def test_limits_must_be_positive(sets):
    from apf_mj.errors import ScenarioError

    with pytest.raises(ScenarioError, match="timeout_s"):
        load_scenario(ENV1, sets)


def test_apf_mj_run_with_a_controller_holding_the_gil_ends_with_its_summary(
        tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(watchdog, "HARD_GRACE_S", 1.0)
    out = tmp_path / "run"
    began = time.perf_counter()
    code = cli.main(["run", ENV1, "--out", str(out), "--seed", "0", "--set", "duration_s=5",
                     "--set", "sim.step_timeout_s=0.5", "--controller",
                     f"{STUBBORN}:HoldsTheGil"])
    assert time.perf_counter() - began < 0.5 + 1 + 5
    captured = capsys.readouterr()
    assert code == 1, captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failure"]["code"] == "controller_timeout"
    assert "at tick 1 " in summary["failure"]["text"]
    assert (out / "model.xml").exists() and not (out / "run.mcap").exists()
    assert "controller_timeout" in captured.out and "no artefacts" in captured.err


def test_a_watched_run_gives_the_same_result_as_one_in_process():
    from apf_mj.experiments.runner import run_watched

    scenario = load_scenario(ENV1, ["duration_s=3"])
    here, there = run_scenario(scenario), run_watched(scenario)
    assert len(here.trace) == len(there.trace) and (here.trace.data == there.trace.data).all()
    same = {k: v for k, v in here.summary.items() if k not in ("wall_time_s", "real_time_factor")}
    assert same == {k: there.summary[k] for k in same}


@pytest.mark.parametrize("debug", [False, True])
def test_a_controller_exception_names_its_line_and_keeps_its_frames(tmp_path, capsys, debug):
    out = tmp_path / "run"
    code = cli.main(["run", ENV1, "--out", str(out), "--set", "duration_s=2", "--no-mcap",
                     "--no-plot", "--controller", f"{STUBBORN}:RaisesDeep"]
                    + (["--debug"] if debug else []))
    assert code == 1
    failure = json.loads((out / "summary.json").read_text())["failure"]
    assert failure["code"] == "controller_error"
    assert "ValueError: a fault three calls down (at stubborn_controllers.py:" in failure["text"]
    assert "in _deep_fault) at tick 1 " in failure["text"]
    assert failure["traceback"].count("File ") == 3  # the last three frames
    err = capsys.readouterr().err
    assert "_deep_fault(n - 1)" in err
    assert ("in step" in err) == debug and ("--debug: the whole traceback" in err) != debug
