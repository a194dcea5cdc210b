"""The checks that involve more than one key (run after every table is valid)."""

from __future__ import annotations

import dataclasses
import math

from apf_mj.errors import ScenarioError
from apf_mj.names import POINT_OBSTACLE_RADIUS_M
from apf_mj.scenario.schema import MAX_OBSTACLE_SPEED_MPS, MAX_PHYSICS_STEPS, Obstacle, Scenario
from apf_mj.scenario.spec import got, num

__all__ = ["MULTIPLE_RTOL", "check_motion", "cross_check"]

#: Relative tolerance of the "ctrl_dt_s is an integer multiple of physics_dt_s" check.
MULTIPLE_RTOL = 1e-9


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


def cross_check(s: Scenario, source: str) -> None:
    """Checks that involve more than one key."""
    ratio = s.sim.ctrl_dt_s / s.sim.physics_dt_s
    if round(ratio) < 1 or abs(ratio - round(ratio)) > MULTIPLE_RTOL * ratio:
        err = ScenarioError(
            source,
            "sim.ctrl_dt_s",
            f"an integer multiple of sim.physics_dt_s = {num(s.sim.physics_dt_s)}",
            got(s.sim.ctrl_dt_s),
        )
        err.related = ("sim.physics_dt_s",)
        raise err
    steps = s.duration_s / s.sim.physics_dt_s
    if steps > MAX_PHYSICS_STEPS:
        err = ScenarioError(
            source,
            "duration_s",
            f"at most {MAX_PHYSICS_STEPS:,} physics steps (duration_s / sim.physics_dt_s)",
            f"{num(s.duration_s)} s at {num(s.sim.physics_dt_s)} s, {steps:,.0f} steps",
        )
        err.related = ("sim.physics_dt_s",)
        raise err
    for i, ob in enumerate(s.obstacles):
        check_motion(ob, f"obstacles[{i}]", source)
    points = [("start", s.start.x_m, s.start.y_m), ("goal", s.goal.x_m, s.goal.y_m)]
    points += [(f"waypoints[{j}]", w.x_m, w.y_m) for j, w in enumerate(s.waypoints)]
    for i, ob in enumerate(s.obstacles):
        radius = max(ob.radius_m, POINT_OBSTACLE_RADIUS_M)
        for key, x, y in points:
            distance = math.hypot(x - ob.x_m, y - ob.y_m)
            if distance < radius:
                err = ScenarioError(
                    source,
                    key,
                    f"a point outside obstacles[{i}] (centre x_m = {num(ob.x_m)}, "
                    f"y_m = {num(ob.y_m)}, radius {num(radius)} m)",
                    f"x_m = {num(x)}, y_m = {num(y)}, {distance:.3g} m from its centre",
                )
                err.related = (f"obstacles[{i}]",)
                raise err
