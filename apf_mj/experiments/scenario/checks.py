"""The checks that involve more than one key (run after every table is valid)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario.schema import (
    MAX_OBSTACLE_SPEED_MPS,
    MAX_PHYSICS_STEPS,
    ControllerConfig,
    LidarConfig,
    Obstacle,
    SensorConfig,
    SimConfig,
)
from apf_mj.experiments.scenario.shapes import check_shape, describe_obstacle, point_inside
from apf_mj.experiments.scenario.spec import got, num

__all__ = ["MULTIPLE_RTOL", "SENSOR_KEYS", "check_motion", "check_needed_sensors",
           "check_obstacles", "check_rates", "check_sensors"]

#: Relative tolerance of the "ctrl_dt_s is an integer multiple of physics_dt_s" check.
MULTIPLE_RTOL = 1e-9

#: The sensors a scenario can leave out, each with the key that fits it (the encoders and the
#: gyro are always fitted).
SENSOR_KEYS: dict[str, str] = {"lidar": "sensors.lidar.enabled"}


def check_motion(ob: Obstacle, key: str, source: str) -> None:
    """A moving obstacle needs a speed; a static one takes no motion keys."""
    if ob.path:
        if not ob.speed_mps > 0:
            err = ScenarioError(
                source,
                f"{key}.speed_mps",
                f"a speed > 0 and <= {MAX_OBSTACLE_SPEED_MPS} for an obstacle with a path",
                got(ob.speed_mps),
            )
            err.related = (f"{key}.path",)
            raise err
        return
    defaults = {f.name: f.default for f in dataclasses.fields(Obstacle)}
    for name in ("speed_mps", "path_mode", "start_time_s"):
        value = getattr(ob, name)
        if value != defaults[name]:
            err = ScenarioError(
                source,
                f"{key}.{name}",
                f"{got(defaults[name])} (the default) for an obstacle without a path; give "
                f"{key}.path to make it move",
                got(value),
            )
            err.related = (f"{key}.path",)
            raise err


def check_rates(sim: SimConfig, duration_s: float, source: str) -> None:
    """The control period is a whole number of physics steps; the run is not absurdly long."""
    ratio = sim.ctrl_dt_s / sim.physics_dt_s
    if round(ratio) < 1 or abs(ratio - round(ratio)) > MULTIPLE_RTOL * ratio:
        err = ScenarioError(
            source,
            "sim.ctrl_dt_s",
            f"an integer multiple of sim.physics_dt_s = {num(sim.physics_dt_s)}",
            got(sim.ctrl_dt_s),
        )
        err.related = ("sim.physics_dt_s",)
        raise err
    steps = duration_s / sim.physics_dt_s
    if steps > MAX_PHYSICS_STEPS:
        err = ScenarioError(
            source,
            "duration_s",
            f"at most {MAX_PHYSICS_STEPS:,} physics steps (duration_s / sim.physics_dt_s)",
            f"{num(duration_s)} s at {num(sim.physics_dt_s)} s, {steps:,.0f} steps",
        )
        err.related = ("sim.physics_dt_s",)
        raise err


def check_obstacles(
    obstacles: Sequence[Obstacle], points: Sequence[tuple[str, float, float]], source: str
) -> None:
    """Each obstacle's motion and shape are valid, and no named point (key, x, y) lies inside
    one."""
    for i, ob in enumerate(obstacles):
        check_motion(ob, f"obstacles[{i}]", source)
        check_shape(ob, f"obstacles[{i}]", source)
    for i, ob in enumerate(obstacles):
        for key, x, y in points:
            inside = point_inside(ob, x, y)
            if inside is not None:
                err = ScenarioError(
                    source, key, f"a point outside obstacles[{i}] ({describe_obstacle(ob)})",
                    inside,
                )
                err.related = (f"obstacles[{i}]",)
                raise err


def check_sensors(lidar: LidarConfig, controller: ControllerConfig, source: str) -> None:
    """The lidar's range interval is not empty; a sensed map needs the lidar."""
    if not lidar.range_min_m < lidar.range_max_m:
        err = ScenarioError(
            source,
            "sensors.lidar.range_min_m",
            f"a range < sensors.lidar.range_max_m = {num(lidar.range_max_m)}",
            got(lidar.range_min_m),
        )
        err.related = ("sensors.lidar.range_max_m",)
        raise err
    if controller.map == "sensed" and not lidar.enabled:
        err = ScenarioError(
            source,
            "controller.map",
            "'known' unless sensors.lidar.enabled = true (a sensed map is what the lidar sees)",
            got(controller.map),
        )
        err.related = ("sensors.lidar.enabled",)
        raise err


def check_needed_sensors(sensors: SensorConfig, needed: Sequence[str], who: str,
                         source: str) -> None:
    """Each sensor in ``needed`` (a controller's declared ``sensors``) is fitted; ``who``
    names the controller (``controller.kind 'lidar_law'``)."""
    fitted = {"lidar": sensors.lidar.enabled}
    for name in needed:
        key = SENSOR_KEYS.get(name)
        if key is not None and not fitted[name]:
            err = ScenarioError(
                source, key,
                f"true, as {who} needs the {name} (its sensors = {tuple(needed)!r}); set "
                f"{key} = true", "false")
            err.related = ("controller.kind",)
            raise err
