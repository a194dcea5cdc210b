"""apf-mj bench: the figures it reports are consistent (no timing is asserted)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from apf_mj import compiled
from apf_mj.bench import bench_command, bench_loop
from apf_mj.scenario import load_scenario

ENV1 = Path(__file__).resolve().parent.parent / "scenarios" / "paper_b_env1.toml"


def test_bench_loop_reports_the_same_work_for_loop_and_raw() -> None:
    scenario = load_scenario(ENV1, ["duration_s=2"])
    f = bench_loop(scenario, repeats=2)
    assert f["repeats"] == 2
    assert f["ticks"] == 100 and f["physics_steps"] == 400
    assert f["sim_time_s"] == pytest.approx(2.0)
    for key in ("raw_wall_s_median", "loop_wall_s_median"):
        assert f[key] > 0.0
    assert f["loop_over_raw"] == pytest.approx(f["loop_wall_s_median"] / f["raw_wall_s_median"])
    assert f["loop_real_time_factor"] == pytest.approx(f["sim_time_s"] / f["loop_wall_s_median"])
    assert f["compiled"] == compiled.available()
    if f["compiled"]:
        assert f["loop_over_raw_c"] == pytest.approx(
            f["loop_wall_s_median"] / f["raw_c_wall_s_median"])
        assert f["compiled_speedup"] == pytest.approx(
            f["interpreted_wall_s_median"] / f["loop_wall_s_median"])
        assert f["compiled_status"] is None


def test_bench_command_prints_and_writes_the_figures(tmp_path: Path) -> None:
    lines: list[str] = []
    out = tmp_path / "bench.json"
    scenario = tmp_path / "short.toml"
    text = ENV1.read_text()
    assert "duration_s = 120.0" in text
    scenario.write_text(text.replace("duration_s = 120.0", "duration_s = 1.0"))
    assert bench_command(str(scenario), 1, str(out), lines.append) == 0
    printed = "\n".join(lines)
    assert "raw mj_step" in printed and "closed loop" in printed and "loop / raw" in printed
    figures = json.loads(out.read_text())
    assert figures["repeats"] == 1 and figures["ticks"] == 50
