"""The scripts in benchmarks/ still run against the package: each is imported from its file and
run with tiny arguments (a second or two each), and what it prints is checked for its columns.
No timing is asserted."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
SCRIPTS = sorted(p.stem for p in BENCHMARKS.glob("*.py"))


def _module(name: str) -> ModuleType:
    """``benchmarks/<name>.py`` imported under its own name (as run_all imports bench_sweep)."""
    if name in sys.modules and getattr(sys.modules[name], "__file__", None) == str(
            BENCHMARKS / f"{name}.py"):
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_every_script_is_covered_here() -> None:
    # bench_studio needs a browser and a minute: tests/test_studio_browser.py drives the same
    # page the same way
    assert SCRIPTS == ["bench_gym", "bench_mcap", "bench_obstacles", "bench_studio", "bench_sweep",
                       "compare_paper_b", "drive_calibration", "run_all"]


@pytest.mark.parametrize("name", SCRIPTS)
def test_every_script_imports_and_has_a_main(name: str) -> None:
    module = _module(name)
    assert callable(module.main)
    assert module.__doc__ and module.__doc__.strip()


def test_bench_obstacles_prints_a_row_per_count(capsys) -> None:
    bench = _module("bench_obstacles")
    bench.main(["--counts", "0,40", "--repeats", "1", "--duration-s", "1"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("paper-b-env4: 1.0 s simulated") and "loop" in lines[0]
    assert "loop rtf" in lines[1] and "loop/raw" in lines[1]
    rows = [line.split() for line in lines[2:]]
    assert [(r[0], r[1]) for r in rows] == [("0", "4"), ("40", "44")]


def test_bench_gym_prints_the_env_against_the_loop(capsys) -> None:
    _module("bench_gym").main(["--duration-s", "1", "--repeats", "1"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("paper-b-env4: 51 ticks (env 51 steps), lidar on")
    assert "us/step" in lines[1] and "us/tick" in lines[1] and "env/loop" in lines[1]


def test_bench_sweep_measures_one_and_n_workers(tmp_path: Path, capsys) -> None:
    sweep = _module("bench_sweep")
    assert sweep.plan(8) == ({"controller.k_att": [0.5, 1.0, 1.5, 2.0]}, [0, 1])
    assert sweep.plan(3) == (None, [0, 1, 2])
    out = tmp_path / "sweep.json"
    assert sweep.main(["--workers", "2", "--runs", "2", "--duration-s", "0.5",
                       "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "1 worker" in printed and "2 workers" in printed and "speed-up" in printed
    figures = json.loads(out.read_text())
    assert figures["one_worker"]["runs"] == figures["n_workers"]["runs"] == 2
    assert figures["n_workers"]["workers"] == 2


def test_compare_paper_b_prints_a_markdown_row(capsys) -> None:
    _module("compare_paper_b").main(["--seeds", "0", "--envs", "1"])
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and lines[0].startswith("| env |") and "(seed 0)" in lines[0]
    assert lines[2].startswith("| 1 |") and lines[2].endswith("|")


def test_drive_calibration_prints_its_figures(capsys) -> None:
    _module("drive_calibration").main()
    printed = capsys.readouterr().out
    for start in ("straight 30 rpm", "spin -30/30 rpm", "circle 20/40 rpm", "hard start",
                  "hard turn on friction 0.1, heading from gyro"):
        assert start in printed


def test_run_all_loop_and_mcap_for_every_shipped_scenario(tmp_path: Path, capsys) -> None:
    run_all = _module("run_all")
    out = tmp_path / "all.json"
    run_all.main(["--repeats", "1", "--duration-s", "0.5", "--skip-sweep", "--skip-video",
                  "--json", str(out)])
    printed = capsys.readouterr().out
    assert "loop/raw" in printed and "+mcap/raw" in printed
    report = json.loads(out.read_text())
    shipped = run_all.shipped_scenarios()
    assert len(shipped) >= 6 and all(p.name.startswith("paper_") for p in shipped)
    assert len(report["scenarios"]) == len(shipped)
    for f in report["scenarios"]:
        assert f["scenario"] in printed
        assert f["loop_with_mcap_over_raw"] == pytest.approx(
            f["loop_with_mcap_wall_s_median"] / f["raw_wall_s_median"])
        assert f["mcap_write_s_median"] > 0.0


def test_run_all_sweeps_on_one_and_n_workers(capsys) -> None:
    report = _module("run_all").measure_sweeps(runs=2, workers=2, duration_s=0.5)
    assert report["sweep"]["n"] == 2 and report["sweep"]["n_workers"]["runs"] == 2
    assert "speed-up" in capsys.readouterr().out


def test_run_all_video_against_a_bare_renderer() -> None:
    v = _module("run_all").video_against_bare(64, 36, 3, 1)
    assert (v["width"], v["height"]) == (64, 36) and v["frames"] >= 3
    assert v["video_over_bare"] == pytest.approx(v["video_fps"] / v["bare_fps"])
