"""The environment's reward: :class:`Reward` (its terms and weights) and
:class:`GeodesicDistance` (the distance to the goal it measures progress along).

Each step's reward is

    ``progress_per_m * (d_before - d_after) + time_per_s * ctrl_dt_s``
    ``+ success`` (the episode ends reached) ``+ collision`` (it ends in a collision)

where ``d`` is the geodesic distance to the goal from the robot's TRUE footprint centre: the
wavefront of :class:`~apf_mj.control.navfield.NavigationField` over the true map (the obstacles
as built) inflated by the robot's footprint radius, so the distance has no local minima and a
dead end pays nothing for entering it. The reward reads ground truth (``Simulation.truth``); the
observation never does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from apf_mj.control.navfield import NavigationField, grid_frame

__all__ = ["GeodesicDistance", "Reward"]

#: The wavefront's cell as a fraction of the footprint radius, and its bounds (m).
_CELL_PER_RADIUS = 0.25
_CELL_MIN_M = 0.02
_CELL_MAX_M = 0.1


@dataclass(frozen=True)
class Reward:
    """The weights of the reward's terms (see the module); every one may be 0."""

    progress_per_m: float = 1.0
    """Paid per metre of geodesic distance to the goal gained (lost: the same, negative)."""
    time_per_s: float = -0.1
    """Paid per simulated second (a cost: negative)."""
    success: float = 10.0
    """Paid once, when the episode ends with the goal reached (the summary's ``reached``)."""
    collision: float = -10.0
    """Paid once, when the episode ends in a robot-obstacle contact."""

    def __post_init__(self) -> None:
        for name in ("progress_per_m", "time_per_s", "success", "collision"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError(f"reward.{name}: expected a finite number, got {value!r}")

    def step(self, gained_m: float, dt_s: float) -> float:
        """The reward of a step that gained ``gained_m`` of geodesic distance in ``dt_s``."""
        return self.progress_per_m * gained_m + self.time_per_s * dt_s

    def end(self, reached: bool, collided: bool) -> float:
        """The one-off terms of an episode's end."""
        return (self.success if reached else 0.0) + (self.collision if collided else 0.0)


class GeodesicDistance:
    """The geodesic distance to ``goal_xy`` over the free space of ``obstacles`` (an
    :class:`~apf_mj.control.fields.ObstacleArrays`, the true map) grown by
    ``footprint_radius_m``; ``points`` (the start, the goal, the obstacles' extents) bound the
    grid. Where the point stands in a grown cell, the nearest free cell's distance; where no
    free cell reaches the goal, the straight distance."""

    def __init__(self, obstacles, goal_xy: tuple[float, float], footprint_radius_m: float,
                 points: list[tuple[float, float]]) -> None:
        cell = min(_CELL_MAX_M, max(_CELL_MIN_M, _CELL_PER_RADIUS * footprint_radius_m))
        frame = grid_frame(points, max(1.0, 4.0 * footprint_radius_m), cell)
        self.field = NavigationField(obstacles, frame, goal_xy, footprint_radius_m, 0.0)
        self.goal_xy = (float(goal_xy[0]), float(goal_xy[1]))
        self._cost = self.field.cost_m
        self._rows = np.asarray(self._cost, dtype=float).tolist()  # Python floats: fast reads
        frame = self.field.frame
        self._x0, self._y0, self._cell = frame.x0_m, frame.y0_m, frame.cell_m
        self._nx, self._ny = frame.nx, frame.ny

    def distance_m(self, x_m: float, y_m: float) -> float:
        """The distance from ``(x_m, y_m)``: the bilinear blend of the four cells round it
        that reach the goal (the nearest free cell's where none does)."""
        field = self.field
        if not field.reachable:
            return math.hypot(self.goal_xy[0] - x_m, self.goal_xy[1] - y_m)
        fx = (x_m - self._x0) / self._cell
        fy = (y_m - self._y0) / self._cell
        c0 = math.floor(fx)
        r0 = math.floor(fy)
        tx = fx - c0
        ty = fy - r0
        rows, nx, ny = self._rows, self._nx, self._ny
        total = weight = 0.0
        for r, wr in ((r0, 1.0 - ty), (r0 + 1, ty)):
            if wr <= 0.0 or not 0 <= r < ny:
                continue
            row = rows[r]
            for c, wc in ((c0, 1.0 - tx), (c0 + 1, tx)):
                if wc > 0.0 and 0 <= c < nx:
                    d = row[c]
                    if d < math.inf:
                        w = wr * wc
                        total += w * d
                        weight += w
        if weight > 0.0:
            return total / weight
        frame = field.frame
        straight = math.hypot(self.goal_xy[0] - x_m, self.goal_xy[1] - y_m)
        near = field.nearest_free(*frame.cell(x_m, y_m))
        cost = self._cost
        if near is not None and float(cost[near]) < math.inf:
            return float(cost[near])
        return straight
