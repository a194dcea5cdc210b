"""Running a scenario: world, controller, closed loop and the summary.json contract.

:func:`run_scenario` is the Python API behind ``apf-mj run``; :func:`run_command` is the command
itself (validation first, then the run, then the outputs, each written atomically).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from apf_mj.errors import UsageError
from apf_mj.loop import LoopConfig, LoopResult, run_loop
from apf_mj.motion import PathWalker
from apf_mj.outputs.artefacts import ArtefactOptions
from apf_mj.registry import controller_spec
from apf_mj.robot import RobotHandles
from apf_mj.scenario import Scenario, ScenarioError, load_scenario
from apf_mj.scenario.plausibility import plausibility_warnings
from apf_mj.scene import World, WorldCache
from apf_mj.trace import Trace

__all__ = ["RunResult", "make_controller", "build_controller", "run_scenarios",
           "controller_name", "loop_config", "check_start", "check_warnings", "unit_warnings",
           "run_scenario", "summarise", "verdict_line", "run_command", "SUMMARY_KEYS"]

#: Keys every summary.json has (the contract in docs/architecture.md), in order.
SUMMARY_KEYS: tuple[str, ...] = (
    "reached", "final_goal_error_m", "min_clearance_m", "collisions", "time_to_goal_s",
    "path_length_m", "odometry_error_m", "heading_error_rad", "max_wheel_rpm", "sim_time_s",
    "wall_time_s", "scenario",
)


def make_controller(scenario: Scenario) -> Any:
    """A new controller of the scenario's ``controller.kind``, built from its parameters."""
    return controller_spec(scenario.controller.kind).build(scenario.controller.params)


class _Unbuilt:
    """Stands for a controller whose construction raised: the run fails at its start."""

    def __init__(self, error: Exception) -> None:
        self.error = error

    def reset(self, task: Any) -> None:
        raise RuntimeError(f"could not be built: {type(self.error).__name__}: {self.error}")

    def step(self, obs: Any) -> Any:  # pragma: no cover - reset fails first
        raise self.error


def build_controller(scenario: Scenario) -> Any:
    """:func:`make_controller`, or where the constructor raises a stand-in whose run fails at
    its start with ``controller_error`` (the controller's fault is its run's)."""
    try:
        return make_controller(scenario)
    except Exception as err:  # the user's constructor: the run's fault, not the testbed's
        return _Unbuilt(err)


def controller_name(scenario: Scenario, controller: Any = None) -> str:
    """What ran: the scenario's kind, or the class of a controller given from Python."""
    if controller is None:
        return scenario.controller.kind
    cls = controller if isinstance(controller, type) else type(controller)
    if getattr(controller, "step", None) is None and callable(controller):
        cls = controller
    return f"{getattr(cls, '__module__', '?')}:{getattr(cls, '__qualname__', repr(cls))}"


@dataclass
class RunResult:
    """Everything one scenario run produced."""

    scenario: Scenario
    world: World
    trace: Trace
    summary: dict

    @property
    def passed(self) -> bool:
        """Goal reached, no collision, no failure: exit status 0."""
        return bool(self.summary["reached"]) and self.summary["collisions"] == 0 \
            and self.summary["failure"] is None


def loop_config(scenario: Scenario) -> LoopConfig:
    """The loop settings of a scenario."""
    from apf_mj.sensors.lidar import LidarSpec

    s = scenario
    lidar = s.sensors.lidar
    return LoopConfig(
        duration_s=s.duration_s,
        physics_dt_s=s.sim.physics_dt_s,
        ctrl_dt_s=s.sim.ctrl_dt_s,
        friction=s.floor.friction,
        seed=s.seed,
        heading_source=s.sensors.heading_source,
        gyro_noise_std_radps=s.sensors.gyro_noise_std_radps,
        gyro_bias_radps=s.sensors.gyro_bias_radps,
        encoder_bits=s.sensors.encoder_bits,
        start=(s.start.x_m, s.start.y_m, s.start.heading_rad),
        goal_xy=(s.goal.x_m, s.goal.y_m),
        goal_tolerance_m=s.goal.tolerance_m,
        waypoints=tuple(s.route),
        moving=moving_obstacles(s),
        known_map=s.controller.map == "known",
        lidar=LidarSpec(
            beams=lidar.beams, range_min_m=lidar.range_min_m, range_max_m=lidar.range_max_m,
            rate_hz=lidar.rate_hz, noise_std_m=lidar.noise_std_m,
            noise_range_fraction=lidar.noise_range_fraction,
            dropout_fraction=lidar.dropout_fraction,
        ) if lidar.enabled else None,
        map_radii_m=tuple(o.radius_m for o in s.obstacles),
        stuck_timeout_s=s.sim.stuck_timeout_s,
    )


def moving_obstacles(scenario: Scenario) -> tuple[tuple[int, PathWalker], ...]:
    """The walkers of a scenario's moving obstacles, with their obstacle indices."""
    return tuple((i, o.walker()) for i, o in enumerate(scenario.obstacles) if o.moving)


