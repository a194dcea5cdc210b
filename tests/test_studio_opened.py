"""``apf-mj studio --open DIR``: a sweep's or a benchmark's folder opened in the studio
(:mod:`apf_mj.studio.opened`, ``opened_sweep``, ``opened_benchmark``), without a server: the
folders are made by the real commands in-process, on a 3 s scenario."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

pytest.importorskip("panel")

from apf_mj.cli import main  # noqa: E402
from apf_mj.errors import UsageError  # noqa: E402
from apf_mj.experiments.scenario import load_scenario  # noqa: E402
from apf_mj.studio.opened import open_folder  # noqa: E402
from apf_mj.studio.opened_benchmark import OpenedBenchmark, OpenedBenchmarkView  # noqa: E402
from apf_mj.studio.opened_sweep import OpenedSweep, OpenedSweepView  # noqa: E402
from apf_mj.studio.session import StudioSession  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENV1 = ROOT / "scenarios" / "paper_b_env1.toml"
SHORT = ["duration_s=3"]
GRID = {"controller.k_att": [0.5, 2.0]}
WAIT_S = 60


def now(fn):
    """A page's ``later``: run at once (no page loop in these tests)."""
    fn()


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory) -> Path:
    import apf_mj

    out = tmp_path_factory.mktemp("opened") / "sweep"
    apf_mj.sweep(load_scenario(ENV1, SHORT), GRID, seeds=[0], out=out, workers=1)
    return out


@pytest.fixture(scope="module")
def bench_dir(tmp_path_factory) -> Path:
    from apf_mj.experiments.benchmark import benchmark

    root = tmp_path_factory.mktemp("opened")
    family = root / "short"
    family.mkdir()
    text = ENV1.read_text().split("[expect]")[0].replace("duration_s = 120.0", "duration_s = 3.0")
    (family / "env1.toml").write_text(text)
    out = root / "bench"
    benchmark(str(family), "apf_force", worlds=1, seeds=[0], out=out, workers=1, stills=0)
    return out


@pytest.fixture(scope="module")
def sweep_session(sweep_dir, tmp_path_factory):
    opened = open_folder(sweep_dir)
    with StudioSession(opened.scenario(), tmp_path_factory.mktemp("studio"), workers=1) as s:
        yield opened, s


@pytest.fixture(scope="module")
def bench_session(bench_dir, tmp_path_factory):
    opened = open_folder(bench_dir)
    with StudioSession(opened.scenario(), tmp_path_factory.mktemp("studio"), workers=1) as s:
        yield opened, s


def _finished(job) -> None:
    assert job.finished.wait(WAIT_S), "the job did not finish"
    assert job.error is None, job.error


# --- recognising a folder and its base scenario --------------------------------------------

def test_a_sweep_folder_opens_with_its_cells_rows_and_scenario(sweep_dir):
    opened = open_folder(str(sweep_dir))
    assert isinstance(opened, OpenedSweep)
    assert opened.title == "Sweep sweep"
    assert opened.cells == [{"controller.k_att": 0.5}, {"controller.k_att": 2.0}]
    assert [(r["cell_index"], r["seed"]) for r in opened.rows] == [(0, 0), (1, 0)]
    assert len(opened.failed()) == 2  # 3 s: every run times out
    base = opened.scenario()
    assert base == load_scenario(ENV1, SHORT)
    other = opened.scenario(["duration_s=4"], "apf_robust")
    assert (other.duration_s, other.controller.kind) == (4.0, "apf_robust")
    assert other.notes and "apf_robust" in other.notes[0]  # what the controller dropped


