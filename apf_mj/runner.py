"""Running a scenario: world, controller, closed loop and the summary.json contract.

:func:`run_scenario` is the Python API behind ``apf-mj run``; :func:`run_command` is the command
itself (validation first, then the run, then the outputs, each written atomically).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from apf_mj.controllers import Controller, make_controller
from apf_mj.kinematics import wheel_speeds
from apf_mj.motion import PathWalker
from apf_mj.outputs.artefacts import ArtefactOptions
from apf_mj.scenario import Scenario, ScenarioError, load_scenario
from apf_mj.scene import World, WorldCache
from apf_mj.sim import MODE_CODES, LoopConfig, LoopResult, PolicyOutput, Trace, run_loop

__all__ = ["RunResult", "ControllerPolicy", "make_policy", "run_scenario", "summarise",
           "run_command", "SUMMARY_KEYS"]

#: Keys every summary.json has (the contract in docs/architecture.md), in order.
SUMMARY_KEYS: tuple[str, ...] = (
    "reached", "final_goal_error_m", "min_clearance_m", "collisions", "time_to_goal_s",
    "path_length_m", "odometry_error_m", "heading_error_rad", "max_wheel_rpm", "sim_time_s",
    "wall_time_s", "scenario",
)


class ControllerPolicy:
    """Adapts a field controller's (v, omega) to wheel speeds within the servo limit (Eq. 7)."""

    def __init__(self, controller: Controller, wheel_radius_m: float, half_track_m: float,
                 max_wheel_radps: float) -> None:
        self.controller = controller
        self._r = wheel_radius_m
        self._b = half_track_m
        self._max = max_wheel_radps
        self._codes = dict(MODE_CODES)
        wheel_speeds(0.0, 0.0, wheel_radius_m, half_track_m, max_wheel_radps)  # validates once

    def reset(self) -> None:
        """Reset the controller."""
        self.controller.reset()

    def set_obstacles(self, obstacles_xy) -> None:
        """Tell the controller where the obstacles are now (moving obstacles, each tick)."""
        self.controller.set_obstacles(obstacles_xy)

    def move_obstacle(self, index: int, x_m: float, y_m: float) -> None:
        """Tell the controller where one obstacle is now (cheaper than set_obstacles)."""
        self.controller.move_obstacle(index, x_m, y_m)

    def __call__(self, t_s: float, x_m: float, y_m: float, heading_rad: float) -> PolicyOutput:
        out = self.controller.step(t_s, x_m, y_m, heading_rad)
        v, omega = out.v_mps, out.omega_radps
        # Eq. 7 inline (the geometry was checked once); the scaling case goes through
        # kinematics.wheel_speeds, which pins the faster wheel exactly at the limit
        bw = self._b * omega
        right = (v + bw) / self._r
        left = (v - bw) / self._r
        if abs(right) > self._max or abs(left) > self._max:
            left, right = wheel_speeds(v, omega, self._r, self._b, self._max)
        mode = out.mode
        return PolicyOutput(
            left, right, v, omega, out.force_x, out.force_y,
            self._codes[mode], out.events, mode == "arrived",
        )


def make_policy(scenario: Scenario, world: World) -> ControllerPolicy:
    """The controller a scenario names (on its route, if any), wired to the robot of ``world``."""
    h = world.handles
    params = scenario.controller.params
    obstacles = scenario.obstacles
    offset = getattr(params, "control_point_offset_m", None)
    controller = make_controller(
        scenario.controller.kind,
        params,
        goal_xy=(scenario.goal.x_m, scenario.goal.y_m),
        stop_radius_m=params.stop_fraction * scenario.goal.tolerance_m,
        obstacles_xy=[(o.x_m, o.y_m) for o in obstacles],
        obstacle_radii=[o.radius_m for o in obstacles],
        ctrl_dt_s=scenario.sim.ctrl_dt_s,
        waypoints=scenario.route,
        control_point_offset_m=h.control_point_offset_m if offset is None else offset,
    )
    return ControllerPolicy(controller, h.wheel_radius_m, h.half_track_m, h.max_wheel_radps)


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
    s = scenario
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
        moving=moving_obstacles(s),
        stuck_timeout_s=s.sim.stuck_timeout_s,
    )


def moving_obstacles(scenario: Scenario) -> tuple[tuple[int, PathWalker], ...]:
    """The walkers of a scenario's moving obstacles, with their obstacle indices."""
    return tuple((i, o.walker()) for i, o in enumerate(scenario.obstacles) if o.moving)


def check_start(scenario: Scenario, world: World) -> None:
    """Reject a start pose whose footprint overlaps an obstacle (a user error)."""
    r = world.handles.footprint_radius_m
    off = world.handles.footprint_offset_m
    cx = scenario.start.x_m + off * math.cos(scenario.start.heading_rad)
    cy = scenario.start.y_m + off * math.sin(scenario.start.heading_rad)
    for i, (ox, oy) in enumerate(world.obstacle_xy):
        gap = math.hypot(cx - ox, cy - oy) - world.obstacle_radius_m[i] - r
        if gap < 0:
            raise ScenarioError(
                scenario.source, "start",
                f"a start whose robot footprint (radius {r:.3f} m) clears obstacles[{i}]",
                f"an overlap of {-gap:.3f} m",
            )


def run_scenario(scenario: Scenario, cache: WorldCache | None = None) -> RunResult:
    """Run ``scenario`` once and measure it against ground truth."""
    cache = cache if cache is not None else WorldCache()
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    check_start(scenario, world)
    policy = make_policy(scenario, world)
    return summarise(scenario, world, run_loop(world, loop_config(scenario), policy))


def summarise(scenario: Scenario, world: World, result: LoopResult) -> RunResult:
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
                    f"(tolerance {scenario.goal.tolerance_m} m): odometry drift")
            failure = {"code": "stopped_outside_tolerance", "text": text}
        else:
            failure = {"code": "timeout",
                       "text": f"goal not reached within duration_s = {scenario.duration_s} s"}
    summary = {
        "reached": reached,
        "final_goal_error_m": goal_error,
        "min_clearance_m": m["min_clearance_m"],
        "collisions": m["collisions"],
        "time_to_goal_s": m["arrival_time_s"] if reached else None,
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
) -> int:
    """``apf-mj run``: validate, run, write ``summary.json``, ``model.xml`` and the requested
    artefacts (MCAP log, plots, video); returns the exit status."""
    from apf_mj.io import prepare_output_dir, write_json_atomic, write_text_atomic
    from apf_mj.outputs.artefacts import check_artefacts, write_artefacts
    from apf_mj.outputs.record import record_from_run

    artefacts = artefacts if artefacts is not None else ArtefactOptions()

    sets = list(overrides)
    if seed is not None:
        sets.append(f"seed={seed}")
    scenario = load_scenario(scenario_path, sets)
    cache = WorldCache()
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    check_start(scenario, world)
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


