"""The local pool kept between batches, and its stop rule."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from apf_mj import load_scenario
from apf_mj.experiments.sweep.local import LocalPool
from apf_mj.experiments.sweep.task import CANCELLED_TEXT, Task

ROOT = Path(__file__).resolve().parents[1]


def _tasks(n, duration_s=20):
    # the goal out of reach: each run drives for its whole duration (600 s: about 1.5 s)
    s = load_scenario(ROOT / "scenarios" / "paper_b_env4.toml",
                      [f"duration_s={duration_s}", "goal.y_m=40"])
    return [Task(i, s.replace([f"seed={i}"])) for i in range(n)]


def test_a_kept_pool_keeps_its_workers_and_their_worlds():
    with LocalPool(2, keep=True) as pool:
        first: list[dict] = []
        assert pool.run(_tasks(2, 2), first.append) is True
        second: list[dict] = []
        assert pool.run(_tasks(2, 2), second.append) is True
        assert {r["worker"]["pid"] for r in first} == {r["worker"]["pid"] for r in second}
        assert all(r["worker"]["worlds_compiled"] == 1 for r in second)  # compiled once
    assert pool._lanes == []


def test_stop_ends_the_runs_in_flight_at_their_next_tick_and_drops_them():
    with LocalPool(2, keep=True) as pool:
        rows: list[dict] = []
        t0 = time.perf_counter()
        deadline = t0 + 0.3
        complete = pool.run(_tasks(6, 600), rows.append,
                            stop=lambda: time.perf_counter() > deadline)
        assert complete is False
        assert time.perf_counter() - t0 < 20.0  # a 600 s run takes far longer
        assert rows == []  # the runs in flight were dropped, the rest never started
        # the same workers go on with the next batch
        again: list[dict] = []
        assert pool.run(_tasks(2, 2), again.append) is True
        assert len(again) == 2 and all(r["summary"]["failure"] is None or r["summary"][
            "failure"]["text"] != CANCELLED_TEXT for r in again)


def test_the_cancel_monitor_ends_a_run_as_interrupted():
    from apf_mj import run_scenario
    from apf_mj.experiments.sweep.task import CancelCell

    cell = CancelCell()
    monitor = cell.monitor(7)
    cell.cancel(7)
    s = load_scenario(ROOT / "scenarios" / "paper_b_env4.toml")
    summary = run_scenario(s, monitors=(monitor,)).summary
    assert summary["failure"]["code"] == "interrupted"
    assert summary["failure"]["text"] == CANCELLED_TEXT
    assert summary["sim_time_s"] < 0.1
    other = CancelCell().monitor(7)  # another serial's cancel does not touch it
    assert other.check(None) is None


def test_drain_lets_the_runs_in_flight_finish_and_hands_them_over():
    with LocalPool(2, keep=True) as pool:
        rows: list[dict] = []
        started = time.perf_counter()
        complete = pool.run(_tasks(6, 600), rows.append, drain=True,
                            stop=lambda: time.perf_counter() > started + 0.3)
        assert complete is False
        assert len(rows) == 2  # the two begun, finished; none of the four others began
        assert all(r["summary"]["failure"]["code"] == "timeout" for r in rows)
        assert all(r["summary"]["sim_time_s"] == pytest.approx(600.0) for r in rows)


def test_a_closed_kept_pool_runs_nothing_more():
    pool = LocalPool(1, keep=True)
    pool.close()
    with pytest.raises(RuntimeError, match="closed"):
        pool.run(_tasks(1, 1), lambda row: None)