def unit_warnings(scenario: Scenario, handles: RobotHandles) -> list[str]:
    """Values of ``scenario`` that are valid but almost surely a unit mistake, for the robot of
    ``handles`` (:func:`apf_mj.scenario.plausibility.plausibility_warnings`)."""
    speed = handles.top_wheel_radps * handles.wheel_radius_m
    out = plausibility_warnings(scenario, speed, speed / handles.half_track_m)
    if scenario.sensors.lidar.enabled:
        low = [i for i, o in enumerate(scenario.obstacles)
               if o.height_m <= handles.lidar_height_m]
        if low:
            out.append(f"{scenario.source}: obstacles[{low[0]}].height_m: "
                       f"{scenario.obstacles[low[0]].height_m:g} m is below the lidar "
                       f"({handles.lidar_height_m:.2f} m up), which cannot see it"
                       + (f" (nor {len(low) - 1} more obstacles)" if len(low) > 1 else ""))
    return out


def check_warnings(warnings: list[str], strict: bool, warn: Callable[[str], None]) -> None:
    """Hand each warning to ``warn``; with ``strict`` the first becomes a :class:`UsageError`."""
    for line in warnings:
        warn(f"warning: {line}")
    if strict and warnings:
        more = f" (and {len(warnings) - 1} more)" if len(warnings) > 1 else ""
        raise UsageError(f"--strict: {warnings[0]}{more}")


def check_start(scenario: Scenario, world: World) -> None:
    """Reject a start pose whose footprint overlaps an obstacle (a user error).

    The footprint circle is measured against each obstacle's outline: a circle's, or a box's
    (a scenario's box or wall) by the distance from the footprint's centre to the box. A world
    without ``obstacle_kind`` (a stand-in of the sweep's) is read as the scenario's shapes.
    """
    r = world.handles.footprint_radius_m
    off = world.handles.footprint_offset_m
    cx = scenario.start.x_m + off * math.cos(scenario.start.heading_rad)
    cy = scenario.start.y_m + off * math.sin(scenario.start.heading_rad)
    kinds = getattr(world, "obstacle_kind", None)
    for i, (ox, oy) in enumerate(world.obstacle_xy):
        if kinds is not None and len(kinds) == len(world.obstacle_xy):
            outline = world.obstacle_footprint(i)
        else:  # the sweep's stand-in: the scenario's shapes
            outline = scenario.obstacles[i].footprint
        if outline.kind == "box":
            gap = outline.map_obstacle().distance_m(cx, cy) - r
        else:
            gap = math.hypot(cx - ox, cy - oy) - world.obstacle_radius_m[i] - r
        if gap < 0:
            raise ScenarioError(
                scenario.source, "start",
                f"a start whose robot footprint (radius {r:.3f} m) clears obstacles[{i}]",
                f"an overlap of {-gap:.3f} m",
            )


def run_scenario(scenario: Scenario, cache: WorldCache | None = None,
                 controller: Any = None) -> RunResult:
    """Run ``scenario`` once and measure it against ground truth.

    ``controller`` (an object with ``step(obs)``, or a callable) replaces the scenario's
    ``controller.kind``; it is reset at the start of the run.
    """
    cache = cache if cache is not None else WorldCache()
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    check_start(scenario, world)
    law = build_controller(scenario) if controller is None else controller
    result = run_loop(world, loop_config(scenario), law)
    return summarise(scenario, world, result, controller_name(scenario, controller))


def run_scenarios(scenarios: list[Scenario], cache: WorldCache | None = None) -> list[RunResult]:
    """Run each scenario in turn with one world cache (sweeps run them in parallel)."""
    cache = cache if cache is not None else WorldCache()
    return [run_scenario(s, cache) for s in scenarios]


def _time_within(trace: Trace, gx: float, gy: float, tolerance_m: float) -> float | None:
    """The time from which the true position stays within the tolerance to the end."""
    if not len(trace):
        return None
    outside = np.hypot(trace["x_m"] - gx, trace["y_m"] - gy) > tolerance_m
    if outside[-1]:
        return None
    last_out = np.flatnonzero(outside)
    return float(trace["t_s"][last_out[-1] + 1]) if len(last_out) else float(trace["t_s"][0])


