"""The studio's engine without a page: fans, their stop rule, run files, sweeps, validation."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest

from apf_mj import load_scenario, run_scenario
from apf_mj.errors import ScenarioError
from apf_mj.studio.session import StudioSession

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    scenario = load_scenario(ROOT / "scenarios" / "paper_b_env4.toml", ["duration_s=30"])
    with StudioSession(scenario, tmp_path_factory.mktemp("studio"), workers=2) as s:
        yield s


def test_a_fan_is_the_same_as_run_scenario_seed_by_seed(session):
    job = session.fan({"controller.k_att": 2.0}, range(3))
    assert job.finished.wait(60)
    assert sorted(r.seed for r in job.runs) == [0, 1, 2]
    for run in job.runs:
        scenario = session.base.replace(["controller.k_att=2.0", f"seed={run.seed}"])
        alone = run_scenario(scenario).summary
        for key in ("final_true_pose", "min_clearance_m", "time_to_goal_s", "reached"):
            assert run.summary[key] == alone[key]
        x, y = run.paths["x"], run.paths["y"]
        assert [x[-1], y[-1]] == pytest.approx(alone["final_true_pose"][:2], abs=1e-4)
        assert 2 < len(x) <= 401 and len(run.paths["est_x"]) == len(x)


def test_a_newer_fan_of_the_same_page_stops_the_older(session):
    done: list[bool] = []
    first = session.fan({"controller.k_att": 1.5}, range(12), owner="page",
                        on_done=done.append)
    _wait_for(lambda: len(first.runs) >= 1)  # it runs: its next runs are in flight
    second = session.fan({"controller.k_att": 1.6}, range(4), owner="page")
    assert second.finished.wait(60) and first.finished.wait(1)
    assert done == [False]
    assert len(first.runs) < 12
    assert len(second.runs) == 4
    assert all(r.summary["failure"] is None or r.summary["failure"]["code"] != "interrupted"
               for r in second.runs)


def _wait_for(condition, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def test_fans_of_two_pages_both_finish(session):
    a = session.fan({"controller.k_att": 1.2}, range(2), owner="a")
    b = session.fan({"controller.k_att": 1.3}, range(2), owner="b")
    assert a.finished.wait(60) and b.finished.wait(60)
    assert len(a.runs) == len(b.runs) == 2


def test_a_closed_page_drops_its_jobs(session):
    job = session.fan({"controller.k_att": 1.1}, range(12), owner="gone")
    session.cancel("gone")
    assert job.finished.wait(30)
    assert len(job.runs) < 12
    assert session.idle(30)


def test_a_bad_value_is_the_set_message_and_submits_nothing(session):
    before = session.submitted
    with pytest.raises(ScenarioError) as err:
        session.fan({"controller.k_att": -1.0}, range(2))
    assert str(err.value) == (f"{session.base.source}: controller.k_att: expected a finite "
                              "number > 0, got -1.0")
    with pytest.raises(ScenarioError, match="start"):
        session.fan({"start.x_m": 0.2}, range(2))  # on the first post
    assert session.submitted == before


def test_values_equal_to_the_scenario_leave_unset_keys_unset(session):
    values = {k.key: k.value for k in session.keys}
    assert session.overrides(values) == []
    assert session.overrides({**values, "controller.k_att": 2.0}) == ["controller.k_att=2.0"]


def test_run_files_are_written_once_and_match_the_fan(session):
    fan = session.fan({"controller.k_att": 2.0}, [1])
    assert fan.finished.wait(60)
    job = session.run_files({"controller.k_att": 2.0}, 1)
    assert job.finished.wait(60) and job.error is None
    names = {p.name for p in job.folder.iterdir()}
    assert {"summary.json", "model.xml", "run.mcap", "plots.png", "series.json"} <= names
    assert job.summary["final_true_pose"] == fan.runs[0].summary["final_true_pose"]
    series = json.loads((job.folder / "series.json").read_text())
    assert series["t_s"][0] == 0.0 and len(series["v_cmd_mps"]) == len(
        series["t_s"])
    stamp = (job.folder / "run.mcap").stat().st_mtime_ns
    again = session.run_files({"controller.k_att": 2.0}, 1)
    assert again.finished.wait(30)
    assert (job.folder / "run.mcap").stat().st_mtime_ns == stamp  # read, not run again
    assert again.summary == job.summary


def test_a_sweep_writes_what_apf_mj_sweep_writes_and_resumes(session, tmp_path):
    from apf_mj.experiments.sweep.api import sweep_rows

    grid = {"controller.k_att": [1.0, 2.0], "controller.k_rep": [0.05, 0.1]}
    rows: list[dict] = []
    job = session.sweep({}, grid, [0], on_row=rows.append)
    _wait_for(lambda: len(rows) >= 1)  # under way: a fan waiting stops it between runs
    fan = session.fan({"controller.k_att": 3.0}, range(2), owner="x")
    assert fan.finished.wait(60)
    assert job.finished.wait(120) and len(job.rows) == 4
    lines = (job.folder / "results.jsonl").read_text().splitlines()
    keys = [(json.dumps(json.loads(line)["cell"], sort_keys=True), json.loads(line)["seed"])
            for line in lines]
    assert len(keys) == len(set(keys)) == 4  # nothing run twice, nothing lost
    assert len(rows) == 4
    reference = sweep_rows(session.base, grid, [0], tmp_path / "cli", workers=1)
    got = {(json.dumps(r["cell"], sort_keys=True), r["seed"]): r["summary"]["final_true_pose"]
           for r in job.rows}
    want = {(json.dumps(r["cell"], sort_keys=True), r["seed"]): r["summary"]["final_true_pose"]
            for r in reference}
    assert got == want
    # the folder is one apf-mj sweep resumes: the same definition, nothing left to run
    stats: dict = {}
    sweep_rows(session.base, grid, [0], job.folder, workers=1, stats=stats)
    assert stats["runs_done"] == 0 and stats["runs_skipped"] == 4
    again = session.sweep({}, grid, [0])
    assert again.finished.wait(60)
    assert again.folder == job.folder and len(again.rows) == 4
    assert len((job.folder / "results.jsonl").read_text().splitlines()) == 4


def test_run_folders_are_named_after_the_whole_scenario(session):
    from apf_mj.studio.runfiles import run_folder_name

    a = session.base.replace(["seed=1"])
    assert run_folder_name(a) == run_folder_name(session.base.replace(["seed=1"]))
    assert run_folder_name(a) != run_folder_name(a.replace(["goal.x_m=1.4"]))
    assert run_folder_name(a).startswith("seed1-")


def test_a_job_that_raises_is_its_own_failure(session):
    from apf_mj.studio.session import Job

    class Broken(Job):
        def execute(self, pool, stop):
            raise RuntimeError("broken on purpose")

    done = threading.Event()
    job = session._submit(Broken("t", on_done=lambda ok: done.set()))
    assert done.wait(10) and "broken on purpose" in job.error
    later = session.fan({}, [0])
    assert later.finished.wait(60) and len(later.runs) == 1  # the thread lives on


def test_a_slow_runs_files_never_hold_up_a_fan(session):
    from apf_mj.studio.session import RunJob

    class Slow(RunJob):
        def execute(self, pool, stop):
            time.sleep(3.0)
            return True

    slow = session._submit(Slow("t", session.base, session.out_dir / "runs" / "slow"))
    fan = session.fan({"controller.k_att": 2.5}, range(2))
    assert fan.finished.wait(60)
    assert not slow.finished.is_set()  # the fan did not wait for it
    assert slow.finished.wait(20)


def test_a_callback_that_raises_leaves_the_session_working(session):
    job = session.fan({}, [0], on_done=lambda ok: 1 / 0)
    assert job.finished.wait(60) and "ZeroDivisionError" in job.error
    later = session.fan({}, [1])
    assert later.finished.wait(60) and len(later.runs) == 1
