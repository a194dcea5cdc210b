"""How smoothly a run was commanded: total variation of the commanded twist per second, and the
share of time a wheel was commanded at its top speed.

A law that reaches the goal by chattering between full left and full right turns would shake a
real robot and its payload; these figures tell it from a smooth one. They are computed once, from
the finished trace (its ``v_cmd_mps``, ``omega_cmd_radps``, ``left_cmd_rpm`` and
``right_cmd_rpm`` columns), never per tick, so they cost the loop nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from apf_mj.sim.actuators import RPM_TO_RADPS

__all__ = ["Smoothness", "smoothness"]


@dataclass(frozen=True)
class Smoothness:
    """A run's smoothness figures (each None for a run without a tick; a variation None also
    where the commands were too large to sum, a faulty controller's)."""

    omega_cmd_variation_radps_per_s: float | None
    """Total variation of the commanded omega, ``sum |omega[k+1] - omega[k]|`` over the ticks,
    divided by the run's duration (from its first tick to its last): rad/s per s."""
    v_cmd_variation_mps_per_s: float | None
    """The same for the commanded v: m/s per s."""
    wheel_limit_share: float | None
    """Share of the ticks (so of the time) at which either wheel's command sent to the servo is
    at the robot's top wheel speed (its quantised register value, saturated included)."""


def _variation(column: np.ndarray, duration_s: float) -> float | None:
    """``sum |diff(column)| / duration_s``; None where the commands are too large to sum (a
    faulty controller's 1e308 overflows)."""
    with np.errstate(over="ignore", invalid="ignore"):
        total = float(np.abs(np.diff(column)).sum())
    return total / duration_s if np.isfinite(total) else None


def smoothness(trace, top_wheel_radps: float, unit_radps: float) -> Smoothness:
    """The :class:`Smoothness` of a finished run's ``trace`` (a
    :class:`~apf_mj.sim.trace.Trace`), for a robot whose wheels turn at most at
    ``top_wheel_radps`` (:attr:`~apf_mj.sim.robot.RobotHandles.top_wheel_radps`) and whose servo
    register counts in steps of ``unit_radps``.

    The run's duration is the time from its first tick to its last (the trace's ``t_s``), so
    a command that alternates between ``+a`` and ``-a`` every tick varies by exactly
    ``2 a / ctrl_dt_s``; a run of one tick has no variation. The share counts the rows. A wheel
    is at the limit when its command is within half a register step of the top wheel speed or
    beyond it, which is what Eq. 7's scaling of a twist (the faster wheel exactly at the top
    speed) and the servo's clamping leave.
    """
    n = len(trace)
    if n == 0:
        return Smoothness(None, None, None)
    t = trace["t_s"]
    duration_s = float(t[-1] - t[0])
    if duration_s > 0.0:
        omega_tv = _variation(trace["omega_cmd_radps"], duration_s)
        v_tv = _variation(trace["v_cmd_mps"], duration_s)
    else:
        omega_tv = v_tv = 0.0
    limit_rpm = (top_wheel_radps - 0.5 * unit_radps) / RPM_TO_RADPS
    fastest = np.maximum(np.abs(trace["left_cmd_rpm"]), np.abs(trace["right_cmd_rpm"]))
    share = float(np.count_nonzero(fastest >= limit_rpm)) / n
    return Smoothness(omega_tv, v_tv, share)
