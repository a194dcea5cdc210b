"""Sweeps that run (apf_mj.experiments.sweep.api, .local, .ray_backend, .task): the local and Ray
backends
give the rows of single runs, whatever the worker count; resume; failing and crashing runs."""

from __future__ import annotations

import json
import sys

import pytest
from sweep_helpers import ENV1, GRID, SEEDS, SHORT, physical, run_cli

from apf_mj.errors import ResumeWarning
from apf_mj.experiments import sweep as sw
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.sweep.api import _as_frame, sweep_rows
from apf_mj.io import json_ready
from apf_mj.sim.scene import WorldCache


@pytest.fixture(scope="module")
def base():
    return load_scenario(ENV1, SHORT)


@pytest.fixture(scope="module")
def local_rows(base, tmp_path_factory):
    """The reference sweep: 2 cells x 2 seeds on 2 local worker processes."""
    out = tmp_path_factory.mktemp("sweep") / "ref"
    stats: dict = {}
    rows = sweep_rows(base, GRID, SEEDS, out, workers=2, stats=stats)
    return rows, out, stats


def test_rows_are_sorted_and_complete(local_rows):
    rows, out, stats = local_rows
    assert [(r["cell_index"], r["seed"]) for r in rows] == [(0, 0), (0, 3), (1, 0), (1, 3)]
    assert rows[2]["cell"] == {"controller.k_att": 2.0, "floor.friction": 1.0}
    assert all(r["error"] is None and r["summary"] is not None for r in rows)
    assert all(r["wall_time_s"] > 0 for r in rows)
    assert stats["runs_done"] == 4 and stats["runs_skipped"] == 0 and stats["workers"] == 2
    # every worker compiled the world once: the sweep changes only controller and floor keys
    assert {r["worker"]["worlds_compiled"] for r in rows} == {1}
    assert len({r["worker"]["pid"] for r in rows}) == 2


def test_rows_equal_single_runs_with_the_same_values(local_rows):
    rows, _, _ = local_rows
    cache = WorldCache()
    for row in rows:
        sets = [*SHORT, *(f"{k}={v!r}" for k, v in row["cell"].items()), f"seed={row['seed']}"]
        single = json_ready(run_scenario(load_scenario(ENV1, sets), cache).summary)
        assert physical(row["summary"]) == physical(single)
    assert rows[0]["summary"] != rows[2]["summary"]  # the gain makes a difference


def test_rows_equal_an_apf_mj_run_of_the_same_values(local_rows, tmp_path):
    from apf_mj.cli import main

    rows, _, _ = local_rows
    row = rows[3]
    out = tmp_path / "single"
    argv = ["run", ENV1, "--out", str(out), "--no-mcap", "--no-plot", "--seed", str(row["seed"])]
    for arg in (*SHORT, *(f"{k}={v!r}" for k, v in row["cell"].items())):
        argv += ["--set", arg]
    main(argv)
    summary = json.loads((out / "summary.json").read_text())
    assert physical(row["summary"]) == physical(summary)


def test_results_file_holds_one_line_per_run_and_the_definition(local_rows):
    rows, out, _ = local_rows
    lines = (out / sw.RESULTS_FILE).read_text().splitlines()
    assert len(lines) == 4
    first = json.loads(lines[0])
    assert set(first) >= {"cell", "seed", "summary", "error", "wall_time_s", "worker"}
    definition = json.loads((out / sw.DEFINITION_FILE).read_text())
    assert definition["grid"] == GRID and definition["seeds"] == SEEDS
    assert definition["scenario"]["duration_s"] == 8.0 and definition["controller"] is None
    assert (out / sw.PLOT_FILE).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_one_worker_gives_the_same_rows(local_rows, base):
    rows, _, _ = local_rows
    one = sweep_rows(base, GRID, SEEDS, None, workers=1)
    assert [physical(r["summary"]) for r in one] == [physical(r["summary"]) for r in rows]
    assert len({r["worker"]["pid"] for r in one}) == 1


def test_ray_backend_gives_the_same_rows(local_rows, base):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'apf-mj[ray]')")
    rows, _, _ = local_rows
    stats: dict = {}
    ray_rows = sweep_rows(base, GRID, SEEDS, None, workers=2, backend="ray", stats=stats)
    assert stats["runs_done"] == 4
    assert [(r["cell_index"], r["seed"]) for r in ray_rows] == [
        (r["cell_index"], r["seed"]) for r in rows
    ]
    assert [physical(r["summary"]) for r in ray_rows] == [physical(r["summary"]) for r in rows]
    assert {r["worker"]["worlds_compiled"] for r in ray_rows} == {1}


