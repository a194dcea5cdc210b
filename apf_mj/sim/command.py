# cython: annotation_typing=False
"""The command adapter: a controller's :class:`~apf_mj.Command` checked and made servo registers.

Per tick :meth:`CommandAdapter.apply` checks the command (a ``Command`` with one whole wheel
command of finite numbers, a string mode, a field of two numbers, a tuple of event texts),
turns (v, omega) into wheel speeds by Eq. 7 with both wheels scaled to the servos' real top
speed, and quantises them to the servo's Goal Velocity units. What it read stays on the adapter
for the trace. Compiled by Cython where the extension is built (types in ``command.pxd``).
"""

from __future__ import annotations

import math
from typing import Any

import cython

from apf_mj.control import fields
from apf_mj.control.interface import Command
from apf_mj.sim import actuators, kinematics
from apf_mj.sim.trace import MODE_CODES

__all__ = ["CommandAdapter", "CommandFault", "command_fault"]


class CommandFault(Exception):
    """A controller's bad answer: ends the run with ``controller_error``."""


def command_fault(cmd: Any) -> str:
    """What is wrong with ``cmd``, which is not a Command of one whole wheel command."""
    if not isinstance(cmd, Command):
        return f"returned {type(cmd).__name__} {cmd!r:.60}, expected an apf_mj.Command"
    if all(f is not None for f in (cmd.v_mps, cmd.omega_radps, cmd.left_radps,
                                   cmd.right_radps)):
        return ("returned a Command with both wheel commands: give v_mps and omega_radps, or "
                "left_radps and right_radps, not both")
    return ("returned a Command without a whole wheel command: give v_mps and omega_radps, or "
            "left_radps and right_radps")


def number(value: Any, name: str) -> float:
    """A command's number: a finite float as it is, anything else converted or refused."""
    if type(value) is float:
        f = value
        if fields.is_finite(f):
            return f
    return _as_float(value, name)


def _as_float(value: Any, name: str) -> float:
    try:
        if isinstance(value, (str, bytes)):
            raise TypeError
        f = float(value)
    except (TypeError, ValueError):
        raise CommandFault(f"returned {name} = {value!r:.40}, expected a number") from None
    if not math.isfinite(f):
        raise CommandFault(f"returned {name} = {f!r}, expected a finite number")
    return f


class CommandAdapter:
    """Turns each tick's Command into the two servos' register values (see the module)."""

    def __init__(self, wheel_radius_m: float, half_track_m: float, top_wheel_radps: float,
                 unit_radps: float, limit_units: int) -> None:
        self.wheel_radius_m = wheel_radius_m
        self.half_track_m = half_track_m
        self.top_wheel_radps = top_wheel_radps
        self.unit_radps = unit_radps
        self.limit_units = limit_units
        self.modes = dict(MODE_CODES)
        self.reset()

    def reset(self) -> None:
        """Forget the last command (the mode codes a run has seen start anew)."""
        self.modes = dict(MODE_CODES)
        self.v_mps = self.omega_radps = 0.0
        self.units_left = self.units_right = 0
        self.force_x = self.force_y = math.nan
        self.mode_code = 0
        self.events = ()
        self.done = False

    def apply(self, cmd: Any) -> None:
        """Check ``cmd`` and keep what it says; raises :class:`CommandFault` for a bad one."""
        if not isinstance(cmd, Command):
            raise CommandFault(command_fault(cmd))
        c = cython.cast(Command, cmd)
        if c.v_mps is not None and c.omega_radps is not None and c.left_radps is None \
                and c.right_radps is None:
            v = number(c.v_mps, "v_mps")
            omega = number(c.omega_radps, "omega_radps")
            left, right = kinematics.wheel_speeds(v, omega, self.wheel_radius_m,
                                                  self.half_track_m, self.top_wheel_radps)
        elif c.left_radps is not None and c.right_radps is not None and c.v_mps is None \
                and c.omega_radps is None:
            left = number(c.left_radps, "left_radps")
            right = number(c.right_radps, "right_radps")
            v, omega = kinematics.twist_from_wheel_speeds(left, right, self.wheel_radius_m,
                                                          self.half_track_m)
        else:
            raise CommandFault(command_fault(cmd))
        self.v_mps = v
        self.omega_radps = omega
        self.units_left = actuators.quantize_units(left, self.unit_radps, self.limit_units)
        self.units_right = actuators.quantize_units(right, self.unit_radps, self.limit_units)
        force = c.force_xy
        if force is None:
            self.force_x = math.nan
            self.force_y = math.nan
        elif isinstance(force, (tuple, list)) and len(force) == 2:
            self.force_x = number(force[0], "force_xy[0]")
            self.force_y = number(force[1], "force_xy[1]")
        else:
            raise CommandFault(f"returned force_xy = {force!r:.40}, expected None or (fx, fy)")
        self.mode_code = self._mode_code(c.mode)
        self.events = self._events(c.events)
        self.done = bool(c.done)

    def _mode_code(self, mode: Any) -> int:
        if not isinstance(mode, str):
            raise CommandFault(f"returned mode = {mode!r:.40}, expected a string")
        code = self.modes.get(mode, -1)
        if code < 0:
            code = self.modes[mode] = len(self.modes)
        return code

    def _events(self, events: Any) -> tuple:
        if not events:
            return ()
        if not isinstance(events, (tuple, list)) or not all(
                isinstance(text, str) for text in events):
            raise CommandFault(f"returned events = {events!r:.40}, expected a tuple of strings")
        return tuple(events)

    def mode_names(self) -> tuple[str, ...]:
        """The names of the mode codes, in code order."""
        return tuple(sorted(self.modes, key=self.modes.__getitem__))
