"""A law's defaults written for one robot, scaled to the robot it drives.

The papers give their laws' numbers for their own robot: paper A's (``castor_wmr``, a 1.5 m/s
robot of footprint radius 0.78 m) and paper B's (``ddmr_xl430``, 0.2 m/s and 0.10 m). A key left
unset takes the paper's number scaled by how the robot differs from the paper's robot: a speed by
the ratio of the top speeds, a yaw rate by the ratio of the top yaw rates, a length by the ratio
of the footprint radii (:func:`scale_of`, :func:`scaled`). Gains (forces per distance, ``eta``'s
m^3) are not scaled. On the paper's own robot each ratio is exactly 1, so every default is the
paper's number to the bit; a robot whose figure is within :data:`SAME_FIGURE_REL` of the paper
robot's counts as the same (a figure read again from a model a little differently).

A law's parameter class resolves its unset keys for a robot with ``for_robot(robot)`` (a copy
with every key it can resolve set; the scenario-key listing shows them, and ``reset(task)``
uses them).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, NamedTuple

from apf_mj.control.interface import RobotInfo

__all__ = ["ReferenceRobot", "Scale", "PAPER_A_ROBOT", "PAPER_B_ROBOT", "SAME_FIGURE_REL",
           "BY", "scale_of", "scaled", "resolved_params"]


class ReferenceRobot(NamedTuple):
    """The figures of the robot a law's defaults are written for (as its model gives them)."""

    name: str
    footprint_radius_m: float
    max_speed_mps: float
    max_yaw_rate_radps: float


#: Paper A's robot, ``castor_wmr`` (what :class:`RobotInfo` reads from its model).
PAPER_A_ROBOT = ReferenceRobot("castor_wmr", 0.7847854102999978, 1.5, 3.0)
#: Paper B's robot, ``ddmr_xl430``.
PAPER_B_ROBOT = ReferenceRobot("ddmr_xl430", 0.10307764064044152, 0.20298507462686569,
                               2.490614412599579)
#: A robot's figure within this fraction of the reference robot's is the same figure (ratio 1).
SAME_FIGURE_REL: float = 1e-6
#: What a default may be scaled by: the names of :class:`Scale`'s ratios.
BY: tuple[str, ...] = ("length", "speed", "yaw_rate")


class Scale(NamedTuple):
    """How a robot differs from a reference robot: the ratios of its figures to the reference's
    (each exactly 1.0 where they agree)."""

    length: float
    """Footprint radius over the reference's."""
    speed: float
    """Top speed over the reference's."""
    yaw_rate: float
    """Top yaw rate (spinning in place) over the reference's."""


def _ratio(value: float, reference: float) -> float:
    r = float(value) / reference
    return 1.0 if abs(r - 1.0) <= SAME_FIGURE_REL else r


def scale_of(robot: RobotInfo, reference: ReferenceRobot) -> Scale:
    """How ``robot`` differs from ``reference``; :exc:`ValueError` for a robot whose footprint,
    top speed or yaw rate is not a finite number > 0."""
    figures = (("footprint_radius_m", robot.footprint_radius_m),
               ("max_speed_mps", robot.max_speed_mps),
               ("max_yaw_rate_radps", robot.max_yaw_rate_radps))
    for name, value in figures:
        value = float(value)
        if not (value > 0.0 and value < float("inf")):
            raise ValueError(f"robot.{name}: expected a finite value > 0, got {value!r}")
    return Scale(_ratio(robot.footprint_radius_m, reference.footprint_radius_m),
                 _ratio(robot.max_speed_mps, reference.max_speed_mps),
                 _ratio(robot.max_yaw_rate_radps, reference.max_yaw_rate_radps))


def scaled(value: float, by: str, scale: Scale) -> float:
    """``value`` (written for the reference robot) for the robot of ``scale``: times its
    ``by`` ratio (``"length"``, ``"speed"`` or ``"yaw_rate"``)."""
    return value * getattr(scale, by)


def resolved_params(params: Any, robot: RobotInfo, reference: ReferenceRobot,
                    defaults: Mapping[str, tuple[float, str]]) -> Any:
    """``params`` (a frozen dataclass) with each key of ``defaults`` that is unset (None) set to
    its reference value scaled for ``robot``: ``defaults`` maps a key to ``(value on the
    reference robot, by)``, ``by`` one of :data:`BY`."""
    unset = [name for name in defaults if getattr(params, name) is None]
    if not unset:
        return params
    scale = scale_of(robot, reference)
    return dataclasses.replace(params, **{
        name: scaled(defaults[name][0], defaults[name][1], scale) for name in unset})
