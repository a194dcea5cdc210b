"""Batched runs: many runs of one world in lock-step, their controllers evaluated as arrays.

:func:`run_batch` runs ``B`` closed loops of the same compiled world together, one control tick
at a time: the sensors, the odometry (Eq. 9), the controller (paper B's field controller with
its stall detection and vortex escape, or paper A's distance-vector controller), the wheel-speed
mapping (Eq. 7), the servo quantisation, the clearance and the trace rows are numpy expressions
over the batch, and each run's physics advances with ``mj_step`` on its own ``MjData`` (moving
obstacles placed in it as :func:`apf_mj.sim.run_loop` places them). Per run, the result is
**bit for bit** what :func:`apf_mj.sim.run_loop` gives for the same scenario and seed (tests
compare every trace array exactly), so a sweep may run either way:

* numpy's elementwise ``+ - * /``, ``sqrt``, ``floor`` and ``rint`` round as Python's floats
  do; ``sin``, ``cos`` and ``arctan2`` call the same libm as :mod:`math` here, which
  :func:`numpy_matches_math` checks on the running machine (some numpy builds use their own SIMD
  versions; the batch is then refused and runs go one by one);
* ``math.hypot`` and ``math.remainder`` have no bit-equal numpy counterpart
  (``numpy.hypot`` differs in the last bit for about 0.6 % of arguments), so those are mapped
  over the batch with the :mod:`math` functions themselves;
* sums over obstacles are accumulated obstacle by obstacle, in the scalar loop's order, and a
  term that the scalar loop skips is not added (``numpy.where``, never ``+ 0.0``).

Why this wins: the per-tick Python of one run costs about as much as its four physics steps
(see the README's performance section); over a batch, each numpy expression costs about a
microsecond whatever the batch size, so the Python part per run shrinks with ``B`` and the
physics remains. ``mujoco.rollout`` is not used for the stepping: it starts every call from
the full physics state without the solver's warm start, so a closed loop rolled out one
control period per call drifts from ``mj_step``'s results (by 1e-10 m in 10 s here) and would
break the bit-for-bit guarantee.

What a batch holds (:func:`batch_key` and :func:`batchable`): runs of one world (robot,
obstacles and how they move, goal) with the same physics and control steps, duration, floor
friction, start, heading source and encoder registers, driven by one controller kind
(``apf_force`` or ``distance_vector``, on a route of waypoints or not), with fewer than 24
obstacles (where the scalar clearance switches to numpy). Controller gains, sensor noise, bias
and seeds may differ run to run. Anything else runs one by one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np
from numpy.random import PCG64, Generator

from apf_mj.controllers import (
    _ESCAPE_ENDED_EVENTS,
    _GOAL_EVENTS,
    _MIN_FORCE,
    _STALL_EVENTS,
    ApfForceController,
    DistanceVectorController,
    RouteController,
)
from apf_mj.fields import CROSS_EPS_M2, MIN_DISTANCE_M, VECTORISE_MIN_OBSTACLES
from apf_mj.metrics import ClearanceMeter, ContactMonitor
from apf_mj.runner import (
    ControllerPolicy,
    RunResult,
    check_start,
    loop_config,
    make_policy,
    summarise,
)
from apf_mj.scenario import Scenario
from apf_mj.scene import World, WorldCache, configure, set_start_pose
from apf_mj.sensors import COUNTS_PER_REV, Gyro
from apf_mj.sim import (
    _WARNING_CHECK_TICKS,
    MODE_CODES,
    TRACE_COLUMNS,
    LoopConfig,
    LoopResult,
    Trace,
    _warning_failure,
    fine_margin_m,
    loop_measures,
    moving_bodies,
)

__all__ = [
    "MAX_BATCH", "MIN_BATCH", "TRACE_BYTES_PER_BATCH", "batch_key", "batch_limit", "batchable",
    "numpy_matches_math", "run_batch", "run_scenarios",
]

_DRIVE = MODE_CODES["drive"]
_ESCAPE = MODE_CODES["escape"]
_ARRIVED = MODE_CODES["arrived"]
_TAU = 2.0 * math.pi
_NOISE_BLOCK = 4096  # readings' noise fetched at once from each run's Gyro
_CLEARANCE_VECTOR_FROM = ClearanceMeter._VECTOR_FROM  # where its sums switch to numpy


@lru_cache(maxsize=1)
def numpy_matches_math() -> bool:
    """True when numpy's ``sin``, ``cos``, ``arctan2``, ``floor`` and ``rint`` give the bits of
    :mod:`math` / ``round`` on this machine (checked once, on 20 000 arguments)."""
    rng = np.random.default_rng(12345)
    x = np.concatenate([rng.uniform(-10.0, 10.0, 10000), rng.normal(0.0, 1e-3, 5000),
                        rng.uniform(-1e4, 1e4, 5000)])
    y = np.roll(x, 7)
    xs, ys = x.tolist(), y.tolist()
    checks = (
        (np.sin(x), [math.sin(v) for v in xs]),
        (np.cos(x), [math.cos(v) for v in xs]),
        (np.arctan2(y, x), [math.atan2(a, b) for a, b in zip(ys, xs, strict=True)]),
        (np.floor(x * 651.0), [float(math.floor(v * 651.0)) for v in xs]),
        (np.rint(x * 3.5), [float(round(v * 3.5)) for v in xs]),
    )
    return all(np.array_equal(a, np.array(b)) for a, b in checks)


def _hypot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``math.hypot`` over arrays, bit for bit."""
    return np.fromiter(map(math.hypot, a.tolist(), b.tolist()), float, len(a))


