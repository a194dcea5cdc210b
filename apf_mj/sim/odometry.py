# cython: annotation_typing=False
"""Dead reckoning by paper B's Eq. 9 (derivation in docs/laws.md), heading from the gyro or the
encoders. Compiled by Cython where the extension is built (types in ``odometry.pxd``).
"""

from __future__ import annotations

import math

from cython.cimports.libc.math import cos, sin

from apf_mj.sim.sensors import encoders
from apf_mj.sim.sensors.encoders import COUNTS_PER_REV

__all__ = ["HEADING_SOURCES", "Odometry"]

HEADING_SOURCES: tuple[str, ...] = ("gyro", "encoders")


class Odometry:
    """Pose estimate ``(x_m, y_m, heading_rad)`` from encoder counts (``counts_per_rev`` per
    wheel revolution: the robot's motor's) and gyro readings."""

    def __init__(
        self,
        wheel_radius_m: float,
        wheel_separation_m: float,
        heading_source: str = "gyro",
        encoder_bits: int = 32,
        counts_per_rev: int = COUNTS_PER_REV,
    ) -> None:
        if heading_source not in HEADING_SOURCES:
            raise ValueError(
                f"heading_source must be one of {HEADING_SOURCES}, got {heading_source!r}"
            )
        self.heading_source = heading_source
        self._use_gyro = heading_source == "gyro"
        self._metres_per_count = 2.0 * math.pi * wheel_radius_m / counts_per_rev
        self._separation_m = wheel_separation_m
        self._bits = encoder_bits
        self.x_m = 0.0
        self.y_m = 0.0
        self.heading_rad = 0.0
        self._last_left = 0
        self._last_right = 0

    def reset(
        self, x_m: float, y_m: float, heading_rad: float,
        left_counts: int, right_counts: int, gyro_rate_radps: float = 0.0,
    ) -> None:
        """Start from a known pose and the encoders' current register values."""
        self.x_m, self.y_m, self.heading_rad = float(x_m), float(y_m), float(heading_rad)
        self._last_left, self._last_right = int(left_counts), int(right_counts)

    def update(
        self, left_counts: int, right_counts: int, gyro_rate_radps: float, dt_s: float,
    ) -> tuple[float, float]:
        """Advance by one tick; returns the wheel travel ``(dd_left_m, dd_right_m)``."""
        bits = self._bits
        dd_l = encoders.count_delta(left_counts, self._last_left, bits) * self._metres_per_count
        dd_r = encoders.count_delta(right_counts, self._last_right, bits) * self._metres_per_count
        self._last_left = left_counts
        self._last_right = right_counts
        if self._use_gyro:
            dtheta = gyro_rate_radps * dt_s
        else:
            dtheta = (dd_r - dd_l) / self._separation_m
        ds = 0.5 * (dd_r + dd_l)
        mid = self.heading_rad + 0.5 * dtheta
        self.x_m += ds * cos(mid)
        self.y_m += ds * sin(mid)
        self.heading_rad += dtheta
        return dd_l, dd_r

    @property
    def pose(self) -> tuple[float, float, float]:
        """The estimate ``(x_m, y_m, heading_rad)``; the heading is not wrapped."""
        return (self.x_m, self.y_m, self.heading_rad)
