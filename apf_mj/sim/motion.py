# cython: annotation_typing=False
"""Moving obstacles: a point that walks a polyline at constant speed.

A moving obstacle starts at its ``(x_m, y_m)``, stands still until ``start_time_s``, then walks
through the points of its ``path`` in order at ``speed_mps``. At the end of the path it stops
(``"stop"``), jumps back and walks it again from the start (``"loop"``, the path is closed by a
segment back to the start point) or walks it backwards and forwards (``"reverse"``). Positions
are a pure function of time, so a run is reproducible and a renderer can recompute them.
Compiled by Cython where the extension is built (types in ``motion.pxd``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["PATH_MODES", "PathWalker"]

PATH_MODES: tuple[str, ...] = ("stop", "loop", "reverse")


class PathWalker:
    """Position along a polyline at time ``t`` for a constant walking speed."""

    def __init__(
        self,
        start_xy: tuple[float, float],
        path: Sequence[Sequence[float]],
        speed_mps: float,
        mode: str = "stop",
        start_time_s: float = 0.0,
    ) -> None:
        if mode not in PATH_MODES:
            raise ValueError(f"mode must be one of {PATH_MODES}, got {mode!r}")
        if speed_mps <= 0 or not math.isfinite(speed_mps):
            raise ValueError(f"speed_mps must be a finite number > 0, got {speed_mps!r}")
        points = [(float(start_xy[0]), float(start_xy[1]))]
        points += [(float(p[0]), float(p[1])) for p in path]
        if mode == "loop":
            points.append(points[0])
        self._xs = [p[0] for p in points]
        self._ys = [p[1] for p in points]
        cum = [0.0]
        for i in range(1, len(points)):
            cum.append(cum[-1] + math.hypot(self._xs[i] - self._xs[i - 1],
                                            self._ys[i] - self._ys[i - 1]))
        self._cum = cum
        self._length = cum[-1]
        self.speed_mps = float(speed_mps)
        self.mode = mode
        self.start_time_s = float(start_time_s)

    @property
    def length_m(self) -> float:
        """Length of one walk along the path (for ``"loop"``, including the way back)."""
        return self._length

    def distance_at(self, t_s: float) -> float:
        """Arc length from the start point at time ``t_s``, folded by the path mode."""
        s = max(0.0, t_s - self.start_time_s) * self.speed_mps
        length = self._length
        if length <= 0.0:
            return 0.0
        if self.mode == "stop":
            return min(s, length)
        if self.mode == "loop":
            return math.fmod(s, length)
        period = 2.0 * length
        s = math.fmod(s, period)
        return s if s <= length else period - s

    def position(self, t_s: float) -> tuple[float, float]:
        """The obstacle's centre ``(x_m, y_m)`` at time ``t_s``."""
        x, y, _, _ = self.state(t_s)
        return x, y

    def state(self, t_s: float) -> tuple[float, float, float, float]:
        """Centre and velocity ``(x_m, y_m, vx_mps, vy_mps)`` at time ``t_s`` (the velocity
        of the segment walked then; zero before the start and once stopped)."""
        s = self.distance_at(t_s)
        cum = self._cum
        xs = self._xs
        ys = self._ys
        n = len(cum)
        i = 0
        while i < n - 2 and cum[i + 1] <= s:  # the segment holding s (the last one at the end)
            i += 1
        if n < 2:
            return xs[0], ys[0], 0.0, 0.0
        seg = cum[i + 1] - cum[i]
        f = (s - cum[i]) / seg if seg > 0.0 else 0.0
        if f > 1.0:
            f = 1.0
        dx = xs[i + 1] - xs[i]
        dy = ys[i + 1] - ys[i]
        x = xs[i] + f * dx
        y = ys[i] + f * dy
        walked = (t_s - self.start_time_s) * self.speed_mps
        if seg <= 0.0 or walked <= 0.0 or (self.mode == "stop" and walked >= self._length):
            return x, y, 0.0, 0.0
        sign = 1.0
        if self.mode == "reverse" and math.fmod(walked, 2.0 * self._length) > self._length:
            sign = -1.0
        k = sign * self.speed_mps / seg
        return x, y, k * dx, k * dy

    @property
    def max_speed_mps(self) -> float:
        """The walking speed (the obstacle never moves faster)."""
        return self.speed_mps
