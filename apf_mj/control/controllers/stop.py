# cython: annotation_typing=False
"""The built-in laws' stop rule: stop for good near the goal, pass waypoints without stopping.

Once the estimated distance to the goal is below ``stop_fraction * goal.tolerance_m`` the robot
stops (mode ``"arrived"``, ``done``, one ``"goal reached"`` event) and stays stopped. A waypoint
is never stopped at; a new target starts afresh. Compiled by Cython where the extension is built
(types in ``stop.pxd``).
"""

from __future__ import annotations

import math

from apf_mj.control.interface import Command, Target, Task

__all__ = ["GoalStop", "EVENT_GOAL_REACHED"]

EVENT_GOAL_REACHED = "goal reached"
_GOAL_EVENTS = (EVENT_GOAL_REACHED,)


class GoalStop:
    """The stop rule of one controller (see the module notes)."""

    def __init__(self, stop_fraction: float) -> None:
        fraction = float(stop_fraction)
        if not (fraction > 0.0 and fraction < math.inf):
            raise ValueError(f"stop_fraction: expected a finite value > 0, got {fraction!r}")
        self.stop_fraction = fraction
        self.stop_radius_m = 0.0
        self._active = -1.0
        self.arrived = False
        self._announce = False
        self.target_index = -1

    def reset(self, task: Task) -> None:
        """A new run: the goal's stop radius, nothing reached."""
        self.stop_radius_m = self.stop_fraction * task.goal.tolerance_m
        self.target_index = -1
        self.arrived = False

    def new_target(self, target: Target) -> bool:
        """True when ``target`` differs from last tick's (the controller starts afresh)."""
        if target.index == self.target_index:
            return False
        self.target_index = target.index
        self._active = self.stop_radius_m if target.is_goal else -1.0
        self.arrived = False
        return True

    def arrives(self, distance_m: float) -> bool:
        """True from the tick the estimated goal distance falls below the stop radius on."""
        if self.arrived:
            return True
        if distance_m < self._active:
            self.arrived = True
            self._announce = True
            return True
        return False

    def command(self, force_xy: tuple) -> Command:
        """The stopped robot's command (its first carries the ``"goal reached"`` event)."""
        events = _GOAL_EVENTS if self._announce else ()
        self._announce = False
        return Command(v_mps=0.0, omega_radps=0.0, mode="arrived", force_xy=force_xy,
                       events=events, done=True)
