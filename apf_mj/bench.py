"""Benchmarks of the closed loop against MuJoCo's own stepping, measured side by side.

For a scenario, :func:`bench_loop` times, in one process and interleaved over ``repeats``:

* **raw**: ``mj_step`` of the same compiled world over the same number of physics steps,
  replaying the wheel commands the closed loop sent (so the physics does the same work: the same
  contacts and solver iterations): from Python, one ``mujoco.mj_step(model, data, nsub)`` call
  per control tick, and, where the compiled loop is available, also from C
  (:func:`apf_mj.compiled.replay`: no interpreter at all, the floor);
* **loop**: the full closed loop of :func:`apf_mj.sim.run_loop` (sensors, odometry, controller,
  servo quantisation, metrics, trace), without any output writer: compiled where it can be
  (:mod:`apf_mj.compiled`), and interpreted (``compiled=False``) for comparison.

It reports medians, the ratios loop/raw (the testbed's overhead) and real-time factors. Timings
on a shared machine are noisy: compare the ratios, not the absolute figures.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from apf_mj import compiled
from apf_mj.actuators import RPM_TO_RADPS
from apf_mj.runner import loop_config, make_policy
from apf_mj.scenario import Scenario, load_scenario
from apf_mj.scene import WorldCache, configure, set_start_pose
from apf_mj.sim import run_loop

__all__ = ["bench_loop", "bench_command", "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper_b_env4.toml"


def _raw_replay(world, config, ctrl_radps: np.ndarray, in_c: bool = False) -> float:
    model = world.model
    configure(world, config.friction, config.physics_dt_s)
    data = mujoco.MjData(model)
    set_start_pose(world, data, *config.start)
    nsub = config.substeps
    ctrl = data.ctrl
    la, ra = world.handles.left_actuator, world.handles.right_actuator
    if in_c:
        start = time.perf_counter()
        compiled.replay(model, data, ctrl_radps, la, ra, nsub)
        return time.perf_counter() - start
    start = time.perf_counter()
    for left, right in ctrl_radps.tolist():
        ctrl[la] = left
        ctrl[ra] = right
        mujoco.mj_step(model, data, nsub)
    return time.perf_counter() - start


def bench_loop(scenario: Scenario, repeats: int = 5) -> dict:
    """Closed loop against raw stepping for ``scenario``; returns medians and ratios."""
    cache = WorldCache()
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    config = loop_config(scenario)
    in_c = compiled.available()
    loop_s: list[float] = []
    interpreted_s: list[float] = []
    raw_s: list[float] = []
    raw_c_s: list[float] = []
    sim_s = 0.0
    ticks = 0
    for _ in range(max(1, repeats)):
        result = run_loop(world, config, make_policy(scenario, world))
        loop_s.append(result.measures["wall_time_s"])
        sim_s = result.measures["sim_time_s"]
        tr = result.trace
        ticks = len(tr) - 1
        ctrl = np.c_[tr["left_cmd_rpm"][:-1], tr["right_cmd_rpm"][:-1]] * RPM_TO_RADPS
        raw_s.append(_raw_replay(world, config, ctrl))
        if in_c:
            raw_c_s.append(_raw_replay(world, config, ctrl, in_c=True))
            interpreted = run_loop(world, config, make_policy(scenario, world), compiled=False)
            interpreted_s.append(interpreted.measures["wall_time_s"])
    loop_med = statistics.median(loop_s)
    raw_med = statistics.median(raw_s)
    extra: dict = {"compiled": in_c, "compiled_status": compiled.status(),
                   "policy_kind": compiled.policy_kind(world, make_policy(scenario, world))}
    if in_c:
        raw_c_med = statistics.median(raw_c_s)
        interpreted_med = statistics.median(interpreted_s)
        extra.update({
            "raw_c_wall_s_median": raw_c_med,
            "loop_over_raw_c": loop_med / raw_c_med,
            "raw_c_real_time_factor": sim_s / raw_c_med,
            "interpreted_wall_s_median": interpreted_med,
            "interpreted_over_raw": interpreted_med / raw_med,
            "interpreted_real_time_factor": sim_s / interpreted_med,
            "compiled_speedup": interpreted_med / loop_med,
        })
    return {
        "scenario": scenario.name,
        "physics_dt_s": config.physics_dt_s,
        "ctrl_dt_s": config.ctrl_dt_s,
        "sim_time_s": sim_s,
        "ticks": ticks,
        "physics_steps": ticks * config.substeps,
        "repeats": len(loop_s),
        "raw_wall_s_median": raw_med,
        "loop_wall_s_median": loop_med,
        "loop_over_raw": loop_med / raw_med,
        "raw_real_time_factor": sim_s / raw_med,
        "loop_real_time_factor": sim_s / loop_med,
        "loop_wall_s_per_sim_s": loop_med / sim_s,
        "raw_wall_s_per_sim_s": raw_med / sim_s,
        "overhead_us_per_tick": (loop_med - raw_med) / max(ticks, 1) * 1e6,
        **extra,
    }


def bench_command(
    scenario_path: str | None, repeats: int, json_path: str | None,
    echo: Callable[[str], None],
) -> int:
    """``apf-mj bench``: hand the figures to ``echo`` (and write them as JSON); exit status."""
    from apf_mj.io import write_json_atomic

    path = scenario_path or str(DEFAULT_SCENARIO)
    figures = bench_loop(load_scenario(path), repeats)
    echo(
        f"{figures['scenario']}: {figures['sim_time_s']:.1f} s simulated, "
        f"{figures['physics_steps']} steps of {figures['physics_dt_s'] * 1e3:g} ms, "
        f"{figures['repeats']} repeats (medians)\n"
        f"  raw mj_step   {figures['raw_wall_s_median'] * 1e3:8.1f} ms  "
        f"real-time x{figures['raw_real_time_factor']:.0f}\n"
        f"  closed loop   {figures['loop_wall_s_median'] * 1e3:8.1f} ms  "
        f"real-time x{figures['loop_real_time_factor']:.0f}\n"
        f"  loop / raw    {figures['loop_over_raw']:.3f}  "
        f"({figures['overhead_us_per_tick']:.1f} us per control tick)"
    )
    if figures["compiled"]:
        echo(
            f"  raw mj_step from C {figures['raw_c_wall_s_median'] * 1e3:8.1f} ms  "
            f"real-time x{figures['raw_c_real_time_factor']:.0f}; "
            f"loop / raw from C {figures['loop_over_raw_c']:.3f}\n"
            f"  interpreted loop   {figures['interpreted_wall_s_median'] * 1e3:8.1f} ms  "
            f"real-time x{figures['interpreted_real_time_factor']:.0f} "
            f"(the compiled loop is x{figures['compiled_speedup']:.2f} faster)"
        )
    else:
        echo(f"  (interpreted loop: {figures['compiled_status']})")
    if json_path:
        write_json_atomic(json_path, figures)
    return 0
