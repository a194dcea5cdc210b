"""A run's settings (:class:`LoopConfig`), read from a scenario or given directly.

Everything :class:`~apf_mj.sim.simulation.Simulation` needs besides the world and the
controller: rates, floor, sensors, start, route, walkers, the map the controller is told.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from apf_mj.control.interface import Target
from apf_mj.sim.motion import PathWalker
from apf_mj.sim.sensors.lidar import LidarSpec

if TYPE_CHECKING:
    from apf_mj.sim.scene import World

__all__ = ["LoopConfig", "loop_config", "moving_obstacles", "route_targets", "fine_margin_m"]


@dataclass(frozen=True)
class LoopConfig:
    """Everything a run needs besides the world and the controller."""

    duration_s: float
    physics_dt_s: float = 0.005
    ctrl_dt_s: float = 0.02
    friction: float = 1.0
    seed: int = 0
    heading_source: str = "gyro"
    gyro_noise_std_radps: float = 0.002
    gyro_bias_radps: float = 0.0
    encoder_bits: int = 32
    encoder_offset_counts: tuple[int, int] = (0, 0)
    """Register values of the (left, right) encoders at the start (tests use it near a wrap)."""
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    goal_xy: tuple[float, float] | None = None
    goal_tolerance_m: float = 0.1
    goal_must_stop: bool = True
    """True: the goal is reached once the robot is at rest within the tolerance (its controller's
    ``done``, or its true position still there for ``stuck_timeout_s``); False: as soon as the
    true position is within it, once every waypoint is passed, which ends the run."""
    waypoints: tuple[tuple[float, float, float], ...] = ()
    """``(x_m, y_m, tolerance_m)`` of each waypoint before the goal, in order."""
    settle_s: float = 1.0
    """After the controller reports ``done``, the run goes on until the wheels stop, at most
    this long."""
    stuck_timeout_s: float = math.inf
    """The run fails ('stuck') once the robot has not moved 1 cm for this long before arriving,
    outside the goal's tolerance; inside it the robot is at rest there, and the run ends reached."""
    moving: tuple[tuple[int, PathWalker], ...] = ()
    """Moving obstacles: (obstacle index, its walker). The world must hold them as mocap bodies."""
    known_map: bool = True
    """True: the controller is told every obstacle (the papers' a priori map); False: none."""
    lidar: LidarSpec | None = None
    """The robot's 2D lidar, or None for none (the robot model must have a ``lidar`` site)."""
    sensor_delay_ticks: int = 0
    """How many ticks old the encoder and gyro readings a controller gets are (0: this tick's)."""
    step_timeout_s: float = 10.0
    """A single controller call longer than this ends the run as ``controller_timeout``."""
    wall_timeout_s: float | None = None
    """The run's wall-clock budget (:func:`~apf_mj.sim.watchdog.wall_budget_s`; None: 60 s plus
    ten times ``duration_s``); past it the run ends as ``controller_timeout``."""
    map_radii_m: tuple[float, ...] | None = None
    """The obstacle radii the controller is told (the scenario's: 0 for paper B's points, built
    as posts of :data:`~apf_mj.sim.names.POINT_OBSTACLE_RADIUS_M`); None: the world's geoms'."""

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return max(1, round(self.ctrl_dt_s / self.physics_dt_s))


def moving_obstacles(scenario: Any) -> tuple[tuple[int, PathWalker], ...]:
    """The walkers of a scenario's moving obstacles, with their obstacle indices."""
    return tuple((i, o.walker()) for i, o in enumerate(scenario.obstacles) if o.moving)


def loop_config(scenario: Any) -> LoopConfig:
    """The run settings of a :class:`~apf_mj.experiments.scenario.Scenario`."""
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
        goal_must_stop=s.goal.must_stop,
        waypoints=tuple(s.route),
        moving=moving_obstacles(s),
        known_map=s.controller.map == "known",
        lidar=LidarSpec(
            beams=lidar.beams, fov_deg=lidar.fov_deg, range_min_m=lidar.range_min_m,
            range_max_m=lidar.range_max_m,
            rate_hz=lidar.rate_hz, noise_std_m=lidar.noise_std_m,
            noise_range_fraction=lidar.noise_range_fraction,
            dropout_fraction=lidar.dropout_fraction,
        ) if lidar.enabled else None,
        map_radii_m=tuple(o.radius_m for o in s.obstacles),
        stuck_timeout_s=s.sim.stuck_timeout_s,
        step_timeout_s=s.sim.step_timeout_s,
        wall_timeout_s=s.sim.wall_timeout_s,
    )


def route_targets(config: LoopConfig) -> tuple[Target, ...]:
    """The waypoints in order, then the goal."""
    gx, gy = config.goal_xy if config.goal_xy is not None else (math.nan, math.nan)
    n = len(config.waypoints)
    route = [Target(float(x), float(y), float(tol), i, False)
             for i, (x, y, tol) in enumerate(config.waypoints)]
    route.append(Target(float(gx), float(gy), float(config.goal_tolerance_m), n, True))
    return tuple(route)


def fine_margin_m(world: World, walkers: list, ctrl_dt_s: float) -> float:
    """The clearance below which the physics is stepped one step at a time: robot and obstacle
    close in by at most this in a tick (plus 5 mm)."""
    h = world.handles
    closing_mps = h.servo_limit_radps * h.wheel_radius_m + max(
        (w.max_speed_mps for w in walkers), default=0.0)
    return closing_mps * ctrl_dt_s + 0.005
