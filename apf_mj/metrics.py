"""Ground-truth measures of a run: pose, clearance, collisions, goal error, drift.

Only this module (and logging) reads MuJoCo's true state; the controller never does.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from apf_mj.robot import RobotHandles

__all__ = [
    "true_pose",
    "yaw_from_quat",
    "clearance_m",
    "ClearanceMeter",
    "ContactMonitor",
    "wrap_angle",
    "path_length_m",
]


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def yaw_from_quat(w: float, x: float, y: float, z: float) -> float:
    """Yaw (rotation about world z, counter-clockwise) of a unit quaternion."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def true_pose(data: mujoco.MjData, handles: RobotHandles) -> tuple[float, float, float]:
    """The robot base's true ``(x_m, y_m, yaw_rad)``."""
    q = data.qpos
    a = handles.qpos_adr
    return (
        float(q[a]), float(q[a + 1]),
        yaw_from_quat(float(q[a + 3]), float(q[a + 4]), float(q[a + 5]), float(q[a + 6])),
    )


def clearance_m(x_m: float, y_m: float, footprint_radius_m: float, obstacle_xy: np.ndarray,
                obstacle_radius_m: np.ndarray) -> float:
    """Smallest gap between the footprint circle at (x, y) and any obstacle's surface (m).

    Negative when they overlap; ``inf`` when there are no obstacles.
    """
    n = len(obstacle_radius_m)
    if n == 0:
        return math.inf
    if n <= 8:
        best = math.inf
        for i in range(n):
            gap = math.hypot(x_m - obstacle_xy[i, 0], y_m - obstacle_xy[i, 1])
            gap -= obstacle_radius_m[i]
            if gap < best:
                best = gap
        return float(best - footprint_radius_m)
    d = np.hypot(obstacle_xy[:, 0] - x_m, obstacle_xy[:, 1] - y_m) - obstacle_radius_m
    return float(d.min() - footprint_radius_m)


class ClearanceMeter:
    """:func:`clearance_m` for a set of obstacles, with the per-call work hoisted.

    Few obstacles are measured in plain Python over float tuples (numpy's per-call cost would
    dominate); many with one vectorised expression.
    """

    __slots__ = ("_xs", "_ys", "_rs", "_xy", "_r", "_footprint", "_vector")

    _VECTOR_FROM = 24

    def __init__(self, footprint_radius_m: float, obstacle_xy: np.ndarray,
                 obstacle_radius_m: np.ndarray) -> None:
        self._footprint = float(footprint_radius_m)
        self._xy = np.array(obstacle_xy, dtype=float).reshape(-1, 2)
        self._r = np.asarray(obstacle_radius_m, dtype=float)
        self._xs = [float(v) for v in self._xy[:, 0]]
        self._ys = [float(v) for v in self._xy[:, 1]]
        self._rs = [float(v) for v in self._r]
        self._vector = len(self._rs) >= self._VECTOR_FROM

    def move(self, index: int, x_m: float, y_m: float) -> None:
        """Obstacle ``index`` is now centred at ``(x_m, y_m)`` (a moving obstacle)."""
        self._xs[index] = x_m
        self._ys[index] = y_m
        self._xy[index, 0] = x_m
        self._xy[index, 1] = y_m

    def __call__(self, x_m: float, y_m: float) -> float:
        """Clearance of the footprint at ``(x_m, y_m)``; ``inf`` without obstacles."""
        if self._vector:
            d = np.hypot(self._xy[:, 0] - x_m, self._xy[:, 1] - y_m) - self._r
            return float(d.min()) - self._footprint
        best = math.inf
        hypot = math.hypot
        for ox, oy, r in zip(self._xs, self._ys, self._rs, strict=True):
            gap = hypot(x_m - ox, y_m - oy) - r
            if gap < best:
                best = gap
        return best - self._footprint


class ContactMonitor:
    """Counts robot-obstacle contacts that MuJoCo reports, as distinct events.

    A collision is the onset of contact between the robot and one obstacle. A contact that lasts
    several steps counts once, and so does one that flickers while the robot is pressed against
    the obstacle: a new collision with the same obstacle needs ``separation_s`` without contact.
    """

    def __init__(self, model: mujoco.MjModel, robot_geoms: tuple[int, ...],
                 obstacle_geoms: tuple[int, ...], separation_s: float = 0.2) -> None:
        self._robot = np.zeros(model.ngeom, dtype=bool)
        self._robot[list(robot_geoms)] = True
        self._obstacle_index = np.full(model.ngeom, -1, dtype=np.int64)
        for i, g in enumerate(obstacle_geoms):
            self._obstacle_index[g] = i
        self._touching = np.zeros(len(obstacle_geoms), dtype=bool)
        self._last_contact_s = np.full(len(obstacle_geoms), -np.inf)
        self._separation_s = float(separation_s)
        self.collisions = 0
        self.first_collision_time_s: float | None = None

    def reset(self) -> None:
        """Forget all contacts."""
        self._touching[:] = False
        self._last_contact_s[:] = -np.inf
        self.collisions = 0
        self.first_collision_time_s = None

    def check(self, data: mujoco.MjData, time_s: float) -> bool:
        """Look at the current contacts; returns True when a new collision began."""
        touching = np.zeros_like(self._touching)
        if data.ncon:
            geom = data.contact.geom
            g1, g2 = geom[:, 0], geom[:, 1]
            o1, o2 = self._obstacle_index[g1], self._obstacle_index[g2]
            hit1 = (o1 >= 0) & self._robot[g2]
            hit2 = (o2 >= 0) & self._robot[g1]
            if hit1.any() or hit2.any():
                touching[o1[hit1]] = True
                touching[o2[hit2]] = True
        new = touching & ~self._touching
        new &= (time_s - self._last_contact_s) > self._separation_s
        self._last_contact_s[touching] = time_s
        self._touching = touching
        if new.any():
            self.collisions += int(new.sum())
            if self.first_collision_time_s is None:
                self.first_collision_time_s = time_s
            return True
        return False


def path_length_m(xy: np.ndarray) -> float:
    """Length of a polyline of points, shape (N, 2)."""
    if len(xy) < 2:
        return 0.0
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())
