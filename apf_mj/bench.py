"""Benchmarks of the closed loop against MuJoCo's own stepping, measured side by side.

For a scenario and each controller, :func:`bench_loop` times, in one process and interleaved
over ``repeats``:

* **raw**: ``mj_step`` of the same compiled world over the same number of physics steps,
  replaying the wheel commands the closed loop sent (so the physics does the same work: the same
  contacts and solver iterations), one ``mujoco.mj_step(model, data, nsub)`` call per tick;
* **loop**: the full closed loop of :func:`apf_mj.loop.run_loop` (sensors, odometry, the
  controller, Eq. 7, servo quantisation, metrics, trace), without any output writer.

It reports medians, the ratio loop/raw (the testbed's overhead plus the controller's own cost)
and real-time factors. Timings on a shared machine are noisy: compare the ratios.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import mujoco
import numpy as np

from apf_mj import loop
from apf_mj.actuators import RPM_TO_RADPS
from apf_mj.runner import build_controller, loop_config
from apf_mj.scenario import Scenario, load_scenario
from apf_mj.scene import WorldCache, configure, set_start_pose

__all__ = ["bench_loop", "bench_command", "default_scenario"]


def default_scenario() -> str:
    """Paper B's environment 4 (the repository's ``scenarios/paper_b_env4.toml``)."""
    return str(Path(__file__).resolve().parent.parent / "scenarios" / "paper_b_env4.toml")


def _raw_replay(world, config, ctrl_radps: np.ndarray) -> float:
    model = world.model
    configure(world, config.friction, config.physics_dt_s)
    data = mujoco.MjData(model)
    set_start_pose(world, data, *config.start)
    nsub = config.substeps
    ctrl = data.ctrl
    la, ra = world.handles.left_actuator, world.handles.right_actuator
    start = time.perf_counter()
    for left, right in ctrl_radps.tolist():
        ctrl[la] = left
        ctrl[ra] = right
        mujoco.mj_step(model, data, nsub)
    return time.perf_counter() - start


def bench_loop(scenarios: Sequence[Scenario], repeats: int = 5) -> list[dict]:
    """Closed loop against raw stepping for each scenario (one per controller); one dict of
    medians and ratios each, measured interleaved."""
    cache = WorldCache()
    rows = []
    for s in scenarios:
        world = cache.get(s.robot, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
        rows.append({"scenario": s, "world": world, "config": loop_config(s), "loop": [],
                     "raw": [], "sim": 0.0, "ticks": 0})
    for _ in range(max(1, repeats)):
        for row in rows:
            s, world, config = row["scenario"], row["world"], row["config"]
            result = loop.run_loop(world, config, build_controller(s))
            row["loop"].append(result.measures["wall_time_s"])
            row["sim"] = result.measures["sim_time_s"]
            tr = result.trace
            ticks = round(row["sim"] / config.ctrl_dt_s)  # the ticks the physics was stepped
            row["ticks"] = ticks
            ctrl = np.c_[tr["left_cmd_rpm"][:ticks], tr["right_cmd_rpm"][:ticks]] * RPM_TO_RADPS
            row["raw"].append(_raw_replay(world, config, ctrl))
            row["failure"] = result.measures["failure"]
    out = []
    for row in rows:
        s, config = row["scenario"], row["config"]
        loop_med = statistics.median(row["loop"])
        raw_med = statistics.median(row["raw"])
        sim_s = row["sim"]
        out.append({
            "scenario": s.name,
            "controller": s.controller.kind,
            "compiled": loop.COMPILED,
            "physics_dt_s": config.physics_dt_s,
            "ctrl_dt_s": config.ctrl_dt_s,
            "obstacles": len(s.obstacles),
            "sim_time_s": sim_s,
            "ticks": row["ticks"],
            "physics_steps": row["ticks"] * config.substeps,
            "repeats": len(row["loop"]),
            "raw_wall_s_median": raw_med,
            "loop_wall_s_median": loop_med,
            "loop_over_raw": loop_med / raw_med,
            "raw_real_time_factor": sim_s / raw_med,
            "loop_real_time_factor": sim_s / loop_med,
            "overhead_us_per_tick": (loop_med - raw_med) / max(row["ticks"], 1) * 1e6,
            "failure": row["failure"],
        })
    return out


def bench_command(
    scenario_path: str | None, repeats: int, json_path: str | None,
    echo: Callable[[str], None], controllers: Sequence[str] = (),
) -> int:
    """``apf-mj bench``: the scenario's own controller and each of ``controllers`` (registered
    names or ``module:Class``) on the same world; figures to ``echo`` (and JSON); exit status."""
    from apf_mj.io import write_json_atomic

    path = scenario_path or default_scenario()
    scenarios = [load_scenario(path)]
    scenarios += [load_scenario(path, controller=c) for c in controllers]
    figures = bench_loop(scenarios, repeats)
    first = figures[0]
    echo(f"{first['scenario']}: {first['sim_time_s']:.1f} s simulated, {first['physics_steps']} "
         f"steps of {first['physics_dt_s'] * 1e3:g} ms, {first['repeats']} repeats (medians), "
         f"loop {'compiled' if first['compiled'] else 'interpreted (extension not built)'}")
    echo(f"  {'controller':<40} {'raw ms':>8} {'loop ms':>8} {'loop/raw':>9} {'us/tick':>8} "
         f"{'rtf':>6}")
    for f in figures:
        note = "" if f["failure"] is None else f"  ({f['failure']['code']})"
        echo(f"  {f['controller']:<40} {f['raw_wall_s_median'] * 1e3:8.1f} "
             f"{f['loop_wall_s_median'] * 1e3:8.1f} {f['loop_over_raw']:9.3f} "
             f"{f['overhead_us_per_tick']:8.1f} {f['loop_real_time_factor']:6.0f}{note}")
    if json_path:
        write_json_atomic(json_path, figures if len(figures) > 1 else first)
    return 0
