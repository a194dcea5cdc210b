"""The spin test: a robot turned in place at a known wheel speed, and the effective track it
turns with.

A differential drive spinning in place with wheel surface speeds ``-v`` (left) and ``+v``
(right) turns at ``omega = 2 v / B`` (Eq. 7 with zero forward speed), ``B`` the track. A
skid-steer's tyres are dragged sideways as it turns, and it turns slower: as if its track were
wider. Its **effective track** is the ``B`` that makes Eq. 7 hold,

    B_eff = 2 v_wheel / omega_measured = (d_right - d_left) / delta_theta,

from the wheel travel ``d`` its encoders count and the heading change ``delta_theta`` over the
same window (docs/robots.md derives it, and gives the Coulomb prediction
``2 (a^2 + b^2) / b`` for four equally loaded tyres at ``x = +-a``, ``y = +-b``).
:func:`measure_effective_track` runs the test through the loop (``apf-mj drive``'s open loop),
so the wheel speeds are those the motors reach under the tyres' scrub, as measured.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from apf_mj.sim.actuators import RPM_TO_RADPS
from apf_mj.sim.robots import RobotModel
from apf_mj.sim.sensors.encoders import count_delta
from apf_mj.tools.drive import drive

__all__ = ["SpinResult", "measure_effective_track"]


@dataclass(frozen=True)
class SpinResult:
    """What a spin in place measured (SI units)."""

    effective_track_m: float
    """``(d_right - d_left) / delta_theta`` over the measured window."""
    track_m: float
    """The wheels' spacing read from the model (``RobotHandles.wheel_separation_m``)."""
    commanded_wheel_radps: float
    """The spin's wheel speed command (left ``-``, right ``+``)."""
    wheel_speed_mps: float
    """The wheels' mean surface speed as the encoders count it, ``(d_right - d_left) / 2 t``."""
    yaw_rate_radps: float
    """The true mean yaw rate over the window."""
    drift_m: float
    """How far the base origin wandered from the start over the whole test."""
    window_s: float
    """The length of the measured window (after the spin-up)."""

    @property
    def ratio(self) -> float:
        """Effective track over the wheels' spacing (1 for pure rolling; about 1.5 for a
        Jackal-like skid-steer)."""
        return self.effective_track_m / self.track_m


def measure_effective_track(
    robot: str | os.PathLike[str] | RobotModel,
    wheel_radps: float = 10.0,
    duration_s: float = 6.0,
    spin_up_s: float = 2.0,
    friction: float = 1.0,
    physics_dt_s: float = 0.005,
    ctrl_dt_s: float = 0.02,
) -> SpinResult:
    """Spin ``robot`` (a name, a file or a model) in place, its left wheel commanded
    ``-wheel_radps`` and its right ``+wheel_radps``, for ``duration_s`` on a floor of
    ``friction``; measure over the time after ``spin_up_s``. The encoders' counts give the
    wheel travel, the true heading the turn (no gyro noise enters)."""
    if not (math.isfinite(wheel_radps) and wheel_radps > 0):
        raise ValueError(f"wheel_radps: expected a finite speed > 0 rad/s, got {wheel_radps!r}")
    if not 0.0 <= spin_up_s < duration_s:
        raise ValueError(f"spin_up_s: expected 0 <= spin_up_s < duration_s ({duration_s!r}), "
                         f"got {spin_up_s!r}")
    rpm = wheel_radps / RPM_TO_RADPS
    result = drive(robot, -rpm, rpm, duration_s, friction=friction, physics_dt_s=physics_dt_s,
                   ctrl_dt_s=ctrl_dt_s, gyro_noise_std_radps=0.0)
    h = result.world.handles
    tr = result.loop.trace
    t = np.asarray(tr["t_s"])
    first = int(np.searchsorted(t, spin_up_s))
    last = len(t) - 1
    if last - first < 2:
        raise ValueError(f"spin_up_s {spin_up_s!r}: leaves fewer than 3 ticks to measure")
    metres = 2.0 * math.pi * h.wheel_radius_m / h.motor.counts_per_rev
    bits = 32

    def travel(column: str) -> float:
        counts = tr[column]
        return count_delta(int(counts[last]), int(counts[first]), bits) * metres

    d_left, d_right = travel("left_counts"), travel("right_counts")
    turn = float(np.unwrap(np.asarray(tr["heading_rad"]))[last]
                 - np.unwrap(np.asarray(tr["heading_rad"]))[first])
    window = float(t[last] - t[first])
    if abs(turn) < 1e-9:
        raise ValueError(f"robot {result.world.robot!r} did not turn in the spin test "
                         f"({wheel_radps!r} rad/s)")
    drift = float(np.max(np.hypot(np.asarray(tr["x_m"]) - tr["x_m"][0],
                                  np.asarray(tr["y_m"]) - tr["y_m"][0])))
    return SpinResult(
        effective_track_m=(d_right - d_left) / turn,
        track_m=h.wheel_separation_m,
        commanded_wheel_radps=float(wheel_radps),
        wheel_speed_mps=(d_right - d_left) / (2.0 * window),
        yaw_rate_radps=turn / window,
        drift_m=drift,
        window_s=window,
    )