def summarise(scenario: Scenario, world: World, result: LoopResult,
              controller: str | None = None) -> RunResult:
    """The :class:`RunResult` of a finished loop of ``scenario`` (its verdict and summary)."""
    m = result.measures
    tx, ty, _ = m["true_pose"]
    goal_error = math.hypot(scenario.goal.x_m - tx, scenario.goal.y_m - ty)
    reached = goal_error <= scenario.goal.tolerance_m and m["failure"] is None
    failure = m["failure"]
    if failure is None and m["collisions"]:
        failure = {"code": "collision",
                   "text": f"{m['collisions']} robot-obstacle contact(s), first at "
                           f"{m['first_collision_time_s']:.2f} s"}
    if failure is None and not reached:
        if m["arrived"]:
            text = (f"the controller stopped {goal_error:.3f} m from the goal "
                    f"(tolerance {scenario.goal.tolerance_m} m): it said done there (odometry "
                    "drift, or a stop short of the goal)")
            failure = {"code": "stopped_outside_tolerance", "text": text}
        else:
            failure = {"code": "timeout",
                       "text": f"goal not reached within duration_s = {scenario.duration_s} s"}
    time_to_goal = m["arrival_time_s"]
    if time_to_goal is None:  # a controller that never says done: when it got there for good
        time_to_goal = _time_within(result.trace, scenario.goal.x_m, scenario.goal.y_m,
                                    scenario.goal.tolerance_m)
    summary = {
        "reached": reached,
        "final_goal_error_m": goal_error,
        "min_clearance_m": m["min_clearance_m"],
        "min_footprint_clearance_m": m.get("min_footprint_clearance_m"),
        "collisions": m["collisions"],
        "time_to_goal_s": time_to_goal if reached else None,
        "path_length_m": m["path_length_m"],
        "odometry_error_m": m["odometry_error_m"],
        "heading_error_rad": m["heading_error_rad"],
        "max_wheel_rpm": m["max_wheel_rpm"],
        "sim_time_s": m["sim_time_s"],
        "wall_time_s": m["wall_time_s"],
        "scenario": scenario.to_dict(),
        "passed": reached and m["collisions"] == 0 and failure is None,
        "failure": failure,
        "real_time_factor": m["real_time_factor"],
        "final_true_pose": m["true_pose"],
        "final_odometry_pose": m["odometry_pose"],
        "footprint_radius_m": world.handles.footprint_radius_m,
        "footprint_offset_m": world.handles.footprint_offset_m,
        "mujoco_warnings": m["mujoco_warnings"],
        "events": [{"t_s": t, "event": text} for t, text in result.trace.events],
        "controller": controller or scenario.controller.kind,
    }
    return RunResult(scenario, world, result.trace, summary)


def verdict_line(result: RunResult) -> str:
    """The one-line verdict ``apf-mj run`` prints."""
    s = result.summary
    clear = s["min_clearance_m"]
    clear_text = "n/a" if clear is None else f"{clear:.3f} m"
    head = "PASS" if result.passed else "FAIL"
    why = "" if result.passed else f" ({s['failure']['code']}: {s['failure']['text']})"
    ttg = s["time_to_goal_s"]
    return (
        f"{head} {result.scenario.name} seed {result.scenario.seed}: goal error "
        f"{s['final_goal_error_m']:.3f} m (tol {result.scenario.goal.tolerance_m} m), "
        f"clearance {clear_text}, collisions {s['collisions']}, "
        f"time {'-' if ttg is None else f'{ttg:.1f} s'}, rtf {s['real_time_factor']:.0f}x{why}"
    )


def run_command(
    scenario_path: str,
    out: str,
    seed: int | None,
    overrides: list[str],
    artefacts: ArtefactOptions | None = None,
    progress=None,
    echo: Callable[[str], None] = lambda line: None,
    warn: Callable[[str], None] = lambda line: None,
    controller: str | None = None,
    strict: bool = False,
) -> int:
    """``apf-mj run``: validate, run, write ``summary.json``, ``model.xml`` and the requested
    artefacts (MCAP log, plots, video); returns the exit status. ``controller`` (a registered
    name or ``module:Class``) replaces the scenario's controller."""
    from apf_mj.io import prepare_output_dir, write_json_atomic, write_text_atomic
    from apf_mj.outputs.artefacts import check_artefacts, write_artefacts
    from apf_mj.outputs.record import record_from_run

    artefacts = artefacts if artefacts is not None else ArtefactOptions()

    sets = list(overrides)
    if seed is not None:
        sets.append(f"seed={seed}")
    if controller is None:
        scenario = load_scenario(scenario_path, sets)
    else:
        scenario = load_scenario(scenario_path, sets, controller=controller)
    for note in getattr(scenario, "notes", ()):
        warn(note)
    cache = WorldCache()
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    check_start(scenario, world)
    check_warnings(unit_warnings(scenario, world.handles), strict, warn)
    check_artefacts(world.model, artefacts)
    out_dir = prepare_output_dir(out)
    result = run_scenario(scenario, cache)
    write_text_atomic(out_dir / "model.xml", result.world.to_xml())
    write_json_atomic(out_dir / "summary.json", result.summary)
    echo(verdict_line(result))
    try:
        write_artefacts(out_dir, record_from_run(result), artefacts, progress)
    except KeyboardInterrupt:
        warn("interrupted while writing artefacts")
        return 130
    if (result.summary["failure"] or {}).get("code") == "interrupted":
        return 130
    return 0 if result.passed else 1


