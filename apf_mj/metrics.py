"""Ground-truth measures of a run: pose, clearance, collisions, goal error, drift.

Only this module (and logging) reads MuJoCo's true state; the controller never does.
Compiled by Cython where the extension is built.
"""

from __future__ import annotations

import math

import cython
import mujoco
import numpy as np
from cython.cimports.libc.math import hypot

from apf_mj.robot import RobotHandles

if cython.compiled:
    from cython.cimports.apf_mj.fields import ObstacleArrays
else:
    from apf_mj.fields import ObstacleArrays

__all__ = [
    "true_pose",
    "yaw_from_quat",
    "clearance_m",
    "ContactMonitor",
    "footprint_clearance",
    "path_length_m",
]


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


@cython.ccall
@cython.boundscheck(False)
@cython.wraparound(False)
def footprint_clearance(x_m: cython.double, y_m: cython.double, footprint_radius_m: cython.double,
                        m: ObstacleArrays) -> cython.double:
    """Smallest gap between the footprint circle at (x, y) and any circle of ``m`` (m):
    negative when they overlap, ``inf`` without obstacles."""
    xs: cython.double[:] = m._xs
    ys: cython.double[:] = m._ys
    rs: cython.double[:] = m._rs
    best: cython.double = math.inf
    gap: cython.double
    i: cython.Py_ssize_t
    for i in range(len(xs)):
        gap = hypot(x_m - xs[i], y_m - ys[i]) - rs[i]
        if gap < best:
            best = gap
    return best - footprint_radius_m


def clearance_m(x_m: float, y_m: float, footprint_radius_m: float, obstacle_xy: np.ndarray,
                obstacle_radius_m: np.ndarray) -> float:
    """:func:`footprint_clearance` for centres ``(N, 2)`` and radii ``(N,)``."""
    xy = np.asarray(obstacle_xy, dtype=float).reshape(-1, 2)
    return footprint_clearance(x_m, y_m, footprint_radius_m,
                               ObstacleArrays(xy.tolist(), np.asarray(obstacle_radius_m).tolist()))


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
