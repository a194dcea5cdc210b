# cython: annotation_typing=False
"""The monitors of a run: each watches one thing and says whether the run ends, and why.

A run ends with a failure ``{"code", "text"}`` when the robot leaves the floor or diverges
(:class:`FloorMonitor`), has not moved 1 cm for ``stuck_timeout_s`` before arriving, outside the
goal's tolerance (:class:`StuckMonitor`; still inside it, the robot is at rest at its goal) or
MuJoCo warns (:class:`WarningMonitor`). :class:`ClearanceMonitor`
measures the true clearance (the footprint circle every tick, the exact distance between the
geoms where an obstacle could come nearer) and :class:`~apf_mj.sim.metrics.ContactMonitor` counts
collisions; neither ends a run. A monitor of one's own is any object with ``check(sim)``
returning None or a failure, given to :class:`~apf_mj.sim.simulation.Simulation`. Compiled by
Cython where the extension is built (types in ``monitors.pxd``).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import mujoco
from cython.cimports.libc.math import cos, sin

from apf_mj.control import fields
from apf_mj.sim import metrics
from apf_mj.sim.metrics import ExactClearance

__all__ = ["Monitor", "FloorMonitor", "StuckMonitor", "WarningMonitor", "ClearanceMonitor",
           "failure"]

#: MuJoCo's warning counters are checked every this many ticks (and at the end of the run).
WARNING_CHECK_TICKS = 10
#: Away from obstacles (beyond the fine-stepping margin) the exact clearance is measured every
#: this many ticks; near one, every physics step.
EXACT_EVERY_TICKS = 5


class Monitor(Protocol):
    """A stop rule of one's own: called after every tick's row is recorded."""

    def check(self, sim: Any) -> dict | None:
        """None while the run may go on, else the failure ``{"code", "text"}`` that ends it."""


def failure(code: str, text: str) -> dict:
    """A run's failure as ``summary.json`` has it."""
    return {"code": code, "text": text}


class FloorMonitor:
    """Ends the run when the robot leaves the floor (|z| >= 1 m) or its state is not finite."""

    def check(self, x, y, z):
        """None while the robot is on the floor, else the failure ``left_floor``."""
        if abs(z) < 1.0 and fields.is_finite(x + y):
            return None
        return failure("left_floor", "the robot left the floor (or diverged)")


class StuckMonitor:
    """The true position's stillness: still is no 1 cm of motion for ``timeout_s`` before
    arriving (the controller's ``done``).

    Still outside the goal's tolerance (``tolerance_m`` around ``(goal_x, goal_y)``; a negative
    tolerance: no goal) is the failure ``stuck``; still inside it is rest at the goal:
    :attr:`at_rest` turns true, and the run ends as reached, whether or not the controller said
    ``done``.
    """

    def __init__(self, timeout_s, goal_x=0.0, goal_y=0.0, tolerance_m=-1.0):
        self.timeout_s = timeout_s
        self.goal_x = goal_x
        self.goal_y = goal_y
        self.tolerance_m = tolerance_m
        self.at_rest = False
        self.reset(0.0, 0.0, 0.0)

    def reset(self, x, y, t):
        """Start watching from ``(x, y)`` at time ``t``."""
        self.still_x = x
        self.still_y = y
        self.still_t = t

    def check(self, x, y, t, arrived):
        """None while the robot moves (or has arrived, or is at rest within the goal's
        tolerance: :attr:`at_rest`), else the failure ``stuck``."""
        if (x - self.still_x) ** 2 + (y - self.still_y) ** 2 > 1e-4:
            self.reset(x, y, t)
        elif not arrived and t - self.still_t >= self.timeout_s:
            if self.tolerance_m < 0:
                return failure("stuck", f"the robot has not moved 1 cm in {self.timeout_s:g} s "
                                        f"(at {x:.3f}, {y:.3f})")
            error = math.hypot(x - self.goal_x, y - self.goal_y)
            if error <= self.tolerance_m:
                self.at_rest = True
                return None
            return failure("stuck", f"the robot has not moved 1 cm in {self.timeout_s:g} s (at "
                                    f"{x:.3f}, {y:.3f}), {error:.3f} m from its goal "
                                    f"(tolerance {self.tolerance_m:g} m)")
        return None


class WarningMonitor:
    """Ends the run when MuJoCo warns (checked every :data:`WARNING_CHECK_TICKS` ticks)."""

    def __init__(self, data):
        self.counts = data.warning.number
        self.data = data

    def check(self, row):
        """None while MuJoCo has not warned, else the failure ``physics_warning``."""
        if row % WARNING_CHECK_TICKS == 0 and self.warned():
            return self.failure()
        return None

    def warned(self):
        """True if any of MuJoCo's warning counters is set."""
        counts = self.counts
        for i in range(len(counts)):
            if counts[i]:
                return True
        return False

    def failure(self):
        """The failure naming every warning MuJoCo gave."""
        kinds = [mujoco.mjtWarning(i).name for i, n in enumerate(self.data.warning.number) if n]
        return failure("physics_warning", "MuJoCo warned: " + ", ".join(kinds))


class ClearanceMonitor:
    """The true clearance: the footprint circle's every tick, the geoms' exact one where it
    could be the smallest so far (near an obstacle, every physics step)."""

    def __init__(self, model, data, robot_geoms, obstacle_geoms, truth, radius_m, offset_m):
        self.exact = ExactClearance(model, robot_geoms, obstacle_geoms, data)
        self.truth = truth
        self.radius_m = radius_m
        self.offset_m = offset_m
        self.min_footprint_m = math.inf

    def tick(self, data, x, y, yaw, row):
        """The footprint clearance at the pose ``(x, y, yaw)`` of tick ``row``."""
        fpx = x + self.offset_m * cos(yaw)
        fpy = y + self.offset_m * sin(yaw)
        clear = metrics.footprint_clearance(fpx, fpy, self.radius_m, self.truth)
        if clear < self.min_footprint_m:
            self.min_footprint_m = clear
        # only when the footprint says an obstacle could come nearer
        if clear < self.exact.best_m and row % EXACT_EVERY_TICKS == 0:
            self.exact.update(data, self.truth, fpx, fpy, self.radius_m)
        return clear

    def physics_step(self, data, x, y, yaw):
        """After a physics step near an obstacle: the exact clearance where it could be less."""
        fpx = x + self.offset_m * cos(yaw)
        fpy = y + self.offset_m * sin(yaw)
        if metrics.footprint_clearance(fpx, fpy, self.radius_m, self.truth) < self.exact.best_m:
            self.exact.update(data, self.truth, fpx, fpy, self.radius_m)

    @property
    def min_clearance_m(self):
        """The smallest exact clearance so far (inf before any measure)."""
        return self.exact.best_m
