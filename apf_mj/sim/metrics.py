# cython: annotation_typing=False, boundscheck=False, wraparound=False
# cython: allow_none_for_extension_args=False
"""Ground-truth measures of a run: pose, clearance, collisions, goal error, drift.

Only this module (and logging) reads MuJoCo's true state; the controller never does.
Compiled by Cython where the extension is built (types in ``metrics.pxd``).
"""

from __future__ import annotations

import math
from array import array

import mujoco
import numpy as np
from cython.cimports.libc.math import atan2

from apf_mj.control import fields
from apf_mj.control.fields import NEAR_FROM, ObstacleArrays
from apf_mj.sim.kinematics import wrap_angle
from apf_mj.sim.robot import RobotHandles

#: In a world of :data:`~apf_mj.control.fields.NEAR_FROM` obstacles or more, the footprint
#: clearance is measured up to this (a larger one reads as this).
NEAR_CLEARANCE_M: float = 1.0

__all__ = ["true_pose", "yaw_from_quat", "ContactMonitor", "ExactClearance",
           "footprint_clearance", "path_length_m", "run_measures"]


def yaw_from_quat(w: float, x: float, y: float, z: float) -> float:
    """Yaw (rotation about world z, counter-clockwise) of a unit quaternion."""
    return atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def true_pose(data: mujoco.MjData, handles: RobotHandles) -> tuple[float, float, float]:
    """The robot base's true ``(x_m, y_m, yaw_rad)``."""
    q = data.qpos
    a = handles.qpos_adr
    return (
        float(q[a]), float(q[a + 1]),
        yaw_from_quat(float(q[a + 3]), float(q[a + 4]), float(q[a + 5]), float(q[a + 6])),
    )


def footprint_clearance(x_m: float, y_m: float, footprint_radius_m: float,
                        m: ObstacleArrays) -> float:
    """Smallest gap between the footprint circle at (x, y) and any obstacle of ``m`` (m):
    negative when they overlap, ``inf`` without obstacles. From
    :data:`~apf_mj.control.fields.NEAR_FROM` obstacles on, gaps above :data:`NEAR_CLEARANCE_M` read
    as that (only nearer obstacles are measured every tick)."""
    best = math.inf
    n = len(m._xs)
    use_near = n >= NEAR_FROM
    if use_near:  # a forest: only the obstacles within NEAR_CLEARANCE_M are measured
        n = fields.near(m, x_m, y_m, NEAR_CLEARANCE_M + footprint_radius_m)
        best = NEAR_CLEARANCE_M + footprint_radius_m
    for k in range(n):
        i = m._near[k] if use_near else k
        gap = fields.surface(m, i, x_m, y_m)[0]
        if gap < best:
            best = gap
    return best - footprint_radius_m


class ContactMonitor:
    """Counts robot-obstacle contacts that MuJoCo reports, as distinct events.

    A collision is the onset of contact between the robot and one obstacle. A contact that lasts
    several steps counts once, and so does one that flickers while the robot is pressed against
    the obstacle: a new collision with the same obstacle needs ``separation_s`` without contact.
    """

    def __init__(self, model: mujoco.MjModel, robot_geoms: tuple[int, ...],
                 obstacle_geoms: tuple[int, ...], separation_s: float = 0.2) -> None:
        robot = np.zeros(model.ngeom, dtype=np.int32)
        robot[list(robot_geoms)] = 1
        index = np.full(model.ngeom, -1, dtype=np.int32)
        for i, g in enumerate(obstacle_geoms):
            index[g] = i
        self._robot = robot
        self._obstacle_index = index
        self._touching = np.zeros(len(obstacle_geoms), dtype=np.int32)
        self._now = np.zeros(len(obstacle_geoms), dtype=np.int32)
        self._last_contact_s = np.full(len(obstacle_geoms), -np.inf)
        self._separation_s = float(separation_s)
        self.collisions = 0
        self.first_collision_time_s = None

    def reset(self) -> None:
        """Forget all contacts."""
        self._touching[:] = 0
        self._last_contact_s[:] = -np.inf
        self.collisions = 0
        self.first_collision_time_s = None

    def check(self, data: mujoco.MjData, time_s: float) -> bool:
        """Look at the current contacts; returns True when a new collision began."""
        robot = self._robot
        index = self._obstacle_index
        touching = self._touching
        now = self._now
        last = self._last_contact_s
        n = len(now)
        new = 0
        for i in range(n):
            now[i] = 0
        ncon = data.ncon
        if ncon and n:
            geom = data.contact.geom
            for k in range(ncon):
                g1 = geom[k, 0]
                g2 = geom[k, 1]
                if index[g1] >= 0 and robot[g2]:
                    now[index[g1]] = 1
                elif index[g2] >= 0 and robot[g1]:
                    now[index[g2]] = 1
        for i in range(n):
            if now[i]:
                if not touching[i] and time_s - last[i] > self._separation_s:
                    new += 1
                last[i] = time_s
            touching[i] = now[i]
        if new:
            self.collisions += new
            if self.first_collision_time_s is None:
                self.first_collision_time_s = time_s
            return True
        return False


