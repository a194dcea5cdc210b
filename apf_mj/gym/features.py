"""What a learned policy sees: :class:`Features`, one text for the environment and the
controller that runs a trained policy.

Made only of what the robot senses, never of ground truth:

- ``lidar``: the newest scan's ranges, min-pooled into ``beams`` sectors of equal width over the
  field of view (a beam that hits nothing reads the range's maximum), held between scans (the
  lidar turns at about 5 Hz, the loop at 50);
- ``target``: the current target's distance and bearing from the odometry estimate (Eq. 9);
- ``wheels``: the wheels' speeds from the encoder counts' change over the tick (register wrap
  included), in rad/s;
- ``last_action``: the action of the tick before, in [-1, 1].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from apf_mj.control.interface import Observation, Task
from apf_mj.gym.actions import clipped

__all__ = ["Features", "FEATURE_KEYS"]

#: The observation's keys, in order.
FEATURE_KEYS: tuple[str, ...] = ("lidar", "target", "wheels", "last_action")

#: How far beyond the lidar's shortest range a sector's last reading may be for a reading of
#: nothing to count as too close to measure (the sector keeps its last reading), m.
_NEAR_HOLD_M = 0.05

#: Wheel speeds the space allows, in units of the robot's top wheel speed (a wheel pushed or
#: slipping may turn a little faster than the servos drive it).
_WHEEL_MARGIN = 2.0


class Features:
    """The observation of a policy, tick by tick: :meth:`reset` at the start of a run,
    :meth:`encode` each tick, :meth:`act` with the action taken."""

    def __init__(self, beams: int = 36, range_max_m: float = 3.5) -> None:
        if not isinstance(beams, int) or isinstance(beams, bool) or beams < 1:
            raise ValueError(f"beams: expected an integer >= 1, got {beams!r}")
        self.beams = beams
        self.range_max_m = float(range_max_m)
        self._lidar = np.full(beams, self.range_max_m, dtype=np.float32)
        self._last = np.zeros(2, dtype=np.float32)
        self._counts: tuple[int, int] | None = None
        self._rad_per_count = 0.0
        self._bits = 32
        self._dt = 0.02
        self._top = 1.0
        self._edges = np.zeros(0, dtype=int)
        self._edges_for = -1

    def space(self, robot: Any = None) -> Any:
        """The ``gymnasium.spaces.Dict`` the observations fill (``robot``, a ``RobotInfo``,
        bounds the wheel speeds; the task's at :meth:`reset` otherwise)."""
        from gymnasium import spaces

        top = float(robot.top_wheel_radps) if robot is not None else self._top
        wheel = _WHEEL_MARGIN * top
        return spaces.Dict({
            "lidar": spaces.Box(0.0, self.range_max_m, (self.beams,), np.float32),
            "target": spaces.Box(np.array([0.0, -math.pi], np.float32),
                                 np.array([np.inf, math.pi], np.float32), dtype=np.float32),
            "wheels": spaces.Box(-wheel, wheel, (2,), np.float32),
            "last_action": spaces.Box(-1.0, 1.0, (2,), np.float32),
        })

    def reset(self, task: Task, encoder_bits: int | None = None) -> None:
        """A new run: no scan yet (every sector at the range's maximum), no last action; the
        encoder registers' width is the task's unless ``encoder_bits`` is given."""
        if encoder_bits is None:
            encoder_bits = getattr(task, "encoder_bits", 32)
        robot = task.robot
        self._lidar[:] = self.range_max_m
        self._last = np.zeros(2, dtype=np.float32)
        self._counts = None
        self._rad_per_count = 2.0 * math.pi / robot.encoder_counts_per_rev
        self._bits = int(encoder_bits)
        self._dt = float(task.ctrl_dt_s)
        self._top = float(robot.top_wheel_radps)

    def act(self, action: Any) -> None:
        """Remember the action taken this tick (the next observation's ``last_action``)."""
        self._last = np.array(clipped(action), np.float32)

    def encode(self, obs: Observation) -> dict[str, np.ndarray]:
        """The observation of this tick (new arrays: safe to keep)."""
        if obs.scan is not None:
            self._pool(obs.scan)
        pose, target = obs.pose_est, obs.target
        dx, dy = target.x_m - pose.x_m, target.y_m - pose.y_m
        bearing = math.remainder(math.atan2(dy, dx) - pose.heading_rad, 2.0 * math.pi)
        left, right = obs.encoder_counts
        limit = _WHEEL_MARGIN * self._top
        wl = wr = 0.0
        if self._counts is not None:
            half = 1 << (self._bits - 1)
            scale = self._rad_per_count / self._dt
            wl = ((left - self._counts[0] + half) % (2 * half) - half) * scale
            wr = ((right - self._counts[1] + half) % (2 * half) - half) * scale
            wl = -limit if wl < -limit else limit if wl > limit else wl
            wr = -limit if wr < -limit else limit if wr > limit else wr
        self._counts = (left, right)
        return {
            "lidar": self._lidar.copy(),
            "target": np.array([math.hypot(dx, dy), bearing], dtype=np.float32),
            "wheels": np.array([wl, wr], dtype=np.float32),
            "last_action": self._last,
        }

    def _pool(self, scan: Any) -> None:
        ranges = np.asarray(scan.ranges_m, dtype=np.float64)
        # no hit (inf) reads the range's maximum, and so does anything beyond it
        ranges = np.minimum(np.nan_to_num(ranges, nan=self.range_max_m,
                                          posinf=self.range_max_m), self.range_max_m)
        n = len(ranges)
        if n == 0:
            return
        if self._edges_for != n:  # the sectors' first beams, once per scan size
            self._edges = np.linspace(0, n, self.beams + 1).astype(int)
            self._edges_for = n
        edges = self._edges.copy()
        # a sector that was within a hand's breadth of the lidar's shortest range and now reads
        # nothing is too close to measure, not clear (the lidar reads both as no hit): held
        near = self._lidar < float(getattr(scan, "range_min_m", 0.0)) + _NEAR_HOLD_M
        before = self._lidar.copy()
        if self.beams <= n:  # every sector holds a beam: one reduction
            self._lidar[:] = np.minimum.reduceat(ranges, edges[:-1])
            self._hold(near, before)
            return
        edges[1:] = np.maximum(edges[1:], edges[:-1] + 1).clip(max=n)
        for i in range(self.beams):
            lo, hi = edges[i], max(edges[i + 1], edges[i] + 1)
            self._lidar[i] = ranges[lo:min(hi, n)].min() if lo < n else self.range_max_m
        self._hold(near, before)

    def _hold(self, near: np.ndarray, before: np.ndarray) -> None:
        lost = near & (self._lidar >= self.range_max_m)
        self._lidar[lost] = before[lost]