def _remainder_tau(a: np.ndarray) -> np.ndarray:
    """``math.remainder(a, 2 pi)`` over an array, bit for bit."""
    return np.fromiter(map(math.remainder, a.tolist(), [_TAU] * len(a)), float, len(a))


def _wrap(a: np.ndarray) -> np.ndarray:
    """:func:`apf_mj.metrics.wrap_angle` over an array."""
    w = _remainder_tau(a)
    return np.where(w == -math.pi, math.pi, w)


def _fallback(cx: float, cy: float, gx: np.ndarray, gy: np.ndarray, need: np.ndarray):
    """:func:`apf_mj.fields._fallback_direction` per run (away from the run's goal, else +x),
    the direction used exactly at an obstacle centre; computed only where ``need``."""
    if not need.any():
        return 0.0, 0.0
    ex = cx - gx
    ey = cy - gy
    e = _hypot(ex, ey)
    ok = e > 0.0
    return np.where(ok, ex / e, 1.0), np.where(ok, ey / e, 0.0)


# --------------------------------------------------------------------------------------------
# what may share a batch


def batchable(scenario: Scenario) -> bool:
    """True when ``scenario`` can run in a batch (module notes)."""
    return (
        scenario.controller.kind in ("apf_force", "distance_vector")
        and len(scenario.obstacles) < min(VECTORISE_MIN_OBSTACLES, _CLEARANCE_VECTOR_FROM)
        and numpy_matches_math()
    )


#: A batch holds every run's trace at once (and briefly twice, when it is split by run): this
#: many bytes of trace at most, which caps the runs per batch for long runs.
TRACE_BYTES_PER_BATCH = 256 * 2**20