def test_a_benchmark_folder_opens_with_its_rows_and_first_world(bench_dir):
    opened = open_folder(bench_dir)
    assert isinstance(opened, OpenedBenchmark)
    assert opened.title == "Benchmark bench"
    assert [(r["family"], r["world"], r["controller"]) for r in opened.rows] == [
        ("short", "env1", "apf_force")]
    base = opened.scenario()
    assert base.source == str(bench_dir / "worlds" / "short" / "env1.toml")
    assert (base.duration_s, base.controller.kind, base.seed) == (3.0, "apf_force", 0)
    assert opened.scenario(["seed=5"], "dwa").controller.kind == "dwa"
    assert [r["world"] for r in opened.failed()] == ["env1"]


# --- the tabs -------------------------------------------------------------------------------

def test_the_sweep_tab_draws_the_table_and_heat_map_and_a_cell_s_fan(sweep_session):
    opened, session = sweep_session
    layout = opened.panel(session, "t", now)
    view = layout.view
    assert isinstance(view, OpenedSweepView)
    text = " ".join(str(getattr(p, "object", "")) for p in layout.objects)
    assert "controller.k_att" in text and "0/1 0%" in text  # format_table's success column
    heat = view.heat_source.data
    assert (heat["x"], heat["value"], heat["cell"]) == (["0.5", "2"], [0.0, 0.0], [0, 1])
    view.metric.value = "clearance"
    clearances = [r["summary"]["min_clearance_m"] for r in opened.rows]
    assert view.heat_source.data["value"] == pytest.approx(clearances)
    assert view.failure_table.value["outcome"].tolist() == ["timeout", "timeout"]

    view.heat_source.selected.indices = [1]  # a click on the second cell runs its fan
    job = view.cell_job
    assert job is not None and job.overrides == ("controller.k_att=2.0",)
    _finished(job)
    assert len(view.fan_sources["fan"].data["xs"]) == 1
    assert view.fan_sources["fan"].data["outcome"] == ["timeout"]
    assert "controller.k_att=2" in view.cell_stats.object
    assert "success 0/1" in view.cell_stats.object
    summary = job.runs[0].summary
    assert summary["min_clearance_m"] == pytest.approx(opened.rows[1]["summary"]["min_clearance_m"])


def test_a_failed_sweep_run_opens_its_run_page(sweep_session):
    opened, session = sweep_session
    view = opened.panel(session, "t", now).view
    view.failure_table.selection = [0]
    job = view.run_view.job
    _finished(job)
    assert {"run.mcap", "plots.png", "summary.json"} <= set(job.files)
    assert job.folder.parent == session.out_dir / "runs"
    assert job.summary["failure"]["code"] == "timeout"
    assert "timeout" in view.run_view.header.object


def test_the_benchmark_tab_shows_the_leaderboard_and_reruns_a_failure(bench_session, bench_dir):
    opened, session = bench_session
    layout = opened.panel(session, "t", now)
    view = layout.view
    assert isinstance(view, OpenedBenchmarkView)
    overall = view.overall.value
    assert (overall["controller"].tolist(), overall["score"].tolist()) == (["apf_force"], [0.0])
    board = view.leaderboard.value
    assert (board["family"].tolist(), board["timeout"].tolist()) == (["short"], [1.0])
    assert math.isnan(board["mean_time_s"][0])  # no success: shown as "-"
    assert any(type(p).__name__ == "PNG" for p in layout.objects)  # leaderboard.png
    failures = view.failure_table.value
    assert failures[["world", "seed", "outcome"]].values.tolist() == [["env1", 0, "timeout"]]

    view.failure_table.selection = [0]
    job = view.run_view.job
    _finished(job)
    assert job.scenario.source == str(bench_dir / "worlds" / "short" / "env1.toml")
    assert job.folder.parent == session.out_dir / "runs"
    assert "run.mcap" in job.files
    row = opened.rows[0]["summary"]
    for key in ("min_clearance_m", "final_goal_error_m", "path_length_m"):
        assert job.summary[key] == row[key]  # the same run as the benchmark's
    assert "env1" in view.message.object