def test_resume_skips_finished_runs_and_redoes_a_truncated_line(local_rows, base, tmp_path):
    rows, ref, _ = local_rows
    out = tmp_path / "resume"
    out.mkdir()
    for name in (sw.RESULTS_FILE, sw.DEFINITION_FILE):
        (out / name).write_bytes((ref / name).read_bytes())
    stats: dict = {}
    again = sweep_rows(base, GRID, SEEDS, out, workers=2, stats=stats)
    assert stats["runs_done"] == 0 and stats["runs_skipped"] == 4
    assert [physical(r["summary"]) for r in again] == [physical(r["summary"]) for r in rows]
    # a crash while writing leaves a partial last line: it is redone, the file repaired
    results = out / sw.RESULTS_FILE
    data = results.read_bytes()
    results.write_bytes(data[: len(data) - len(data.splitlines()[-1]) // 2 - 1])
    stats = {}
    progress: list[tuple] = []
    with pytest.warns(ResumeWarning, match="1 line dropped: 1 corrupt or cut short"):
        repaired = sweep_rows(base, GRID, SEEDS, out, workers=2, stats=stats,
                              progress=lambda *a: progress.append(a))
    assert stats["runs_done"] == 1 and stats["runs_skipped"] == 3
    assert progress == [(3, 4, None), (4, 4, 0.0)]
    lines = results.read_text().splitlines()
    assert len(lines) == 4 and all(json.loads(line) for line in lines)
    assert [physical(r["summary"]) for r in repaired] == [physical(r["summary"]) for r in rows]


def test_a_failing_run_and_a_crashed_worker_are_rows_and_the_rest_completes(base, tmp_path):
    out = tmp_path / "faults"
    grid = {"controller.k_att": [0.5, 2.0]}
    faults = {(0, 1): "raise", (1, 0): "crash", (1, 2): "segfault"}
    rows = sweep_rows(base, grid, [0, 1, 2], out, workers=2, faults=faults)
    by_run = {(r["cell_index"], r["seed"]): r for r in rows}
    assert len(rows) == 6
    failed = by_run[(0, 1)]
    assert failed["summary"] is None
    assert failed["error"].startswith("RuntimeError: injected failure")
    assert "(at task.py:" in failed["error"]
    crashed = by_run[(1, 0)]
    assert crashed["summary"] is None and crashed["error"].startswith(sw.CRASH_ERROR)
    assert "exit code 70" in crashed["error"]
    assert by_run[(1, 2)]["error"] == "worker crashed (exit code -11)"
    others = [r for key, r in by_run.items() if key not in faults]
    assert all(r["error"] is None and r["summary"]["sim_time_s"] > 0 for r in others)
    assert len((out / sw.RESULTS_FILE).read_text().splitlines()) == 6
    table = sw.format_table(sw.cell_stats(rows))
    assert [line.split()[-1] for line in table.splitlines()[2:]] == ["1", "2"]  # errors
    # a resume redoes the runs whose worker died (without the fault now) and keeps the run that
    # raised: it would raise again
    stats: dict = {}
    again = sweep_rows(base, grid, [0, 1, 2], out, workers=2, stats=stats)
    assert stats["runs_done"] == 2
    by_run = {(r["cell_index"], r["seed"]): r for r in again}
    assert by_run[(1, 0)]["error"] is None and by_run[(1, 2)]["error"] is None
    assert by_run[(0, 1)]["error"].startswith("RuntimeError")
    assert len((out / sw.RESULTS_FILE).read_text().splitlines()) == 6


def test_ray_crashed_actor_is_a_row_and_the_rest_completes(base):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'apf-mj[ray]')")
    rows = sweep_rows(base, None, [0, 1, 2], None, workers=2, backend="ray",
                      faults={(0, 1): "crash"})
    assert rows[1]["error"].startswith(sw.CRASH_ERROR)
    assert rows[0]["error"] is None and rows[2]["error"] is None


def test_python_api_returns_a_dataframe_with_flat_columns(base):
    pandas = pytest.importorskip("pandas")
    import apf_mj

    progress: list[tuple] = []
    frame = apf_mj.experiments.sweep(  # the package is callable
        base,
        {"controller.k_att": [0.5]},
        seeds=range(2),
        workers=1,
        progress=lambda *a: progress.append(a),
    )
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame["seed"]) == [0, 1]
    assert {"controller.k_att", "passed", "final_goal_error_m", "summary", "error"} <= set(
        frame.columns
    )
    assert progress[0] == (0, 2, None) and progress[-1][:2] == (2, 2)
    assert progress[-1][2] == 0.0


def test_without_pandas_rows_are_dicts(monkeypatch, local_rows):
    rows, _, _ = local_rows
    monkeypatch.setitem(sys.modules, "pandas", None)
    flat = _as_frame(rows)
    assert isinstance(flat, list) and flat[0]["controller.k_att"] == 0.5
    assert flat[0]["summary"] == rows[0]["summary"]
    assert flat[0]["failure"] == (rows[0]["summary"].get("failure") or {}).get("code")


def test_cli_prints_the_table_and_exits_0(tmp_path, capsys):
    out = tmp_path / "cli"
    argv = ["sweep", ENV1, "--set", "duration_s=4", "--grid", "controller.k_att=0.5,2",
            "--seeds", "0-1", "--out", str(out), "--workers", "2"]
    assert run_cli(argv) == 0
    text = capsys.readouterr().out
    assert "controller.k_att" in text and "success" in text and "clear p5" in text
    assert "4 runs, 0 passed, 0 errors" in text
    assert (out / sw.PLOT_FILE).exists()
    definition = json.loads((out / sw.DEFINITION_FILE).read_text())
    assert definition["scenario_path"] == ENV1 and definition["scenario"]["duration_s"] == 4.0
