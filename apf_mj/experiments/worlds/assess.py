"""A scenario's difficulty figures from the path check: :func:`difficulty` (any scenario) and
:func:`assess` (the figures with the path, and the generators' stricter start and goal rule).

The footprint circle (the robot model's radius, plus a margin of a quarter of it) must go from
the start through the waypoints in turn to the goal past the static obstacles
(:class:`~apf_mj.experiments.worlds.freespace.FreeSpace`); the footprint at the start pose (centred
its offset ahead of the base) must be clear too; with moving obstacles, some start delay must keep
the robot clear of them on that path at its top speed (:mod:`apf_mj.experiments.worlds.walkers`).
Otherwise :class:`NoPathError` says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.worlds.freespace import FreeSpace, NoPathError
from apf_mj.experiments.worlds.robots import RobotFacts, robot_facts
from apf_mj.experiments.worlds.walkers import START_DELAYS_S, clear_start_delay_s

__all__ = ["DIFFICULTY_KEYS", "Assessment", "NoPathError", "assess", "difficulty"]

#: The keys of a difficulty dict, in order.
DIFFICULTY_KEYS: tuple[str, ...] = (
    "narrowest_gap_m", "shortest_path_m", "path_ratio", "optimal_time_s"
)


@dataclass(frozen=True)
class Assessment:
    """What the path check found for one scenario."""

    difficulty: dict[str, float]
    path_m: np.ndarray
    """The shortest path's corners, shape (K, 2)."""
    start_delay_s: float | None
    """The first start delay that clears the moving obstacles (None without any)."""
    facts: RobotFacts


def _route_points(scenario: Scenario) -> tuple[list[tuple[float, float]], list[str]]:
    points = [(scenario.start.x_m, scenario.start.y_m)]
    labels = ["start"]
    for j, w in enumerate(scenario.waypoints):
        points.append((w.x_m, w.y_m))
        labels.append(f"waypoints[{j}]")
    points.append((scenario.goal.x_m, scenario.goal.y_m))
    labels.append("goal")
    return points, labels


def assess(scenario: Scenario, *, turn_in_place: bool = False,
           walkers: bool = True) -> Assessment:
    """The path check of ``scenario`` (see the module notes) and its figures.

    ``turn_in_place``: the start and the goal must also leave room to turn the footprint
    round the base origin (:attr:`RobotFacts.turn_clearance_m`), as generated worlds do.
    ``walkers``: the moving obstacles must be cleared by some start delay (False: only the
    static path is checked, as for a user's own worlds). Raises :class:`NoPathError`.
    """
    facts = robot_facts(scenario.robot_model)
    static = [o.footprint for o in scenario.obstacles if not o.moving]
    points, labels = _route_points(scenario)
    space = FreeSpace(static, points, facts.grow_m, facts.cell_m)
    heading = scenario.start.heading_rad
    fx = scenario.start.x_m + facts.footprint_offset_m * math.cos(heading)
    fy = scenario.start.y_m + facts.footprint_offset_m * math.sin(heading)
    if space.point_clearance_m(fx, fy) < facts.grow_m:
        raise NoPathError(
            f"the footprint at the start pose (centred at {fx:.3g}, {fy:.3g}) has "
            f"{space.point_clearance_m(fx, fy):.3g} m of clearance; it needs "
            f"{facts.grow_m:.3g} m (radius plus margin)")
    if turn_in_place:
        for (x, y), name in ((points[0], "start"), (points[-1], "goal")):
            clear = space.point_clearance_m(x, y)
            if clear < facts.turn_clearance_m:
                raise NoPathError(f"{name}: {clear:.3g} m of clearance, less than the "
                                  f"{facts.turn_clearance_m:.3g} m needed to turn in place")
    route = space.route(points, labels)
    delay = None
    movers = [o for o in scenario.obstacles if o.moving] if walkers else []
    if movers:
        delay = clear_start_delay_s(
            movers, route.points_m, footprint_radius_m=facts.footprint_radius_m,
            footprint_offset_m=facts.footprint_offset_m, speed_mps=facts.top_speed_mps,
            margin_m=facts.margin_m, start_heading_rad=heading)
        if delay is None:
            raise NoPathError(
                f"no start delay of {START_DELAYS_S[0]:g} to {START_DELAYS_S[-1]:g} s keeps "
                "the footprint clear of the moving obstacles along the shortest path at top "
                "speed")
    straight = float(sum(math.dist(a, b) for a, b in zip(points[:-1], points[1:], strict=True)))
    figures = {
        "narrowest_gap_m": route.narrowest_gap_m,
        "shortest_path_m": route.length_m,
        "path_ratio": route.length_m / straight if straight > 0 else 1.0,
        "optimal_time_s": route.length_m / facts.top_speed_mps,
    }
    return Assessment({k: round(float(figures[k]), 4) for k in DIFFICULTY_KEYS},
                      route.points_m, delay, facts)


def difficulty(scenario: Scenario, walkers: bool = True) -> dict[str, Any]:
    """The difficulty figures of ``scenario``: ``narrowest_gap_m``, ``shortest_path_m``,
    ``path_ratio`` (shortest path over the straight line through the waypoints in turn) and
    ``optimal_time_s`` (shortest path over the robot's top speed), floats.

    Raises :class:`NoPathError` (a ``ValueError``) when no collision-free path exists, or
    when no start delay clears the moving obstacles (unless ``walkers`` is False); never
    returns None.
    """
    return assess(scenario, walkers=walkers).difficulty
