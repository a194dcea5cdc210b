"""A run's scenario checked before it starts: a start footprint that overlaps an obstacle is
refused (:func:`check_start`), and so is a controller that needs a sensor the scenario lacks
(:func:`check_controller_sensors`)."""

from __future__ import annotations

import math
from typing import Any

from apf_mj.control.needs import declared_sensors
from apf_mj.control.record import controller_path
from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario.checks import check_needed_sensors

__all__ = ["check_controller_sensors", "check_start"]


def check_start(scenario: Any, world: Any) -> None:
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


def check_controller_sensors(scenario: Any, controller: Any) -> None:
    """Reject a scenario that lacks a sensor ``controller`` (the object that is to run)
    declares in its ``sensors`` (:mod:`apf_mj.control.needs`): a :class:`ScenarioError` naming
    the key to set (a declaration that is no tuple of sensor names: a
    :class:`~apf_mj.errors.ControllerSpecError`)."""
    who = f"the controller {controller_path(controller)}"
    needed = declared_sensors(controller, who)
    check_needed_sensors(scenario.sensors, needed, who, scenario.source)
