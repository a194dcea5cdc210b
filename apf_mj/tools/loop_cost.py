"""The closed loop against MuJoCo's own stepping of the same world, side by side (``apf-mj
bench``, :mod:`apf_mj.cli.tools`): medians of interleaved repeats and their ratios; compare
ratios, not absolute figures.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

from apf_mj.control.factory import build_controller
from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.scenario.shipped import SCENARIOS_DIR
from apf_mj.sim import driver as loop
from apf_mj.sim.actuators import RPM_TO_RADPS
from apf_mj.sim.config import loop_config
from apf_mj.sim.scene import WorldCache, configure, set_start_pose
from apf_mj.sim.simulation import Simulation

__all__ = ["bench_loop", "default_scenario", "lidar_share", "python_drive", "forest"]


def default_scenario() -> str:
    """Paper B's environment 4, shipped (``apf_mj/scenarios/paper_b_env4.toml``)."""
    return str(SCENARIOS_DIR / "paper_b_env4.toml")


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


def python_drive(world, config, controller) -> float:
    """The run driven from Python, ``sim.step`` called a tick at a time from here: its wall
    time (as the compiled driver's is measured, from ``reset`` to the end)."""
    sim = Simulation.from_world(world, config, controller)
    obs = sim.reset()
    reset = getattr(controller, "reset", None)
    if reset is not None:
        reset(sim.task)
    while not sim.done:
        obs = sim.step(controller.step(obs)).observation
    return sim.measures["wall_time_s"]


def forest(scenario: Scenario, posts: int, seed: int = 0) -> Scenario:
    """``scenario`` with posts added to ``posts`` obstacles in all, scattered 3-6 m round the
    middle of its course: a forest the robot never reaches, so that only their cost shows."""
    rng = np.random.default_rng(seed)
    n = max(0, posts - len(scenario.obstacles))
    cx = 0.5 * (scenario.start.x_m + scenario.goal.x_m)
    cy = 0.5 * (scenario.start.y_m + scenario.goal.y_m)
    angle = rng.uniform(0.0, 2.0 * np.pi, n)
    radius = rng.uniform(3.0, 6.0, n)
    first = len(scenario.obstacles)
    extra = [f"obstacles.{first + i}={{x_m = {cx + r * np.cos(a):.3f}, "
             f"y_m = {cy + r * np.sin(a):.3f}, radius_m = 0.05}}"
             for i, (a, r) in enumerate(zip(angle, radius, strict=True))]
    return scenario.replace(extra) if extra else scenario


def bench_loop(scenarios: Sequence[Scenario], repeats: int = 5,
               labels: Sequence[str] | None = None) -> list[dict]:
    """Closed loop against raw stepping for each scenario; one dict of medians and ratios
    each, measured interleaved. ``labels`` name the rows (default: the controllers)."""
    cache = WorldCache()
    rows = []
    for s in scenarios:
        world = cache.get(s.robot_model, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
        rows.append({"scenario": s, "world": world, "config": loop_config(s), "loop": [],
                     "raw": [], "python": [], "sim": 0.0, "ticks": 0})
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
            if row is rows[0]:
                row["python"].append(python_drive(world, config, build_controller(s)))
            row["failure"] = result.measures["failure"]
    out = []
    for k, row in enumerate(rows):
        s, config = row["scenario"], row["config"]
        loop_med = statistics.median(row["loop"])
        raw_med = statistics.median(row["raw"])
        sim_s = row["sim"]
        out.append({
            "scenario": s.name,
            "controller": s.controller.kind,
            "label": labels[k] if labels is not None else s.controller.kind,
            "lidar": config.lidar is not None,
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
            "python_driver_us_per_tick": (statistics.median(row["python"]) - loop_med)
            / max(row["ticks"], 1) * 1e6 if row["python"] else None,
            "failure": row["failure"],
        })
    return out


def _per_tick_s(row: Mapping) -> float:
    return row["loop_wall_s_median"] / row["ticks"]


def lidar_share(plain: Mapping, lidar_on: Mapping) -> tuple[float | None, str | None]:
    """The lidar's share of the loop's time a tick, from two rows of :func:`bench_loop` (the
    same world without and with the lidar): ``(share, None)``, or ``(None, why)`` where the
    figure cannot be computed (the first row's lidar is on too, a run without ticks, or the
    run with the lidar faster than the one without: timing noise)."""
    if plain["lidar"]:
        return None, "the scenario's lidar is already on, so there is no run without it"
    if not lidar_on["lidar"]:
        return None, "the second run has no lidar"
    if plain["ticks"] < 1 or lidar_on["ticks"] < 1:
        return None, "a run ended before its first tick"
    without, with_lidar = _per_tick_s(plain), _per_tick_s(lidar_on)
    if with_lidar <= without:
        return None, (f"the run with the lidar was not slower ({with_lidar * 1e6:.1f} against "
                      f"{without * 1e6:.1f} us a tick): timing noise; more repeats may tell")
    return (with_lidar - without) / with_lidar, None
