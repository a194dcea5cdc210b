"""``apf-mj sweep``: grid and seed parsing, validation before any run, local and Ray executors
giving the rows of single runs, resume, failing and crashing runs, the table and the figure."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import pytest

from apf_mj import sweep as sw
from apf_mj.io import OutputError, json_ready
from apf_mj.runner import run_scenario
from apf_mj.scenario import ScenarioError, load_scenario
from apf_mj.scene import WorldCache

ENV1 = "scenarios/paper_b_env1.toml"
SHORT = ["duration_s=8"]
GRID = {"controller.k_att": [0.5, 2.0], "floor.friction": [1.0]}
SEEDS = [0, 3]
#: Summary keys that depend on the machine, not on the simulation.
TIMING = ("wall_time_s", "real_time_factor")


def _physical(summary: dict | None) -> dict | None:
    if summary is None:
        return None
    return {k: v for k, v in summary.items() if k not in TIMING}


def _main(argv: list[str]) -> int:
    """``apf-mj`` with the sweep command, handling errors as apf_mj.cli.main does."""
    from apf_mj.cli import EXIT_USAGE, UsageError, _Parser

    parser = _Parser(prog="apf-mj")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sw.add_sweep_parser(sub)
    try:
        return sw.sweep_command(parser.parse_args(argv), echo=print)
    except (UsageError, ScenarioError, OutputError) as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_USAGE


@pytest.fixture(scope="module")
def base():
    return load_scenario(ENV1, SHORT)


@pytest.fixture(scope="module")
def local_rows(base, tmp_path_factory):
    """The reference sweep: 2 cells x 2 seeds on 2 local worker processes."""
    out = tmp_path_factory.mktemp("sweep") / "ref"
    stats: dict = {}
    rows = sw._sweep(base, GRID, SEEDS, out, workers=2, stats=stats)
    return rows, out, stats


# --- parsing ---------------------------------------------------------------------------------


def test_grid_lists_are_read_as_toml_values_like_set():
    assert sw.parse_grid_arg("controller.k_att=0.5,1,2.0") == ("controller.k_att", [0.5, 1, 2.0])
    assert sw.parse_grid_arg("sensors.heading_source=gyro,encoders") == (
        "sensors.heading_source",
        ["gyro", "encoders"],
    )
    assert sw.parse_grid_arg("a.b=true,false")[1] == [True, False]
    assert sw.parse_grid_arg('x="a,b",c')[1] == ["a,b", "c"]
    assert sw.parse_grid_arg("obstacles.0.path=[[1, 1]],[[2, 2], [3, 3]]")[1] == [
        [[1, 1]],
        [[2, 2], [3, 3]],
    ]


def test_grid_ranges_are_evenly_spaced_and_inclusive():
    assert sw.parse_grid_arg("k=0.5:2:4")[1] == [0.5, 1.0, 1.5, 2.0]
    assert sw.parse_grid_arg("k=0.1:0.3:3")[1] == [0.1, 0.2, 0.3]
    assert sw.parse_grid_arg("k=8:16:3")[1] == [8, 12, 16]  # integers stay integers
    assert sw.parse_grid_arg("k=-1:1:2")[1] == [-1, 1]
    assert sw.parse_grid_arg("k=3:4:1")[1] == [3]


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("controller.k_att=", "at least one value"),
        ("controller.k_att", "KEY=V1,V2"),
        ("=1,2", "KEY=V1,V2"),
        ("k=1,,2", "empty value"),
        ("k=1,1", "distinct"),
        ("k=1:2:0", "COUNT"),
        ("k=1:2:2.5", "COUNT"),
        ("k=a:2:3", "START:STOP:COUNT"),
        ("k=1:1:3", "START != STOP"),
        ("seed=1,2", "--seeds"),
    ],
)
def test_bad_grid_arguments_are_one_clear_error(text, needle):
    with pytest.raises(sw.SweepError, match="--grid") as info:
        sw.parse_grid_arg(text)
    assert needle in str(info.value)
    assert "\n" not in str(info.value)


def test_seed_ranges_and_lists():
    assert sw.parse_seeds("0-9") == list(range(10))
    assert sw.parse_seeds("3") == [3]
    assert sw.parse_seeds("0,2,5") == [0, 2, 5]
    assert sw.parse_seeds("0-4,10") == [0, 1, 2, 3, 4, 10]
    assert sw.parse_seeds(" 5 , 1-2 ,2") == [1, 2, 5]


@pytest.mark.parametrize("text", ["", "5-3", "a", "1-x", "-1", str(2**32), "1,,2"])
def test_bad_seeds_are_one_clear_error(text):
    with pytest.raises(sw.SweepError, match="--seeds"):
        sw.parse_seeds(text)


# --- validation before any run ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--grid", "controller.gain=1,2"], "controller.gain"),
        (["--grid", "controller.k_att=1,abc"], "controller.k_att"),
        (["--grid", "controller.k_att=1,-1"], "controller.k_att"),
        (["--grid", "sensors.encoder_bits=8:15:3"], "sensors.encoder_bits"),
        (["--grid", "sim.ctrl_dt_s=0.02,0.003"], "sim.ctrl_dt_s"),
        (["--grid", "obstacles.0.x_m=0.5,0.05"], "start"),
        (["--grid", "controller.k_att="], "--grid"),
        (["--grid", "controller.k_att=1:2:0"], "COUNT"),
        (["--grid", "controller.k_att=1", "--grid", "controller.k_att=2"], "once"),
        (["--seeds", "4-2"], "--seeds"),
        (["--workers", "0"], "--workers"),
        (["--batch", "0"], "--batch"),
        (["--batch", "two"], "--batch"),
        (["--backend", "slurm"], "--backend"),
        (["--ray-address", "127.0.0.1:1"], "--ray-address"),
        (["--backend", "ray", "--ray-address", "127.0.0.1:1"], "ray"),
        (["--set", "duration_s=-1"], "duration_s"),
    ],
)
def test_bad_input_exits_2_with_one_line_before_any_run(tmp_path, capsys, args, needle):
    out = tmp_path / "never"
    assert _main(["sweep", ENV1, "--out", str(out), "--set", "duration_s=8", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err, err
    assert err.count("\n") == 0 and "Traceback" not in err
    assert not out.exists()


def test_a_grid_error_names_the_grid_value(base):
    with pytest.raises(ScenarioError) as info:
        sw.sweep(base, {"controller.k_rep": [0.05, 0.0]}, seeds=[0])
    text = str(info.value)
    assert "(--grid controller.k_rep=0.0)" in text and "controller.k_rep: expected" in text


def test_library_input_errors(base):
    with pytest.raises(sw.SweepError, match="non-empty"):
        sw.sweep(base, {"controller.k_att": []})
    with pytest.raises(sw.SweepError, match="seeds"):
        sw.sweep(base, None, seeds=[])
    with pytest.raises(sw.SweepError, match="workers"):
        sw.sweep(base, None, seeds=[0], workers=0)
    with pytest.raises(sw.SweepError, match="--batch"):
        sw.sweep(base, None, seeds=[0], batch=0)
    with pytest.raises(sw.SweepError, match="TOML-like"):
        sw.sweep(base, {"controller.k_att": [object()]}, seeds=[0])


def test_an_unreachable_ray_address_is_refused_before_any_run(base, tmp_path):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'apf-mj[ray]')")
    with pytest.raises(sw.SweepError, match="reachable Ray cluster"):
        sw.sweep(
            base, None, seeds=[0], out=tmp_path / "x", backend="ray", ray_address="127.0.0.1:1"
        )
    assert not (tmp_path / "x").exists()


# --- running ---------------------------------------------------------------------------------


def test_rows_are_sorted_and_complete(local_rows):
    rows, out, stats = local_rows
    assert [(r["cell_index"], r["seed"]) for r in rows] == [(0, 0), (0, 3), (1, 0), (1, 3)]
    assert rows[2]["cell"] == {"controller.k_att": 2.0, "floor.friction": 1.0}
    assert all(r["error"] is None and r["summary"] is not None for r in rows)
    assert stats["runs_done"] == 4 and stats["workers"] == 2
    # every worker compiled the world once: the sweep changes only controller and floor keys
    assert {r["worker"]["worlds_compiled"] for r in rows} == {1}
    assert len({r["worker"]["pid"] for r in rows}) == 2


def test_rows_equal_single_runs_with_the_same_values(local_rows):
    rows, _, _ = local_rows
    cache = WorldCache()
    for row in rows:
        sets = [*SHORT, *(f"{k}={v!r}" for k, v in row["cell"].items()), f"seed={row['seed']}"]
        single = json_ready(run_scenario(load_scenario(ENV1, sets), cache).summary)
        assert _physical(row["summary"]) == _physical(single)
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
    assert _physical(row["summary"]) == _physical(summary)


def test_results_file_holds_one_line_per_run_and_the_definition(local_rows):
    rows, out, _ = local_rows
    lines = (out / sw.RESULTS_FILE).read_text().splitlines()
    assert len(lines) == 4
    first = json.loads(lines[0])
    assert set(first) >= {"cell", "seed", "summary", "error", "wall_time_s"}
    definition = json.loads((out / sw.DEFINITION_FILE).read_text())
    assert definition["grid"] == GRID and definition["seeds"] == SEEDS
    assert definition["scenario"]["duration_s"] == 8.0


def test_sweep_png_is_written(local_rows):
    _, out, _ = local_rows
    assert (out / sw.PLOT_FILE).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ray_backend_gives_the_same_rows(local_rows, base):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'apf-mj[ray]')")
    rows, _, _ = local_rows
    stats: dict = {}
    ray_rows = sw._sweep(base, GRID, SEEDS, None, workers=2, backend="ray", stats=stats)
    assert stats["runs_done"] == 4
    assert [(r["cell_index"], r["seed"]) for r in ray_rows] == [
        (r["cell_index"], r["seed"]) for r in rows
    ]
    assert [_physical(r["summary"]) for r in ray_rows] == [_physical(r["summary"]) for r in rows]
    assert {r["worker"]["worlds_compiled"] for r in ray_rows} == {1}


def test_one_worker_gives_the_same_rows(local_rows, base):
    rows, _, _ = local_rows
    one = sw._sweep(base, GRID, SEEDS, None, workers=1)
    assert [_physical(r["summary"]) for r in one] == [_physical(r["summary"]) for r in rows]


def test_batched_workers_give_the_same_rows(local_rows, base):
    rows, _, _ = local_rows
    batched = sw._sweep(base, GRID, SEEDS, None, workers=2, batch=2)
    assert [_physical(r["summary"]) for r in batched] == [_physical(r["summary"]) for r in rows]
    assert {r["worker"]["batch"] for r in batched} == {2}
    assert all(r["wall_time_s"] > 0 for r in batched)


def test_ray_batched_actors_give_the_same_rows(local_rows, base):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'apf-mj[ray]')")
    rows, _, _ = local_rows
    batched = sw._sweep(base, GRID, SEEDS, None, workers=2, backend="ray", batch=4)
    assert [_physical(r["summary"]) for r in batched] == [_physical(r["summary"]) for r in rows]
    assert {r["worker"]["batch"] for r in batched} == {4}


def _tasks(base, n, **changes):
    import dataclasses

    return [sw._Task(i, dataclasses.replace(base, seed=i, **changes)) for i in range(n)]


def test_automatic_batches_only_without_the_compiled_loop(base, monkeypatch):
    """Where the compiled loop runs, one by one is fastest: no automatic batch (an explicit
    size still batches)."""
    from apf_mj import compiled

    monkeypatch.setattr(compiled, "available", lambda: True)
    many = _tasks(base, 3 * sw.AUTO_BATCH_MAX)
    assert all(isinstance(u, sw._Task) for u in sw._batches(many, 2, None))
    assert [len(u.tasks) for u in sw._batches(_tasks(base, 10), 2, 4)] == [4, 4, 2]


def test_automatic_batches_only_where_each_worker_gets_enough_runs(base, monkeypatch):
    """Without the compiled loop (the extension not built here, say)."""
    from apf_mj import compiled

    monkeypatch.setattr(compiled, "available", lambda: False)
    many = _tasks(base, 2 * sw.AUTO_BATCH_MIN + 6)
    units = sw._batches(many, 2, None)
    assert [len(u.tasks) for u in units] == [sw.AUTO_BATCH_MIN + 3] * 2  # one per worker
    few = _tasks(base, 2 * sw.AUTO_BATCH_MIN - 2)
    assert all(isinstance(u, sw._Task) for u in sw._batches(few, 2, None))
    huge = _tasks(base, 3 * sw.AUTO_BATCH_MAX)
    assert max(len(u.tasks) for u in sw._batches(huge, 1, None)) == sw.AUTO_BATCH_MAX
    # long runs: their traces would not fit, no automatic batch
    assert all(isinstance(u, sw._Task)
               for u in sw._batches(_tasks(base, 200, duration_s=3600.0), 2, None))
    # explicit sizes; 1 is off
    assert [len(u.tasks) for u in sw._batches(_tasks(base, 10), 2, 4)] == [4, 4, 2]
    assert all(isinstance(u, sw._Task) for u in sw._batches(_tasks(base, 10), 2, 1))


def test_batches_hold_one_world_and_leave_out_what_cannot_batch(base):
    import dataclasses

    posts = [f"obstacles.{1 + i}={{x_m = {5.0 + 0.3 * i}, y_m = 4.0, radius_m = 0.05}}"
             for i in range(24)]
    crowded = base.replace(posts)  # 25 obstacles: no batch
    tasks = _tasks(base, 4) + _tasks(base, 4, duration_s=9.0)
    tasks += [sw._Task(8, crowded), sw._Task(8, crowded), sw._Task(9, base, "raise")]
    tasks = [dataclasses.replace(t, index=i) for i, t in enumerate(tasks)]
    units = sw._batches(tasks, 1, 8)
    batches = [u for u in units if isinstance(u, sw._Batch)]
    assert sorted(len(b.tasks) for b in batches) == [4, 4]
    for b in batches:
        assert len({t.scenario.duration_s for t in b.tasks}) == 1
    singles = [u.index for u in units if isinstance(u, sw._Task)]
    assert singles == [8, 9, 10]  # the crowded world (twice, never batched) and the hook
    crash = sw._crash_rows(batches[0], 0.0, "exit code 9")
    assert [r["index"] for r in crash] == [t.index for t in batches[0].tasks]
    assert all(r["error"].startswith(sw.CRASH_ERROR) for r in crash)


# --- resume ----------------------------------------------------------------------------------


def test_resume_skips_finished_runs_and_redoes_a_truncated_line(local_rows, base, tmp_path):
    rows, ref, _ = local_rows
    out = tmp_path / "resume"
    out.mkdir()
    for name in (sw.RESULTS_FILE, sw.DEFINITION_FILE):
        (out / name).write_bytes((ref / name).read_bytes())
    stats: dict = {}
    again = sw._sweep(base, GRID, SEEDS, out, workers=2, stats=stats)
    assert stats["runs_done"] == 0 and stats["runs_skipped"] == 4
    assert [_physical(r["summary"]) for r in again] == [_physical(r["summary"]) for r in rows]
    # a crash while writing leaves a partial last line: it is redone, the file repaired
    results = out / sw.RESULTS_FILE
    data = results.read_bytes()
    results.write_bytes(data[: len(data) - len(data.splitlines()[-1]) // 2 - 1])
    stats = {}
    repaired = sw._sweep(base, GRID, SEEDS, out, workers=2, stats=stats)
    assert stats["runs_done"] == 1 and stats["runs_skipped"] == 3
    lines = results.read_text().splitlines()
    assert len(lines) == 4 and all(json.loads(line) for line in lines)
    assert [_physical(r["summary"]) for r in repaired] == [_physical(r["summary"]) for r in rows]


def test_resume_into_a_folder_of_another_sweep_exits_2(local_rows, tmp_path, capsys):
    _, ref, _ = local_rows
    out = tmp_path / "other"
    out.mkdir()
    (out / sw.DEFINITION_FILE).write_bytes((ref / sw.DEFINITION_FILE).read_bytes())
    code = _main(
        [
            "sweep",
            ENV1,
            "--out",
            str(out),
            "--set",
            "duration_s=8",
            "--grid",
            "controller.k_att=0.5,3.0",
            "--seeds",
            "0,3",
        ]
    )
    assert code == 2
    assert "different sweep (its grid differs)" in capsys.readouterr().err
    assert not (out / sw.RESULTS_FILE).exists()


# --- failures --------------------------------------------------------------------------------


def test_a_failing_run_and_a_crashed_worker_are_rows_and_the_rest_completes(base, tmp_path):
    out = tmp_path / "faults"
    grid = {"controller.k_att": [0.5, 2.0]}
    faults = {(0, 1): "raise", (1, 0): "crash", (1, 2): "segfault"}
    rows = sw._sweep(base, grid, [0, 1, 2], out, workers=2, faults=faults)
    by_run = {(r["cell_index"], r["seed"]): r for r in rows}
    assert len(rows) == 6
    failed = by_run[(0, 1)]
    assert failed["summary"] is None
    assert failed["error"].startswith("RuntimeError: injected failure")
    assert "(at sweep.py:" in failed["error"]
    crashed = by_run[(1, 0)]
    assert crashed["summary"] is None and crashed["error"].startswith("worker crashed")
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
    again = sw._sweep(base, grid, [0, 1, 2], out, workers=2, stats=stats)
    assert stats["runs_done"] == 2
    by_run = {(r["cell_index"], r["seed"]): r for r in again}
    assert by_run[(1, 0)]["error"] is None and by_run[(1, 2)]["error"] is None
    assert by_run[(0, 1)]["error"].startswith("RuntimeError")
    assert len((out / sw.RESULTS_FILE).read_text().splitlines()) == 6


def test_ray_crashed_actor_is_a_row_and_the_rest_completes(base):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'apf-mj[ray]')")
    rows = sw._sweep(
        base, None, [0, 1, 2], None, workers=2, backend="ray", faults={(0, 1): "crash"}
    )
    assert rows[1]["error"].startswith("worker crashed")
    assert rows[0]["error"] is None and rows[2]["error"] is None


# --- outputs ---------------------------------------------------------------------------------


def test_python_api_returns_a_dataframe_with_flat_columns(base):
    pandas = pytest.importorskip("pandas")
    progress: list[tuple] = []
    frame = sw.sweep(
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
    flat = sw._as_frame(rows)
    assert isinstance(flat, list) and flat[0]["controller.k_att"] == 0.5
    assert flat[0]["summary"] == rows[0]["summary"]


def test_cell_stats_are_percentiles_over_seeds():
    def row(ci, seed, err, clear, passed, ttg=None):
        summary = {
            "final_goal_error_m": err,
            "min_clearance_m": clear,
            "passed": passed,
            "time_to_goal_s": ttg,
        }
        return {
            "cell_index": ci,
            "cell": {"k": ci},
            "seed": seed,
            "summary": summary,
            "error": None,
        }

    rows = [row(0, s, 0.01 * (s + 1), 0.1 * (s + 1), s % 2 == 0, 10.0 + s) for s in range(5)]
    rows.append({"cell_index": 0, "cell": {"k": 0}, "seed": 9, "summary": None, "error": "x"})
    (s,) = sw.cell_stats(rows)
    assert s["runs"] == 6 and s["passed"] == 3 and s["errors"] == 1
    assert math.isclose(s["success_rate"], 0.5)
    assert math.isclose(s["goal_error_median_m"], 0.03)
    assert math.isclose(s["goal_error_max_m"], 0.05)
    assert math.isclose(s["clearance_p5_m"], 0.1 + 0.05 * 4 * 0.1)
    assert math.isclose(s["time_to_goal_median_s"], 12.0)


@pytest.mark.parametrize(
    "grid",
    [
        {},
        {"controller.k_att": [0.5, 1.0, 2.0]},
        {"controller.k_att": [0.5, 2.0], "sensors.heading_source": ["gyro", "encoders"]},
    ],
)
def test_the_figure_has_a_bar_lines_or_a_heat_map(tmp_path, grid):
    from itertools import product

    cells = [dict(zip(grid, c, strict=True)) for c in product(*grid.values())]
    rows = []
    for ci, cell in enumerate(cells):
        for seed in range(3):
            summary = {
                "final_goal_error_m": 0.05 * (ci + 1),
                "min_clearance_m": 0.1,
                "passed": seed < ci + 1,
                "time_to_goal_s": 40.0,
                "scenario": {"goal": {"tolerance_m": 0.1}},
            }
            rows.append(
                {"cell_index": ci, "cell": cell, "seed": seed, "summary": summary, "error": None}
            )
    path = tmp_path / "sweep.png"
    sw.plot_sweep(rows, grid, path, title="test")
    assert path.read_bytes()[:4] == b"\x89PNG"


def test_cli_prints_the_table_and_exits_0(tmp_path, capsys):
    out = tmp_path / "cli"
    code = _main(
        [
            "sweep",
            ENV1,
            "--set",
            "duration_s=4",
            "--grid",
            "controller.k_att=0.5,2",
            "--seeds",
            "0-1",
            "--out",
            str(out),
            "--workers",
            "2",
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "controller.k_att" in text and "success" in text and "clear p5" in text
    assert "4 runs, 0 passed, 0 errors" in text
    assert (out / sw.PLOT_FILE).exists()


def test_sweep_parser_defaults():
    from apf_mj.cli import _Parser

    parser = _Parser(prog="apf-mj")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    sw.add_sweep_parser(sub)
    args = parser.parse_args(["sweep", ENV1, "--out", "x"])
    assert isinstance(args, argparse.Namespace)
    assert args.seeds == list(range(10)) and args.grid == [] and args.workers is None
    assert args.backend == "local" and args.ray_address is None and args.batch is None
    assert parser.parse_args(["sweep", ENV1, "--out", "x", "--batch", "16"]).batch == 16


def test_cli_wiring_when_the_lead_has_added_it(tmp_path):
    from apf_mj import cli

    try:
        args = cli.build_parser().parse_args(["sweep", ENV1, "--out", str(tmp_path / "w")])
    except cli.UsageError:
        pytest.skip("apf_mj.cli does not wire 'apf-mj sweep' yet")
    assert args.command == "sweep"
    assert Path(ENV1).exists()