def test_a_grid_of_no_key_or_three_keys_lists_its_cells_without_a_heat_map(sweep_session):
    opened, session = sweep_session
    row = opened.rows[0]
    spec = {**opened.spec, "grid": {}}
    seeds_only = OpenedSweep(opened.folder, spec, [{**row, "cell": {}}])
    view = seeds_only.panel(session, "t", now).view
    assert view.heat is None
    assert list(view.cell_pick.options)[1:] == ["(the scenario)"]
    grid = {"controller.k_att": [1, 2], "controller.k_rep": [0.1], "floor.friction": [0.5, 1]}
    cells = [{"controller.k_att": 2, "controller.k_rep": 0.1, "floor.friction": f}
             for f in (1, 0.5)]  # in the file's order, not the grid's
    three = OpenedSweep(opened.folder, {**spec, "grid": grid},
                        [{**row, "cell": c} for c in cells])
    assert [r["cell_index"] for r in three.rows] == [2, 3]
    view = three.panel(session, "t", now).view
    assert view.heat is None and len(view.cell_pick.options) == 3


def test_the_studio_page_puts_the_opened_tab_first(sweep_session):
    from apf_mj.studio.app import studio_page

    opened, session = sweep_session
    page = studio_page(session, opened)
    tabs = page.objects[1]
    assert isinstance(tabs.objects[0].view, OpenedSweepView)
    assert len(tabs.objects) == 4  # the opened sweep, Tune, Sweep, Compare
    session.cancel(page.tune.owner)
    assert session.idle(WAIT_S)


# --- folders that do not open ---------------------------------------------------------------

def _bad_folders(root: Path, sweep_dir: Path) -> dict[str, tuple[Path, str]]:
    spec = json.loads((sweep_dir / "sweep.json").read_text())

    def folder(name: str, files: dict[str, str]) -> Path:
        path = root / name
        path.mkdir()
        for file, text in files.items():
            (path / file).write_text(text)
        return path

    (root / "a-file").write_text("x")
    return {
        "missing": (root / "missing", "no such folder"),
        "file": (root / "a-file", "got a file"),
        "empty": (folder("empty", {}), "neither sweep.json nor benchmark.json"),
        "corrupt": (folder("corrupt", {"sweep.json": "{not json", "results.jsonl": ""}),
                    "not valid JSON"),
        "version": (folder("version", {"sweep.json": json.dumps({**spec, "version": 2}),
                                       "results.jsonl": ""}), "of version 2"),
        "no rows": (folder("norows", {"sweep.json": json.dumps(spec)}),
                    "without results.jsonl"),
        "no grid": (folder("nogrid", {"sweep.json": json.dumps({**spec, "grid": [1]}),
                                      "results.jsonl": ""}), "grid of lists"),
        "benchmark": (folder("bench", {"benchmark.json": json.dumps(
            {"version": 1, "kind": "benchmark", "controllers": ["apf_force"]}),
            "results.jsonl": "{cut"}), "without a finished run"),
    }


def test_a_folder_that_is_not_a_sweep_or_a_benchmark_is_one_line(sweep_dir, tmp_path):
    for name, (path, why) in _bad_folders(tmp_path, sweep_dir).items():
        with pytest.raises(UsageError) as info:
            open_folder(path)
        text = str(info.value)
        assert text.startswith(f"open_dir: {path}: expected a sweep's folder"), (name, text)
        assert why in text and "\n" not in text, (name, text)
        assert info.value.param == "open_dir"


@pytest.mark.parametrize("name", ["missing", "version", "benchmark"])
def test_the_cli_says_a_bad_folder_in_one_line_with_exit_2(name, sweep_dir, tmp_path, capsys):
    path, why = _bad_folders(tmp_path, sweep_dir)[name]
    assert main(["studio", "--open", str(path), "--no-browser"]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith(f"error: --open {path}: expected a sweep's folder")
    assert why in captured.err and captured.err.count("\n") == 1
    assert "Traceback" not in captured.err + captured.out