def batch_limit(scenario: Scenario) -> int:
    """The most runs of ``scenario`` a batch may hold within :data:`TRACE_BYTES_PER_BATCH`
    (a run's trace: per control tick a row of the trace, the qpos and a moving obstacle's
    mocap position each)."""
    ticks = int(scenario.duration_s / scenario.sim.ctrl_dt_s) + 1
    movers = sum(1 for o in scenario.obstacles if o.moving)
    row = len(TRACE_COLUMNS) + 11 + 3 * movers  # the larger robot's qpos has 11 values
    return max(1, TRACE_BYTES_PER_BATCH // (ticks * row * 8))


def batch_key(scenario: Scenario) -> tuple:
    """Runs with equal keys may share a batch: world, steps, duration, floor, start, sensors'
    registers and heading source (what the batch holds the same for every run)."""
    s = scenario
    return (
        s.robot,
        tuple((o.x_m, o.y_m, o.radius_m, o.height_m, o.path, o.speed_mps, o.path_mode,
               o.start_time_s) for o in s.obstacles),
        (s.goal.x_m, s.goal.y_m, s.goal.tolerance_m), s.route,
        s.sim.physics_dt_s, s.sim.ctrl_dt_s, s.sim.stuck_timeout_s, s.duration_s,
        s.floor.friction,
        (s.start.x_m, s.start.y_m, s.start.heading_rad),
        s.sensors.heading_source, s.sensors.encoder_bits,
    )


def _walker_key(index: int, walker) -> tuple:
    return (index, tuple(walker._xs), tuple(walker._ys), walker.speed_mps, walker.mode,
            walker.start_time_s)


def _same_loop(configs: Sequence[LoopConfig]) -> None:
    first = configs[0]
    for c in configs[1:]:
        for name in ("duration_s", "physics_dt_s", "ctrl_dt_s", "friction", "heading_source",
                     "encoder_bits", "encoder_offset_counts", "start", "goal_xy", "settle_s",
                     "stuck_timeout_s"):
            if getattr(c, name) != getattr(first, name):
                raise ValueError(f"a batch holds runs with the same {name}")
        if [_walker_key(i, w) for i, w in c.moving] != [_walker_key(i, w) for i, w in first.moving]:
            raise ValueError("a batch holds runs with the same moving obstacles")


# --------------------------------------------------------------------------------------------
# the controllers as arrays


def _per_run(controllers: Sequence, get) -> np.ndarray:
    """``get(controller)`` of each of a batch's controllers, as a float array."""
    return np.array([float(get(c)) for c in controllers])


@dataclass(kw_only=True)
class _Targets:
    """What both controllers of a batch keep alike: the obstacles (the same for every run), each
    run's goal and stop radius, and each run's mode."""

    stop_radius: np.ndarray
    """The configured stop radius (a goal's); ``active_stop`` is -1 while heading for a
    waypoint."""
    cxs: list[float]
    cys: list[float]
    ros: list[float]
    # state
    gx: np.ndarray
    gy: np.ndarray
    active_stop: np.ndarray
    mode: np.ndarray

    @staticmethod
    def _targets(controllers: Sequence) -> dict:
        """The fields above, read from ``controllers`` (which must hold the same obstacles)."""
        first = controllers[0]
        obstacles = (first._obstacles._cxs, first._obstacles._cys, first._obstacles._ros)
        for c in controllers:
            if (c._obstacles._cxs, c._obstacles._cys, c._obstacles._ros) != obstacles:
                raise ValueError("a batch's controllers share the obstacles")
        return {
            "stop_radius": _per_run(controllers, lambda c: c._stop_radius),
            "cxs": list(obstacles[0]),
            "cys": list(obstacles[1]),
            "ros": list(obstacles[2]),
            "gx": _per_run(controllers, lambda c: c._gx),
            "gy": _per_run(controllers, lambda c: c._gy),
            "active_stop": _per_run(controllers, lambda c: c._active_stop_radius),
            "mode": np.full(len(controllers), _DRIVE, dtype=np.int64),
        }

    def move(self, index: int, x_m: float, y_m: float) -> None:
        """A moving obstacle's new centre (every run sees the same obstacles)."""
        self.cxs[index] = x_m
        self.cys[index] = y_m

    def retarget(self, runs: np.ndarray, gx: np.ndarray, gy: np.ndarray,
                 stop: np.ndarray) -> None:
        """The controllers' ``set_goal`` for ``runs``: new goals (stopping there or passing
        them), back to drive."""
        self.gx = np.where(runs, gx, self.gx)
        self.gy = np.where(runs, gy, self.gy)
        self.active_stop = np.where(runs, np.where(stop, self.stop_radius, -1.0),
                                    self.active_stop)
        self.mode = np.where(runs, _DRIVE, self.mode)


@dataclass(kw_only=True)
class _Controllers(_Targets):
    """Paper B's controllers of a batch (:class:`ApfForceController`), as arrays."""

    k_att: np.ndarray
    k_rep: np.ndarray
    safe: np.ndarray
    inv_safe: np.ndarray
    max_speed: np.ndarray
    speed_gain: np.ndarray
    heading_gain: np.ndarray
    max_yaw: np.ndarray
    stall_progress: np.ndarray
    escape_progress: np.ndarray
    escape_timeout: np.ndarray
    stall_to_progress: np.ndarray
    history_len: np.ndarray
    # state
    history: np.ndarray
    head: np.ndarray
    count: np.ndarray
    escape_t0: np.ndarray
    escape_dg0: np.ndarray

    @classmethod
    def of(cls, controllers: Sequence[ApfForceController]) -> _Controllers:
        def arr(get) -> np.ndarray:
            return _per_run(controllers, get)

        lengths = np.array([c._history_len for c in controllers], dtype=np.int64)
        b = len(controllers)
        return cls(
            **cls._targets(controllers),
            k_att=arr(lambda c: c._k_att),
            k_rep=arr(lambda c: c._obstacles.k_rep),
            safe=arr(lambda c: c._obstacles.safe_distance_m),
            inv_safe=arr(lambda c: 1.0 / c._obstacles.safe_distance_m),
            max_speed=arr(lambda c: c._max_speed),
            speed_gain=arr(lambda c: c._speed_gain),
            heading_gain=arr(lambda c: c._heading_gain),
            max_yaw=arr(lambda c: c._max_yaw),
            stall_progress=arr(lambda c: c._stall_progress),
            escape_progress=arr(lambda c: c._escape_progress),
            escape_timeout=arr(lambda c: c._escape_timeout),
            stall_to_progress=arr(lambda c: c._stall_speed_to_progress),
            history_len=lengths,
            history=np.zeros((b, int(lengths.max()))),
            head=np.zeros(b, dtype=np.int64),
            count=np.zeros(b, dtype=np.int64),
            escape_t0=np.zeros(b),
            escape_dg0=np.zeros(b),
        )

    def retarget(self, runs: np.ndarray, gx: np.ndarray, gy: np.ndarray,
                 stop: np.ndarray) -> None:
        """:meth:`ApfForceController.set_goal` for ``runs``: new goals, stall history and
        escape forgotten, back to drive."""
        super().retarget(runs, gx, gy, stop)
        self.head = np.where(runs, 0, self.head)
        self.count = np.where(runs, 0, self.count)
        self.escape_t0 = np.where(runs, 0.0, self.escape_t0)
        self.escape_dg0 = np.where(runs, 0.0, self.escape_dg0)

    def _fields(self, x: np.ndarray, y: np.ndarray, escape: np.ndarray):
        """Repulsion, plus the vortex where ``escape`` (ApfForceController.step's sums)."""
        b = len(x)
        rx, ry = np.zeros(b), np.zeros(b)
        vx, vy = np.zeros(b), np.zeros(b)
        any_escape = bool(escape.any())
        gx, gy = self.gx, self.gy
        for cx, cy, ro in zip(self.cxs, self.cys, self.ros, strict=True):
            dx = x - cx
            dy = y - cy
            d = _hypot(dx, dy)
            dist = d - ro
            inside = ~(dist > self.safe)
            if not inside.any():
                continue
            dist = np.where(dist < MIN_DISTANCE_M, MIN_DISTANCE_M, dist)
            inv = 1.0 / dist
            mag = self.k_rep * (inv - self.inv_safe) * inv * inv
            pos = d > 0.0
            fux, fuy = _fallback(cx, cy, gx, gy, inside & ~pos)
            rx = np.where(inside, rx + np.where(pos, mag * dx / d, mag * fux), rx)
            ry = np.where(inside, ry + np.where(pos, mag * dy / d, mag * fuy), ry)
            if any_escape:
                ux = np.where(pos, dx / d, fux)
                uy = np.where(pos, dy / d, fuy)
                right = (gx - cx) * dy - (gy - cy) * dx <= -CROSS_EPS_M2
                on = inside & escape
                vx = np.where(on, np.where(right, vx - mag * uy, vx + mag * uy), vx)
                vy = np.where(on, np.where(right, vy + mag * ux, vy - mag * ux), vy)
        return rx, ry, vx, vy

    def step(self, t_s: float, x: np.ndarray, y: np.ndarray, heading: np.ndarray,
             active: np.ndarray):
        """:meth:`ApfForceController.step` over the batch; returns v, omega, mode, fx, fy and
        the events as (runs mask, texts) pairs."""
        b = len(x)
        rows = np.arange(b)
        dgx = self.gx - x
        dgy = self.gy - y
        dg = _hypot(dgx, dgy)
        k_att = self.k_att
        mode = self.mode
        arrived = ((mode == _ARRIVED) | (dg < self.active_stop)) & active
        goal_event = arrived & (mode != _ARRIVED)
        drive = (mode == _DRIVE) & ~arrived & active
        escaping = (mode == _ESCAPE) & ~arrived & active

        # stall detection (drive): the ring buffer of goal distances
        stall = np.zeros(b, dtype=bool)
        if drive.any():
            n = self.history_len
            head = self.head
            self.history[rows[drive], head[drive]] = dg[drive]
            head = np.where(drive, head + 1, head)
            head = np.where(head == n, 0, head)
            self.head = head
            self.count = np.where(drive, self.count + 1, self.count)
            full = drive & (self.count >= n)
            if full.any():
                progress = self.history[rows, head] - dg
                v_att = self.speed_gain * k_att * dg
                v_att = np.where(v_att > self.max_speed, self.max_speed, v_att)
                expected = self.stall_to_progress * v_att
                threshold = np.where(self.stall_progress < expected, self.stall_progress,
                                     expected)
                stall = full & (progress < threshold)
                if stall.any():
                    self.escape_t0 = np.where(stall, t_s, self.escape_t0)
                    self.escape_dg0 = np.where(stall, dg, self.escape_dg0)
        # the end of an escape (escape): progress made, or the timeout
        ended = escaping & (
            (dg <= self.escape_dg0 - self.escape_progress)
            | (t_s - self.escape_t0 >= self.escape_timeout)
        )
        if ended.any():
            self.history[ended, 0] = dg[ended]
            self.head = np.where(ended, 1 % self.history_len, self.head)
            self.count = np.where(ended, 1, self.count)
        mode = np.where(stall, _ESCAPE, mode)
        mode = np.where(ended, _DRIVE, mode)
        mode = np.where(arrived, _ARRIVED, mode)
        self.mode = np.where(active, mode, self.mode)
        in_escape = (mode == _ESCAPE) & active

        rx, ry, vx, vy = self._fields(x, y, in_escape)
        rx = np.where(in_escape, rx + vx, rx)
        ry = np.where(in_escape, ry + vy, ry)
        fx = k_att * dgx + rx
        fy = k_att * dgy + ry
        f = _hypot(fx, fy)
        steer = f > _MIN_FORCE
        e = np.where(steer, _remainder_tau(np.arctan2(fy, fx) - heading), 0.0)
        e = np.where(steer & (e <= -math.pi), e + _TAU, e)
        speed = self.speed_gain * f
        speed = np.where(speed > self.max_speed, self.max_speed, speed)
        c = np.cos(e)
        v = np.where(c > 0.0, speed * c, 0.0)
        omega = self.heading_gain * e
        omega = np.where(omega > self.max_yaw, self.max_yaw,
                         np.where(omega < -self.max_yaw, -self.max_yaw, omega))
        v = np.where(arrived, 0.0, v)
        omega = np.where(arrived, 0.0, omega)
        events = ((stall, _STALL_EVENTS), (ended, _ESCAPE_ENDED_EVENTS), (goal_event, _GOAL_EVENTS))
        return v, omega, mode, fx, fy, events


@dataclass(kw_only=True)
class _DistanceVectors(_Targets):
    """Paper A's controllers of a batch (:class:`DistanceVectorController`), as arrays."""

    v_max: np.ndarray
    omega_max: np.ndarray
    k_r: np.ndarray
    eta: np.ndarray
    inv_rho0: np.ndarray
    rho0: np.ndarray
    d: np.ndarray

    @classmethod
    def of(cls, controllers: Sequence[DistanceVectorController]) -> _DistanceVectors:
        def arr(get) -> np.ndarray:
            return _per_run(controllers, get)

        return cls(
            **cls._targets(controllers),
            v_max=arr(lambda c: c._v_max),
            omega_max=arr(lambda c: c._omega_max),
            k_r=arr(lambda c: c._k_r),
            eta=arr(lambda c: c._obstacles.eta),
            inv_rho0=arr(lambda c: 1.0 / c._obstacles.influence_m),
            rho0=arr(lambda c: c._obstacles.influence_m),
            d=arr(lambda c: c._d),
        )

    def _distance_vector(self, px: np.ndarray, py: np.ndarray):
        """:meth:`FirasObstacleSet.distance_vector`'s sums (Eqs. 10-11) over the batch."""
        sx, sy = np.zeros(len(px)), np.zeros(len(px))
        gx, gy = self.gx, self.gy
        for cx, cy, ro in zip(self.cxs, self.cys, self.ros, strict=True):
            dx = px - cx
            dy = py - cy
            c = _hypot(dx, dy)
            rho = c - ro
            inside = ~(rho > self.rho0)
            if not inside.any():
                continue
            rho = np.where(rho < MIN_DISTANCE_M, MIN_DISTANCE_M, rho)
            b = 1.0 / rho - self.inv_rho0
            u = 0.5 * self.eta * b * b
            pos = c > 0.0
            fux, fuy = _fallback(cx, cy, gx, gy, inside & ~pos)
            sx = np.where(inside, sx + np.where(pos, u * dx / c, u * fux), sx)
            sy = np.where(inside, sy + np.where(pos, u * dy / c, u * fuy), sy)
        return sx, sy

    def step(self, t_s: float, x: np.ndarray, y: np.ndarray, heading: np.ndarray,
             active: np.ndarray):
        """:meth:`DistanceVectorController.step` over the batch (as :meth:`_Controllers.step`)."""
        dgx = self.gx - x
        dgy = self.gy - y
        dg = _hypot(dgx, dgy)
        d = self.d
        px = x + d * np.cos(heading)
        py = y + d * np.sin(heading)
        rx, ry = self._distance_vector(px, py)
        resx = dgx + rx
        resy = dgy + ry
        arrived = ((self.mode == _ARRIVED) | (dg < self.active_stop)) & active
        goal_event = arrived & (self.mode != _ARRIVED)
        self.mode = np.where(arrived, _ARRIVED, self.mode)
        res = _hypot(resx, resy)
        v = np.where(res > self.k_r, self.v_max, self.v_max * res / self.k_r)
        omega = np.where(res > _MIN_FORCE,
                         self.omega_max * np.sin(np.arctan2(resy, resx) - heading), 0.0)
        v = np.where(arrived, 0.0, v)
        omega = np.where(arrived, 0.0, omega)
        mode = np.where(arrived, _ARRIVED, _DRIVE)
        return v, omega, mode, resx, resy, ((goal_event, _GOAL_EVENTS),)


class _Route:
    """:class:`RouteController` over a batch: the waypoints (the same for every run), each run's
    index, and the inner controllers as arrays (:class:`_Controllers` or
    :class:`_DistanceVectors`)."""

    def __init__(self, routes: Sequence[RouteController], inner) -> None:
        first = routes[0]
        for r in routes:
            if (r._points, r._tolerances, r._goal) != (first._points, first._tolerances,
                                                       first._goal):
                raise ValueError("a batch's routes share their waypoints and goal")
        self.inner = inner
        self.n = first._n
        self.wx = np.array([p[0] for p in first._points] + [first._goal[0]])
        self.wy = np.array([p[1] for p in first._points] + [first._goal[1]])
        self.tolerance = np.array(list(first._tolerances) + [math.inf])
        self.texts = first._events
        self.index = np.array([r._index for r in routes], dtype=np.int64)

    def move(self, index: int, x_m: float, y_m: float) -> None:
        """A moving obstacle's new centre, for the inner controllers."""
        self.inner.move(index, x_m, y_m)

    def step(self, t_s: float, x: np.ndarray, y: np.ndarray, heading: np.ndarray,
             active: np.ndarray):
        """:meth:`RouteController.step` over the batch: waypoints reached (several in one tick
        if need be) re-target the inner controllers, then their step."""
        n = self.n
        index = self.index
        passed = np.zeros(len(x), dtype=bool)
        fired = []
        for _ in range(n):
            open_ = active & (index < n)
            if not open_.any():
                break
            k = np.minimum(index, n)
            hit = open_ & (_hypot(self.wx[k] - x, self.wy[k] - y) < self.tolerance[k])
            if not hit.any():
                break
            for j in np.unique(index[hit]).tolist():
                fired.append((hit & (index == j), self.texts[j]))
            index = np.where(hit, index + 1, index)
            passed |= hit
        if passed.any():
            self.index = index
            self.inner.retarget(passed, self.wx[index], self.wy[index], index >= n)
        v, omega, mode, fx, fy, inner_fired = self.inner.step(t_s, x, y, heading, active)
        return v, omega, mode, fx, fy, (*fired, *inner_fired)


def _wheels(v: np.ndarray, omega: np.ndarray, r: float, b: float, limit: float):
    """:class:`ControllerPolicy`'s Eq. 7 with :func:`apf_mj.kinematics.wheel_speeds`'s
    scaling, over the batch."""
    bw = b * omega
    right = (v + bw) / r
    left = (v - bw) / r
    over = (np.abs(right) > limit) | (np.abs(left) > limit)
    if over.any():
        fastest = np.maximum(np.abs(left), np.abs(right))
        scale = limit / np.where(over, fastest, 1.0)
        sl = left * scale
        sr = right * scale
        right_faster = np.abs(sr) >= np.abs(sl)
        sr = np.where(right_faster, np.copysign(limit, sr), sr)
        sl = np.where(right_faster, sl, np.copysign(limit, sl))
        left = np.where(over, sl, left)
        right = np.where(over, sr, right)
    return left, right


def _units(radps: np.ndarray, unit_radps: float, limit_units: int) -> np.ndarray:
    """:meth:`apf_mj.actuators.VelocityServo.units` over the batch (int64)."""
    finite = np.isfinite(radps)
    scaled = np.where(finite, radps, 0.0) / unit_radps
    units = np.floor(np.abs(scaled) + 0.5).astype(np.int64)
    units = np.minimum(units, limit_units)
    units = np.where(scaled < 0.0, -units, units)
    return np.where(finite, units, 0)


# --------------------------------------------------------------------------------------------
# the loop


def run_batch(
    world: World, configs: Sequence[LoopConfig], policies: Sequence[ControllerPolicy]
) -> list[LoopResult]:
    """Run ``len(configs)`` closed loops of ``world`` together (module notes); one
    :class:`~apf_mj.sim.LoopResult` per run, each as :func:`apf_mj.sim.run_loop` returns it.

    ``policies`` are :class:`~apf_mj.runner.ControllerPolicy` objects around controllers of
    one kind, :class:`~apf_mj.controllers.ApfForceController` or
    :class:`~apf_mj.controllers.DistanceVectorController`. A run's ``wall_time_s`` is its share
    of the batch's wall time (in proportion to its ticks).
    """
    if not configs or len(configs) != len(policies):
        raise ValueError("run_batch: one policy per config, at least one run")
    _same_loop(configs)
    def kind_of(policy) -> tuple[bool, type]:
        controller = getattr(policy, "controller", None)
        if isinstance(controller, RouteController):
            return True, type(controller.inner)
        return False, type(controller)

    kind = kind_of(policies[0])
    for p in policies:
        if not isinstance(p, ControllerPolicy) or kind_of(p) != kind or kind[1] not in (
            ApfForceController, DistanceVectorController
        ):
            raise ValueError("run_batch runs ControllerPolicy objects around ApfForceController "
                             "or DistanceVectorController controllers (on a route or not), one "
                             "kind per batch")
    wall_start = time.perf_counter()
    cfg = configs[0]
    model = world.model
    h = world.handles
    configure(world, cfg.friction, cfg.physics_dt_s)
    nb = len(configs)
    datas = [mujoco.MjData(model) for _ in range(nb)]
    for d in datas:
        set_start_pose(world, d, *cfg.start)
    for p in policies:
        p.reset()
    routed, inner_kind = kind
    batch_of = _Controllers.of if inner_kind is ApfForceController else _DistanceVectors.of
    if routed:
        ctl = _Route([p.controller for p in policies],
                     batch_of([p.controller.inner for p in policies]))
    else:
        ctl = batch_of([p.controller for p in policies])
    r_m, b_m, limit = policies[0]._r, policies[0]._b, policies[0]._max
    for p in policies:
        if (p._r, p._b, p._max) != (r_m, b_m, limit):
            raise ValueError("a batch's policies share the robot")

    # sensors
    bits = cfg.encoder_bits
    off_l, off_r = cfg.encoder_offset_counts
    half_reg = 1 << (bits - 1)
    full_reg = 1 << bits
    per_rad = COUNTS_PER_REV / (2.0 * math.pi)
    metres_per_count = 2.0 * math.pi * h.wheel_radius_m / COUNTS_PER_REV
    use_gyro = cfg.heading_source == "gyro"
    separation = h.wheel_separation_m
    std = np.array([float(c.gyro_noise_std_radps) for c in configs])
    bias = np.array([float(c.gyro_bias_radps) for c in configs])
    noiseless = std == 0.0
    gyros = [Gyro(c.gyro_noise_std_radps, c.gyro_bias_radps, Generator(PCG64(c.seed)))
             for c in configs]
    noise = np.zeros((nb, _NOISE_BLOCK))
    noise_index = _NOISE_BLOCK

    def gyro(true_rate: np.ndarray) -> np.ndarray:
        nonlocal noise, noise_index
        if noise_index >= _NOISE_BLOCK and not noiseless.all():
            for i in range(nb):
                if not noiseless[i]:
                    noise[i] = gyros[i].noise_ahead(_NOISE_BLOCK)
            noise_index = 0
        tb = true_rate + bias
        if noiseless.all():
            return tb
        out = np.where(noiseless, tb, tb + noise[:, noise_index])
        noise_index += 1
        return out

    lq, rq, ld, rd = h.left_qpos, h.right_qpos, h.left_dof, h.right_dof
    la, ra = h.left_actuator, h.right_actuator
    qa = h.qpos_adr
    # MjData's arrays are views of fixed memory: taken once, read every tick
    qpos_views = [d.qpos for d in datas]
    qvel_views = [d.qvel for d in datas]
    ctrl_views = [d.ctrl for d in datas]
    warning_views = [d.warning.number for d in datas]
    wheel_dofs = [ld, rd]
    q0 = np.array(qpos_views)
    rate0 = gyro(np.array([float(d.sensordata[h.gyro_adr + 2]) for d in datas]))

    def counts(angle: np.ndarray, off: int) -> np.ndarray:
        return ((np.floor(angle * per_rad).astype(np.int64) + off + half_reg) % full_reg) \
            - half_reg

    last_l = counts(q0[:, lq], off_l)
    last_r = counts(q0[:, rq], off_r)
    ox = np.full(nb, float(cfg.start[0]))
    oy = np.full(nb, float(cfg.start[1]))
    oth = np.full(nb, float(cfg.start[2]))

    nsub = cfg.substeps
    ctrl_dt = nsub * cfg.physics_dt_s
    dt_phys = cfg.physics_dt_s
    n_ticks = int(math.floor(cfg.duration_s / ctrl_dt + 1e-9))
    foot_off = h.footprint_offset_m
    footprint = float(h.footprint_radius_m)
    # the clearance's obstacle centres (moving ones moved every tick) and radii
    clear_xs = world.obstacle_xy[:, 0].tolist()
    clear_ys = world.obstacle_xy[:, 1].tolist()
    clear_rs = np.asarray(world.obstacle_radius_m, float).tolist()
    movers = moving_bodies(world, cfg)
    fine_margin = fine_margin_m(world, movers, ctrl_dt)
    mocap_views = [d.mocap_pos for d in datas]
    mocap_tables: list[np.ndarray] = []
    gx, gy = cfg.goal_xy if cfg.goal_xy is not None else (math.nan, math.nan)
    unit_radps, unit_rpm = h.servo.unit_radps, h.servo.unit_rpm
    limit_units = h.servo.limit_units
    monitors = [ContactMonitor(model, h.robot_geoms, world.obstacle_geoms) for _ in range(nb)]

    active = np.ones(nb, dtype=bool)
    done = np.zeros(nb, dtype=np.int64)
    min_clear = np.full(nb, math.inf)
    arrived_at = np.full(nb, math.nan)
    still_x = np.full(nb, float(cfg.start[0]))
    still_y = np.full(nb, float(cfg.start[1]))
    still_t = np.zeros(nb)
    yaw_prev = np.zeros(nb)
    failures: list[dict | None] = [None] * nb
    events: list[list[tuple[float, str]]] = [[] for _ in range(nb)]
    tables: list[np.ndarray] = []
    qpos_tables: list[np.ndarray] = []
    stuck_after = cfg.stuck_timeout_s

    step = mujoco.mj_step

    def end(i: int, failure: dict | None = None) -> None:
        active[i] = False
        if failure is not None:
            failures[i] = failure

    try:
        with np.errstate(all="ignore"):
            for row in range(n_ticks + 1):
                t = row * ctrl_dt
                for index, _mocap, walker in movers:  # where every run's map puts them now
                    mx, my = walker.position(t)
                    clear_xs[index] = mx
                    clear_ys[index] = my
                    ctl.move(index, mx, my)
                q = np.array(qpos_views)
                x, y, z = q[:, qa], q[:, qa + 1], q[:, qa + 2]
                off_floor = active & ~((np.abs(z) < 1.0) & np.isfinite(x + y))
                for i in np.flatnonzero(off_floor).tolist():
                    end(i, {"code": "left_floor",
                            "text": "the robot left the floor (or diverged)"})
                if not active.any():
                    break
                qw, qx, qy, qz = q[:, qa + 3], q[:, qa + 4], q[:, qa + 5], q[:, qa + 6]
                yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
                cl = counts(q[:, lq], off_l)
                cr = counts(q[:, rq], off_r)
                if row:
                    rate = gyro(_wrap(yaw - yaw_prev) / ctrl_dt)
                    dd_l = (((cl - last_l + half_reg) % full_reg) - half_reg) * metres_per_count
                    dd_r = (((cr - last_r + half_reg) % full_reg) - half_reg) * metres_per_count
                    last_l, last_r = cl, cr
                    dtheta = rate * ctrl_dt if use_gyro else (dd_r - dd_l) / separation
                    ds = 0.5 * (dd_r + dd_l)
                    mid = oth + 0.5 * dtheta
                    ox = np.where(active, ox + ds * np.cos(mid), ox)
                    oy = np.where(active, oy + ds * np.sin(mid), oy)
                    oth = np.where(active, oth + dtheta, oth)
                else:
                    rate = rate0
                yaw_prev = yaw
                v, omega, mode, fx, fy, fired = ctl.step(t, ox, oy, oth, active)
                left, right = _wheels(v, omega, r_m, b_m, limit)
                units_l = _units(left, unit_radps, limit_units)
                units_r = _units(right, unit_radps, limit_units)
                ctrl_l = units_l * unit_radps
                ctrl_r = units_r * unit_radps
                for mask, texts in fired:  # at most one kind of event per run and tick
                    for i in np.flatnonzero(active & mask).tolist():
                        events[i].extend((t, text) for text in texts)
                if foot_off:
                    px = x + foot_off * np.cos(yaw)
                    py = y + foot_off * np.sin(yaw)
                else:
                    px, py = x, y
                clear = np.full(nb, math.inf)
                for cx, cy, ro in zip(clear_xs, clear_ys, clear_rs, strict=True):
                    gap = _hypot(px - cx, py - cy) - ro
                    clear = np.where(gap < clear, gap, clear)
                clear = clear - footprint
                min_clear = np.where(active & (clear < min_clear), clear, min_clear)
                qv = np.array(qvel_views)[:, wheel_dofs]
                wl, wr = qv[:, 0], qv[:, 1]
                tables.append(np.array((
                    np.full(nb, t), x, y, yaw, ox, oy, oth, v, omega,
                    units_l * unit_rpm, units_r * unit_rpm,
                    np.rint(wl / unit_radps) * unit_rpm, np.rint(wr / unit_radps) * unit_rpm,
                    cl, cr, rate, fx, fy, _hypot(gx - x, gy - y), clear, mode,
                ), dtype=float))
                qpos_tables.append(q)
                if movers:
                    mocap_tables.append(np.array(mocap_views))
                done = np.where(active, row + 1, done)
                done_now = active & (mode == _ARRIVED) & np.isnan(arrived_at)
                arrived_at = np.where(done_now, t, arrived_at)
                moved = (x - still_x) ** 2 + (y - still_y) ** 2 > 1e-4
                still_x = np.where(active & moved, x, still_x)
                still_y = np.where(active & moved, y, still_y)
                still_t = np.where(active & moved, t, still_t)
                stuck = active & ~moved & np.isnan(arrived_at) & (t - still_t >= stuck_after)
                for i in np.flatnonzero(stuck).tolist():
                    end(i, {"code": "stuck", "text": f"the robot has not moved 1 cm in "
                            f"{stuck_after:g} s (at {x[i]:.3f}, {y[i]:.3f}), short of its goal"})
                settled = active & ~np.isnan(arrived_at) & (
                    ((np.abs(wl) < 0.01) & (np.abs(wr) < 0.01)) | (t - arrived_at >= cfg.settle_s)
                )
                for i in np.flatnonzero(settled).tolist():
                    end(i)
                if row == n_ticks:
                    break
                ctrl_l_list, ctrl_r_list = ctrl_l.tolist(), ctrl_r.tolist()
                fine = (clear < fine_margin).tolist()
                # the movers' positions: after the tick, or after each physics step near the
                # robot (as run_loop places them)
                coarse = [(m, w.position(t + ctrl_dt)) for _, m, w in movers]
                substeps = ([[(m, w.position(t + (k + 1) * dt_phys)) for _, m, w in movers]
                             for k in range(nsub)] if movers and any(fine) else [])
                check = row % _WARNING_CHECK_TICKS == 0
                for i in np.flatnonzero(active).tolist():
                    d = datas[i]
                    c = ctrl_views[i]
                    c[la] = ctrl_l_list[i]
                    c[ra] = ctrl_r_list[i]
                    if fine[i]:
                        for k in range(nsub):
                            mocap_pos = mocap_views[i]
                            for m, (mx, my) in substeps[k] if movers else ():
                                mocap_pos[m, 0] = mx
                                mocap_pos[m, 1] = my
                            step(model, d)
                            if monitors[i].check(d, t + (k + 1) * dt_phys):
                                events[i].append((float(d.time), "collision"))
                    else:
                        mocap_pos = mocap_views[i]
                        for m, (mx, my) in coarse:
                            mocap_pos[m, 0] = mx
                            mocap_pos[m, 1] = my
                        step(model, d, nsub)
                    if check and warning_views[i].any():
                        end(i, _warning_failure(d))
                if not active.any():
                    break
    except KeyboardInterrupt:
        for i in np.flatnonzero(active).tolist():
            end(i, {"code": "interrupted",
                    "text": "the run was interrupted (Ctrl-C or SIGTERM)"})

    wall = time.perf_counter() - wall_start
    # (ticks, columns, runs) -> (runs, ticks, columns)
    table = (np.stack(tables).transpose(2, 0, 1) if tables
             else np.zeros((nb, 0, len(TRACE_COLUMNS))))
    qpos_all = np.stack(qpos_tables, axis=1) if qpos_tables else np.zeros((nb, 0, model.nq))
    mocap_all = np.stack(mocap_tables, axis=1) if mocap_tables else None
    total_rows = max(1, int(done.sum()))
    results = []
    for i, d in enumerate(datas):
        failure = failures[i]
        if failure is None and d.warning.number.any():
            failure = _warning_failure(d)
        rows = int(done[i])
        if mocap_all is not None:
            mocap = mocap_all[i, :rows].copy()
        else:
            mocap = np.empty((rows, model.nmocap, 3))
        trace = Trace(table[i, :rows].copy(), events[i], qpos_all[i, :rows].copy(), mocap)
        arrival = None if math.isnan(arrived_at[i]) else float(arrived_at[i])
        measures = loop_measures(world, d, trace, (float(ox[i]), float(oy[i]), float(oth[i])),
                                 float(min_clear[i]), monitors[i], arrival, failure,
                                 wall * rows / total_rows)
        results.append(LoopResult(trace, measures))
    return results


# --------------------------------------------------------------------------------------------
# scenarios


#: Fewer runs than this in a batch are slower than one by one (``benchmarks/bench_batch.py``:
#: x0.46 at 4, x1.01 at 16, x1.24 at 32, x1.41 at 64, x1.50 at 128 on two cores).
MIN_BATCH = 32
#: Batches larger than this gain little more and hold more trace memory.
MAX_BATCH = 128


def run_scenarios(
    scenarios: Sequence[Scenario], cache: WorldCache | None = None,
    batch_size: int | None = None, min_batch: int = MIN_BATCH,
) -> list[RunResult]:
    """Run ``scenarios``; returns their results in order, each the same as
    :func:`apf_mj.runner.run_scenario` gives.

    Runs that may share a batch (:func:`batchable`, equal :func:`batch_key`) go in batches of
    at most ``batch_size`` (and :func:`batch_limit`) when there are at least ``min_batch`` of
    them (a smaller batch is slower than one by one); the others run one by one. ``batch_size``
    ``None`` is :data:`MAX_BATCH` where the compiled loop (:mod:`apf_mj.compiled`) is not
    available, and 1 (one by one, which is then faster) where it is."""
    from apf_mj import compiled
    from apf_mj.runner import run_scenario

    if batch_size is None:
        batch_size = 1 if compiled.available() else MAX_BATCH
    cache = cache if cache is not None else WorldCache()
    results: list[RunResult | None] = [None] * len(scenarios)
    groups: dict[tuple, list[int]] = {}
    for i, s in enumerate(scenarios):
        world = cache.get(s.robot, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
        check_start(s, world)
        if batch_size > 1 and batchable(s):
            groups.setdefault(batch_key(s), []).append(i)
        else:
            results[i] = run_scenario(s, cache)
    for members in groups.values():
        size = min(batch_size, batch_limit(scenarios[members[0]]))
        if len(members) < max(2, min_batch) or size < max(2, min_batch):
            for i in members:
                results[i] = run_scenario(scenarios[i], cache)
            continue
        for start in range(0, len(members), size):
            chunk = members[start:start + size]
            first = scenarios[chunk[0]]
            world = cache.get(first.robot, first.obstacles, (first.goal.x_m, first.goal.y_m),
                              first.goal.tolerance_m)
            configs = [loop_config(scenarios[i]) for i in chunk]
            policies = [make_policy(scenarios[i], world) for i in chunk]
            for i, loop in zip(chunk, run_batch(world, configs, policies), strict=True):
                results[i] = summarise(scenarios[i], world, loop)
    return [r for r in results if r is not None]
