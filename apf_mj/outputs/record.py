"""What every output writer gets: one finished run, whatever produced it.

A :class:`RunRecord` bundles the trace, the summary and the geometry that the MCAP log, the
video and the plots draw (obstacles with their influence circles, or a box's influence outline,
the goal with its tolerance).
``apf-mj run`` and ``apf-mj drive`` both build one.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from apf_mj.sim.scene import World
from apf_mj.sim.trace import Trace

__all__ = ["RunRecord", "record_from_run", "record_from_drive", "influence_distance_m"]


@dataclass
class RunRecord:
    """A finished run, ready for the output writers."""

    name: str
    """Scenario name (or ``"drive"``)."""
    world: World
    trace: Trace
    summary: dict
    goal_xy: tuple[float, float] | None
    goal_tolerance_m: float | None
    influence_radius_m: np.ndarray
    """Per obstacle, the distance from its centre within which it repels (radius + safe
    distance; for a box, its half-diagonal + safe distance, the circle round its influence
    outline), shape (N,); empty when there are no obstacles."""
    waypoints_xy: np.ndarray | None = None
    """Waypoints of a route, shape (K, 2), if any."""

    @property
    def influence_margin_m(self) -> np.ndarray:
        """Per obstacle, how far outside its surface its influence reaches, shape (N,): a box's
        influence outline is its rectangle grown by this (:meth:`Footprint.outline
        <apf_mj.experiments.scenario.geometry.Footprint.outline>`); 0 where it has none."""
        n = len(self.world.obstacle_xy)
        influence = np.zeros(n)
        given = np.asarray(self.influence_radius_m, dtype=float)[:n]
        influence[: len(given)] = given
        margin = influence - np.asarray(self.world.obstacle_radius_m, dtype=float)
        return np.where(influence > 0, np.maximum(margin, 0.0), 0.0)

    @property
    def obstacle_xy(self) -> np.ndarray:
        """Obstacle centres per tick, shape (ticks, N, 2): moving obstacles move."""
        n = len(self.world.obstacle_xy)
        xy = np.broadcast_to(self.world.obstacle_xy, (len(self.trace), n, 2)).copy()
        mocap = self.trace.mocap_pos
        for i, m in enumerate(self.world.obstacle_mocap):
            if m >= 0 and mocap is not None:
                xy[:, i, :] = mocap[:, m, :2]
        return xy


def influence_distance_m(params, robot=None) -> float:
    """The distance from an obstacle's surface within which a controller's field acts, drawn
    as the influence circles: its parameter named ``safe_distance_m`` or ending in
    ``influence_m`` (paper B's safe distance, paper A's rho_0); 0 when it has none. With
    ``robot`` (a :class:`~apf_mj.control.interface.RobotInfo`) a key left unset is taken as it
    resolves for that robot (the parameters' ``for_robot``, where they have one)."""
    if params is None or not dataclasses.is_dataclass(params):
        return 0.0
    if robot is not None and callable(getattr(params, "for_robot", None)):
        try:
            params = params.for_robot(robot)
        except Exception:  # a law of one's own whose rule fails: what the keys say
            pass
    for f in dataclasses.fields(params):
        if f.name == "safe_distance_m" or f.name.endswith("influence_m"):
            value = getattr(params, f.name)
            if isinstance(value, (int, float)) and math.isfinite(value) and value > 0:
                return float(value)
    return 0.0


def record_from_run(result) -> RunRecord:
    """A record of an ``apf-mj run`` (:class:`apf_mj.experiments.runner.RunResult`)."""
    from apf_mj.experiments.scenario.controller import controller_params
    from apf_mj.sim.simulation import robot_info

    s = result.scenario
    try:
        params = controller_params(s.controller)  # a Scenario built in Python: the defaults
    except Exception:  # a kind whose parameters have no defaults: no influence circles
        params = None
    safe = influence_distance_m(params, robot_info(result.world))
    built = result.world.obstacle_radius_m
    radii = np.array([o.radius_m if o.shape == "circle" else built[i]
                      for i, o in enumerate(s.obstacles)], dtype=float)
    return RunRecord(
        name=s.name,
        world=result.world,
        trace=result.trace,
        summary=result.summary,
        goal_xy=(s.goal.x_m, s.goal.y_m),
        goal_tolerance_m=s.goal.tolerance_m,
        influence_radius_m=radii + safe,
        waypoints_xy=np.array([(w.x_m, w.y_m) for w in s.waypoints], dtype=float).reshape(-1, 2)
        if s.waypoints else None,
    )


def record_from_drive(result) -> RunRecord:
    """A record of an ``apf-mj drive`` (:class:`apf_mj.tools.drive.DriveResult`)."""
    return RunRecord(
        name="drive",
        world=result.world,
        trace=result.loop.trace,
        summary=result.summary,
        goal_xy=None,
        goal_tolerance_m=None,
        influence_radius_m=np.zeros(0),
    )