class ExactClearance:
    """The smallest signed distance over a run between the robot's collision geoms and the
    obstacles' geoms, as MuJoCo computes it (``mj_geomDistance``).

    A pair is measured only when its lower bounds (the footprint circle's gap, then the robot
    geom's bounding sphere's) could beat the best distance so far.
    """

    def __init__(self, model: mujoco.MjModel, robot_geoms: tuple[int, ...],
                 obstacle_geoms: tuple[int, ...], data: mujoco.MjData) -> None:
        self._model = model
        self._robot = array("q", robot_geoms)
        self._obstacles = list(obstacle_geoms)
        self._rbound = array("d", [float(model.geom_rbound[g]) for g in robot_geoms])
        self._gxpos = data.geom_xpos
        self.best_m = math.inf

    def update(self, data: mujoco.MjData, truth: ObstacleArrays, x_m: float, y_m: float,
               footprint_radius_m: float) -> None:
        """Measure the pairs that could beat the best distance so far, the footprint circle
        being at ``(x_m, y_m)``."""
        best = self.best_m
        distance = mujoco.mj_geomDistance
        fresh = False
        gx = self._gxpos
        robot = self._robot
        rb = self._rbound
        for i in range(len(truth._xs)):
            gap = fields.surface(truth, i, x_m, y_m)[0] - footprint_radius_m
            if gap >= best:
                continue
            og = self._obstacles[i]
            for k in range(len(robot)):
                g = robot[k]
                # the geom's bounding sphere, from where it was a physics step ago (1 cm slack)
                if fields.surface(truth, i, gx[g, 0], gx[g, 1])[0] - rb[k] - 0.01 >= best:
                    continue
                if not fresh:  # the geoms where qpos puts them now (mj_step left them a step
                    mujoco.mj_kinematics(self._model, data)  # behind); the next step redoes it
                    fresh = True
                d = distance(self._model, data, g, og,
                             min(best, gap + 2.0 * footprint_radius_m + 0.01), None)
                if d < best:
                    best = d
        self.best_m = best


def path_length_m(xy: np.ndarray) -> float:
    """Length of a polyline of points, shape (N, 2)."""
    if len(xy) < 2:
        return 0.0
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())


def run_measures(handles: RobotHandles, data: mujoco.MjData, rows: np.ndarray,
                 odometry_pose: tuple[float, float, float], min_clear: float,
                 monitor: ContactMonitor, arrived_at: float | None, failure: dict | None,
                 wall_time_s: float) -> dict:
    """The run's measures in ``summary.json`` (see :func:`apf_mj.sim.driver.run_loop`) from its
    trace rows."""
    tx, ty, tyaw = true_pose(data, handles)
    ox, oy, oheading = odometry_pose
    sim_time = float(data.time)
    return {
        "true_pose": [tx, ty, tyaw],
        "odometry_pose": [ox, oy, wrap_angle(oheading)],
        "odometry_error_m": math.hypot(ox - tx, oy - ty),
        "heading_error_rad": wrap_angle(oheading - tyaw),
        "path_length_m": path_length_m(rows[:, 1:3]),
        "estimated_path_length_m": path_length_m(rows[:, 4:6]),
        "min_clearance_m": None if math.isinf(min_clear) else float(min_clear),
        "collisions": monitor.collisions,
        "first_collision_time_s": monitor.first_collision_time_s,
        "max_wheel_rpm": float(np.max(np.abs(rows[:, 11:13]))) if len(rows) else 0.0,
        "arrived": arrived_at is not None,
        "arrival_time_s": arrived_at,
        "sim_time_s": sim_time,
        "wall_time_s": wall_time_s,
        "real_time_factor": sim_time / wall_time_s if wall_time_s > 0 else math.inf,
        "failure": failure,
        "mujoco_warnings": int(data.warning.number.sum()),
    }
