# cython: annotation_typing=False
"""Differential-drive kinematics (paper A's Eq. 7, docs/laws.md): wheel speeds from a twist with
scaling to the servos' limit, its inverse, angle wrapping. Compiled by Cython where the
extension is built (types in ``kinematics.pxd``).
"""

from __future__ import annotations

import math

from cython.cimports.libc.math import copysign, fabs, remainder

__all__ = ["wheel_speeds", "twist_from_wheel_speeds", "wrap_angle"]

_TAU = 2.0 * math.pi


def _check_geometry(wheel_radius_m: float, half_track_m: float) -> None:
    if not wheel_radius_m > 0.0 or not math.isfinite(wheel_radius_m):
        raise ValueError(f"wheel_radius_m: expected a finite value > 0 m, got {wheel_radius_m!r}")
    if not half_track_m > 0.0 or not math.isfinite(half_track_m):
        raise ValueError(f"half_track_m: expected a finite value > 0 m, got {half_track_m!r}")


def wheel_speeds(
    v_mps: float,
    omega_radps: float,
    wheel_radius_m: float,
    half_track_m: float,
    max_wheel_radps: float = math.inf,
) -> tuple[float, float]:
    """Wheel speeds ``(left_radps, right_radps)`` for a twist (paper A, Eq. 7).

    If either wheel would exceed ``max_wheel_radps`` in magnitude, *both* are scaled by the same
    factor so that the faster one sits exactly at the limit: the ratio of the wheel speeds, hence
    the path curvature ``omega / v``, is kept and only the speed along the path drops.
    """
    if not (wheel_radius_m > 0.0 and half_track_m > 0.0 and max_wheel_radps > 0.0):
        _check_geometry(wheel_radius_m, half_track_m)
        raise ValueError(f"max_wheel_radps: expected a value > 0 rad/s, got {max_wheel_radps!r}")
    right = (v_mps + half_track_m * omega_radps) / wheel_radius_m
    left = (v_mps - half_track_m * omega_radps) / wheel_radius_m
    fastest = max(fabs(left), fabs(right))
    overflow = False
    if not (fastest < math.inf) and fabs(v_mps) < math.inf and fabs(omega_radps) < math.inf:
        # a twist so large that Eq. 7 overflows: the same direction, scaled down first
        scale = max(fabs(v_mps), fabs(omega_radps))
        right = (v_mps / scale + half_track_m * (omega_radps / scale)) / wheel_radius_m
        left = (v_mps / scale - half_track_m * (omega_radps / scale)) / wheel_radius_m
        fastest = max(fabs(left), fabs(right))
        overflow = True
    if fastest > max_wheel_radps or (overflow and fastest > 0.0):
        scale = max_wheel_radps / fastest
        left *= scale
        right *= scale
        # make the faster wheel sit exactly at the limit despite rounding
        if fabs(right) >= fabs(left):
            right = copysign(max_wheel_radps, right)
        else:
            left = copysign(max_wheel_radps, left)
    return left, right


def twist_from_wheel_speeds(
    left_radps: float, right_radps: float, wheel_radius_m: float, half_track_m: float,
) -> tuple[float, float]:
    """Twist ``(v_mps, omega_radps)`` from wheel speeds, the inverse of paper A's Eq. 7."""
    _check_geometry(wheel_radius_m, half_track_m)
    v = 0.5 * wheel_radius_m * (right_radps + left_radps)
    omega = 0.5 * wheel_radius_m * (right_radps - left_radps) / half_track_m
    return v, omega


def wrap_angle(angle_rad: float) -> float:
    """The angle equivalent to ``angle_rad`` in ``(-pi, pi]`` radians (exact, via remainder)."""
    wrapped = remainder(angle_rad, _TAU)
    if wrapped <= -math.pi:
        wrapped += _TAU
    return wrapped
