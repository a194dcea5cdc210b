"""What the world generators and the path check need to know of a robot, read from its model.

The footprint (radius and how far ahead of the base origin it is centred) and the top speed
(the servos' real top wheel speed times the wheel radius) come from the compiled model
(:class:`apf_mj.sim.robot.RobotHandles`); only the goal tolerance, a property of the benchmark and
not of the robot, is written here. The grid cell, the margin and the clearance a robot needs to
turn in place follow from the footprint (``docs/worlds.md``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from apf_mj.sim.robots import RobotModel

__all__ = ["ROBOT_CYCLE", "GOAL_TOLERANCE_M", "DEFAULT_GOAL_TOLERANCE_M", "RobotFacts",
           "robot_facts"]

#: World ``i`` of a family runs on ``ROBOT_CYCLE[i % 2]`` where no robot is asked for (but
#: ``barn``: :data:`apf_mj.experiments.worlds.generate.FAMILY_ROBOTS`).
ROBOT_CYCLE: tuple[str, ...] = ("ddmr_xl430", "castor_wmr")

#: The goal tolerance of each robot's worlds: paper B's 0.1 m for the XL430 robot, a quarter
#: metre for paper A's 1 m castor robot (paper A's scenario uses 0.2 m); 0.2 m for the
#: TurtleBot3 Waffle Pi-like ``waffle_pi``, about its footprint radius (0.188 m) as paper B's
#: 0.1 m is the XL430 robot's (0.103 m); ROBOTIS' Nav2 parameters for the TurtleBot3 use 0.25 m;
#: a quarter metre for the 0.51 x 0.43 m ``jackal`` (about half its width; BARN's own rule, a
#: 1 m radius, is a scenario's ``goal.tolerance_m``).
GOAL_TOLERANCE_M: Mapping[str, float] = MappingProxyType({
    "ddmr_xl430": 0.1, "castor_wmr": 0.25,
    "waffle_pi": 0.2, "jackal": 0.25,
})
#: The goal tolerance of a robot without an entry in :data:`GOAL_TOLERANCE_M` (a robot file, a
#: registered robot): paper B's 0.1 m.
DEFAULT_GOAL_TOLERANCE_M: float = 0.1

#: Grid cell as a fraction of the footprint radius, and its bounds (m).
_CELL_PER_RADIUS = 1.0 / 6.0
_CELL_BOUNDS_M = (0.05, 0.15)
#: Free-space margin beyond the footprint radius, as a fraction of it.
_MARGIN_PER_RADIUS = 0.25


@dataclass(frozen=True)
class RobotFacts:
    """A robot's footprint, speed and the path check's grid for it, in SI units."""

    name: str
    footprint_radius_m: float
    """Radius of the circle round the robot's body."""
    footprint_offset_m: float
    """How far ahead of the base origin that circle is centred."""
    top_speed_mps: float
    """Top wheel speed times wheel radius: the fastest the robot drives straight."""
    goal_tolerance_m: float
    lidar_height_m: float
    """Height of the lidar's beam plane (0 without a lidar)."""

    @property
    def width_m(self) -> float:
        """The robot's width as the worlds are sized: twice the footprint radius."""
        return 2.0 * self.footprint_radius_m

    @property
    def margin_m(self) -> float:
        """Clearance asked beyond the footprint radius (a quarter of it)."""
        return _MARGIN_PER_RADIUS * self.footprint_radius_m

    @property
    def grow_m(self) -> float:
        """How far the obstacles are grown for the path check: footprint radius plus margin."""
        return self.footprint_radius_m + self.margin_m

    @property
    def turn_clearance_m(self) -> float:
        """Clearance round the base origin to turn in place: the footprint's offset plus its
        radius plus the margin."""
        return abs(self.footprint_offset_m) + self.grow_m

    @property
    def cell_m(self) -> float:
        """Grid cell of the path check: a sixth of the footprint radius, 0.05 to 0.15 m."""
        lo, hi = _CELL_BOUNDS_M
        return min(hi, max(lo, round(_CELL_PER_RADIUS * self.footprint_radius_m, 2)))

    @property
    def obstacle_height_m(self) -> float:
        """Height of generated posts, boxes and walls: 0.4 m above the lidar's plane, rounded
        to 0.1 m (so a sensed map sees them), at least 0.3 m."""
        return max(0.3, round(self.lidar_height_m + 0.4, 1))


def robot_facts(robot: str | RobotModel) -> RobotFacts:
    """The facts of ``robot`` (a robot's name or file, or a scenario's
    :attr:`~apf_mj.experiments.scenario.Scenario.robot_model`), compiled once per robot."""
    from apf_mj.sim.robots import resolve_robot

    return _facts(resolve_robot(robot))


@functools.cache
def _facts(robot: RobotModel) -> RobotFacts:
    from apf_mj.sim.scene import build_world

    handles = build_world(robot).handles
    top = handles.top_wheel_radps * handles.wheel_radius_m
    if not (math.isfinite(top) and top > 0):
        raise ValueError(f"robot {robot.name!r}: no finite top speed in its model")
    return RobotFacts(
        name=robot.name,
        footprint_radius_m=float(handles.footprint_radius_m),
        footprint_offset_m=float(handles.footprint_offset_m),
        top_speed_mps=float(top),
        goal_tolerance_m=GOAL_TOLERANCE_M.get(robot.name, DEFAULT_GOAL_TOLERANCE_M),
        lidar_height_m=float(handles.lidar_height_m),
    )
