"""apf-mj bench: the figures it reports are consistent (no timing is asserted)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from apf_mj.cli.tools import bench_command
from apf_mj.control import registry
from apf_mj.control.registry import register_controller
from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim import driver as loop
from apf_mj.tools.loop_cost import bench_loop, default_scenario, lidar_share

ENV1 = Path(__file__).resolve().parent.parent / "scenarios" / "paper_b_env1.toml"


def _check_figures(f: dict, ticks: int, steps_per_tick: int = 4) -> None:
    assert f["ticks"] == ticks and f["physics_steps"] == ticks * steps_per_tick
    for key in ("raw_wall_s_median", "loop_wall_s_median"):
        assert f[key] > 0.0
    assert f["loop_over_raw"] == pytest.approx(f["loop_wall_s_median"] / f["raw_wall_s_median"])
    assert f["loop_real_time_factor"] == pytest.approx(f["sim_time_s"] / f["loop_wall_s_median"])
    assert f["raw_real_time_factor"] == pytest.approx(f["sim_time_s"] / f["raw_wall_s_median"])
    assert f["overhead_us_per_tick"] == pytest.approx(
        (f["loop_wall_s_median"] - f["raw_wall_s_median"]) / ticks * 1e6)
    assert f["compiled"] is loop.COMPILED


def test_bench_loop_reports_the_same_work_for_loop_and_raw() -> None:
    scenario = load_scenario(ENV1, ["duration_s=2"])
    (f,) = bench_loop([scenario], repeats=2)
    assert f["repeats"] == 2
    assert f["scenario"] == "paper-b-env1" and f["controller"] == "apf_force"
    assert f["sim_time_s"] == pytest.approx(2.0)
    assert f["physics_dt_s"] == 0.005 and f["ctrl_dt_s"] == 0.02 and f["obstacles"] == 1
    assert f["failure"] is None  # the loop's own failures only: no timeout here
    _check_figures(f, 100)


def test_bench_loop_takes_one_scenario_per_controller() -> None:
    scenarios = [load_scenario(ENV1, ["duration_s=1"]),
                 load_scenario(ENV1, ["duration_s=1"], controller="distance_vector")]
    figures = bench_loop(scenarios, repeats=1)
    assert [f["controller"] for f in figures] == ["apf_force", "distance_vector"]
    for f in figures:
        assert f["repeats"] == 1
        _check_figures(f, 50)


def test_the_default_scenario_is_paper_b_env4() -> None:
    assert Path(default_scenario()).name == "paper_b_env4.toml"
    assert Path(default_scenario()).is_file()


def test_bench_command_prints_and_writes_the_figures(tmp_path: Path) -> None:
    lines: list[str] = []
    out = tmp_path / "bench.json"
    scenario = tmp_path / "short.toml"
    text = ENV1.read_text()
    assert "duration_s = 120.0" in text
    scenario.write_text(text.replace("duration_s = 120.0", "duration_s = 1.0"))
    assert bench_command(str(scenario), 1, str(out), lines.append, posts=40) == 0
    printed = "\n".join(lines)
    assert "raw ms" in printed and "loop ms" in printed and "loop/raw" in printed
    assert "compiled" in lines[0] or "interpreted" in lines[0]
    assert any(line.strip().startswith("apf_force") for line in lines)
    assert "with 40 posts the loop runs at" in printed
    result = json.loads(out.read_text())
    plain, lidar, woods = result["rows"]
    assert plain["repeats"] == 1 and plain["ticks"] == 50 and not plain["lidar"]
    assert lidar["lidar"] and lidar["label"] == "apf_force, lidar on"
    assert woods["obstacles"] == 40 and woods["label"] == "apf_force, 40 posts"
    assert 0.0 < result["posts_real_time_ratio"]
    share = result["lidar_share_of_loop"]
    if share is None:  # the lidar's run was not slower: timing noise, said instead of a figure
        assert "the lidar's cost: not computed: " in printed and result["lidar_share_why"]
    else:
        assert 0.0 < share < 1.0 and "the lidar costs" in printed


def test_bench_command_says_why_a_figure_cannot_be_computed(tmp_path: Path) -> None:
    """The lidar already on: no run without it, so no lidar cost (it printed -40 %); posts
    no more than the scenario's obstacles: no forest to compare."""
    scenario = tmp_path / "lidar.toml"
    text = ENV1.read_text().replace("duration_s = 120.0", "duration_s = 0.5")
    scenario.write_text(text + "\n[sensors.lidar]\nenabled = true\n")
    lines: list[str] = []
    out = tmp_path / "bench.json"
    assert bench_command(str(scenario), 1, str(out), lines.append, posts=1) == 0
    printed = "\n".join(lines)
    assert "%" not in printed
    assert "the lidar's cost: not computed: the scenario's lidar is already on" in printed
    assert "the cost of 1 posts: not computed: the scenario already has 1 obstacles" in printed
    result = json.loads(out.read_text())
    assert len(result["rows"]) == 1 and result["rows"][0]["lidar"]
    assert result["lidar_share_of_loop"] is None and "already on" in result["lidar_share_why"]
    assert result["posts_real_time_ratio"] is None and result["posts_why"]


def _row(lidar: bool, loop_s: float, ticks: int = 100) -> dict:
    return {"lidar": lidar, "loop_wall_s_median": loop_s, "ticks": ticks}


def test_lidar_share_is_a_share_of_the_time_a_tick_or_why_not() -> None:
    assert lidar_share(_row(False, 1.0), _row(True, 1.25)) == (pytest.approx(0.2), None)
    # per tick: a run with the lidar that ends sooner is compared tick for tick
    assert lidar_share(_row(False, 1.0), _row(True, 0.625, 50)) == (pytest.approx(0.2), None)
    for plain, on, needle in [
        (_row(True, 1.0), _row(True, 1.4), "already on"),
        (_row(False, 1.0), _row(True, 0.6), "timing noise"),
        (_row(False, 1.0), _row(True, 1.0), "timing noise"),
        (_row(False, 1.0), _row(True, 1.0, 0), "before its first tick"),
        (_row(False, 1.0), _row(False, 1.2), "no lidar"),
    ]:
        share, why = lidar_share(plain, on)
        assert share is None and needle in why


def test_bench_command_with_more_controllers_writes_a_list(tmp_path: Path, monkeypatch) -> None:
    """Each --controller is benched on the same world; one that fails shows its failure code."""
    from helpers import FaultyController

    class FailsAt10(FaultyController):
        def __init__(self) -> None:
            super().__init__("raise", at=10)

    monkeypatch.setattr(registry, "REGISTRY", registry.ControllerRegistry())
    register_controller("test_bench_fails", FailsAt10, replace=True)
    scenario = tmp_path / "short.toml"
    scenario.write_text(ENV1.read_text().replace("duration_s = 120.0", "duration_s = 1.0"))
    out = tmp_path / "bench.json"
    lines: list[str] = []
    assert bench_command(str(scenario), 1, str(out), lines.append, lidar=False, posts=0,
                         controllers=["distance_vector", "test_bench_fails"]) == 0
    figures = json.loads(out.read_text())["rows"]
    assert [f["controller"] for f in figures] == ["apf_force", "distance_vector",
                                                  "test_bench_fails"]
    # the 10th step raises: the physics was stepped after each of the 9 before it
    assert figures[2]["failure"]["code"] == "controller_error" and figures[2]["ticks"] == 9
    failing = next(line for line in lines if "test_bench_fails" in line)
    assert "(controller_error)" in failing
