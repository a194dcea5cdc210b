"""The closed loop: sensors -> odometry (Eq. 9) -> controller -> Eq. 7 -> servos -> MuJoCo.

:func:`run_loop` is the only loop: every run (``apf-mj run``, sweeps, the viewer, drive tests)
goes through it, with any controller (:class:`apf_mj.Controller` or a callable). Per tick it
forms the sensor readings, advances the odometry, builds the :class:`~apf_mj.Observation`, asks
the controller, turns the :class:`~apf_mj.Command` into servo registers, records a trace row and
steps the physics (one step at a time near an obstacle, so that no contact is missed). Ground
truth is read only for the trace and the measures. See docs/architecture.md. Compiled by Cython
where the extension is built; the same text runs interpreted otherwise.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cython
import mujoco
import numpy as np
from cython.cimports.libc.math import atan2, cos, hypot, sin
from numpy.random import PCG64, Generator

from apf_mj.interface import MapObstacle, Pose, RobotInfo, Target, Task
from apf_mj.metrics import run_measures
from apf_mj.motion import PathWalker
from apf_mj.scene import World, configure, map_obstacles, set_start_pose
from apf_mj.sensors.lidar import Lidar, LidarSpec
from apf_mj.trace import MODE_CODES, TRACE_COLUMNS, Trace

if cython.compiled:  # C calls into the other compiled modules (their .pxd declarations)
    from cython.cimports.apf_mj.actuators import present_rpm, quantize_units
    from cython.cimports.apf_mj.fields import ObstacleArrays
    from cython.cimports.apf_mj.interface import Command, Observation
    from cython.cimports.apf_mj.kinematics import (
        twist_from_wheel_speeds,
        wheel_speeds,
        wrap_angle,
    )
    from cython.cimports.apf_mj.metrics import (
        ContactMonitor,
        ExactClearance,
        footprint_clearance,
    )
    from cython.cimports.apf_mj.odometry import Odometry
    from cython.cimports.apf_mj.sensors.encoders import encoder_counts
    from cython.cimports.apf_mj.sensors.gyro import Gyro
else:
    from apf_mj.actuators import present_rpm, quantize_units
    from apf_mj.fields import ObstacleArrays
    from apf_mj.interface import Command, Observation
    from apf_mj.kinematics import twist_from_wheel_speeds, wheel_speeds, wrap_angle
    from apf_mj.metrics import ContactMonitor, ExactClearance, footprint_clearance
    from apf_mj.odometry import Odometry
    from apf_mj.sensors.encoders import encoder_counts
    from apf_mj.sensors.gyro import Gyro

__all__ = ["COMPILED", "LoopConfig", "LoopResult", "run_loop", "robot_info", "fine_margin_m"]

#: True where this module runs compiled (the extension is built), False where interpreted.
COMPILED: bool = cython.compiled

#: MuJoCo's warning counters are checked every this many ticks (and at the end of the run).
_WARNING_CHECK_TICKS = 10
#: Away from obstacles (beyond the fine-stepping margin) the exact clearance is measured every
#: this many ticks; near one, every physics step.
_EXACT_EVERY_TICKS = 5
#: Trace rows allocated at first; the arrays double when full.
_FIRST_ROWS = 4096
_NCOL = len(TRACE_COLUMNS)


@dataclass(frozen=True)
class LoopConfig:
    """Everything a run needs besides the world and the controller."""

    duration_s: float
    physics_dt_s: float = 0.005
    ctrl_dt_s: float = 0.02
    friction: float = 1.0
    seed: int = 0
    heading_source: str = "gyro"
    gyro_noise_std_radps: float = 0.002
    gyro_bias_radps: float = 0.0
    encoder_bits: int = 32
    encoder_offset_counts: tuple[int, int] = (0, 0)
    """Register values of the (left, right) encoders at the start (tests use it near a wrap)."""
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    goal_xy: tuple[float, float] | None = None
    goal_tolerance_m: float = 0.1
    waypoints: tuple[tuple[float, float, float], ...] = ()
    """``(x_m, y_m, tolerance_m)`` of each waypoint before the goal, in order."""
    settle_s: float = 1.0
    """After the controller reports ``done``, the loop runs until the wheels stop, at most this."""
    stuck_timeout_s: float = math.inf
    """The run fails ('stuck') once the robot has not moved 1 cm for this long before arriving."""
    moving: tuple[tuple[int, PathWalker], ...] = ()
    """Moving obstacles: (obstacle index, its walker). The world must hold them as mocap bodies."""
    known_map: bool = True
    """True: the controller is told every obstacle (the papers' a priori map); False: none."""
    lidar: LidarSpec | None = None
    """The robot's 2D lidar, or None for none (the robot model must have a ``lidar`` site)."""
    map_radii_m: tuple[float, ...] | None = None
    """The obstacle radii the controller is told (the scenario's: 0 for paper B's points, whose
    posts are 5 mm thick); None: the world's geoms'."""

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return max(1, round(self.ctrl_dt_s / self.physics_dt_s))


@dataclass
class LoopResult:
    """The trace and the ground-truth measures of one run (see :func:`run_loop`)."""

    trace: Trace
    measures: dict


class _Fault(Exception):
    """A controller's fault: ends the run with ``controller_error``."""


def robot_info(world: World) -> RobotInfo:
    """The robot's geometry and limits as a controller is told them."""
    h = world.handles
    return RobotInfo(h.wheel_radius_m, h.half_track_m, h.footprint_radius_m,
                     h.footprint_offset_m, h.control_point_offset_m, h.top_wheel_radps)


def _targets(config: LoopConfig) -> tuple[Target, ...]:
    gx, gy = config.goal_xy if config.goal_xy is not None else (math.nan, math.nan)
    n = len(config.waypoints)
    route = [Target(float(x), float(y), float(tol), i, False)
             for i, (x, y, tol) in enumerate(config.waypoints)]
    route.append(Target(float(gx), float(gy), float(config.goal_tolerance_m), n, True))
    return tuple(route)


def _movers(world: World, config: LoopConfig) -> list[tuple[int, int, PathWalker]]:
    movers = []
    for index, walker in config.moving:
        mocap = world.obstacle_mocap[index]
        if mocap < 0:
            raise ValueError(f"obstacle {index} moves but is not a mocap body of the world")
        movers.append((index, mocap, walker))
    return movers


def fine_margin_m(world: World, walkers: list, ctrl_dt_s: float) -> float:
    """The clearance below which the physics is stepped one step at a time: robot and obstacle
    close in by at most this in a tick (plus 5 mm)."""
    h = world.handles
    closing_mps = h.max_wheel_radps * h.wheel_radius_m + max(
        (w.max_speed_mps for w in walkers), default=0.0)
    return closing_mps * ctrl_dt_s + 0.005


def _command_fault(cmd: Any) -> str:
    if not isinstance(cmd, Command):
        return f"returned {type(cmd).__name__} {cmd!r:.60}, expected an apf_mj.Command"
    if all(f is not None for f in (cmd.v_mps, cmd.omega_radps, cmd.left_radps,
                                   cmd.right_radps)):
        return ("returned a Command with both wheel commands: give v_mps and omega_radps, or "
                "left_radps and right_radps, not both")
    return ("returned a Command without a whole wheel command: give v_mps and omega_radps, or "
            "left_radps and right_radps")


@cython.cfunc
@cython.inline
def _number(value: Any, name: str) -> cython.double:
    """A command's number: a finite float as it is, anything else through :func:`_as_float`."""
    f: cython.double
    if type(value) is float:
        f = value
        if f - f == 0.0:
            return f
    return _as_float(value, name)


def _as_float(value: Any, name: str) -> float:
    try:
        if isinstance(value, (str, bytes)):
            raise TypeError
        f = float(value)
    except (TypeError, ValueError):
        raise _Fault(f"returned {name} = {value!r:.40}, expected a number") from None
    if not math.isfinite(f):
        raise _Fault(f"returned {name} = {f!r}, expected a finite number")
    return f


@cython.locals(row=cython.Py_ssize_t, n_ticks=cython.Py_ssize_t, nsub=cython.int,
               k=cython.int, bits=cython.int, qa=cython.Py_ssize_t, lq=cython.Py_ssize_t,
               rq=cython.Py_ssize_t, ld=cython.Py_ssize_t, rd=cython.Py_ssize_t,
               la=cython.Py_ssize_t, ra=cython.Py_ssize_t, nq=cython.Py_ssize_t,
               target_i=cython.Py_ssize_t, last_target=cython.Py_ssize_t,
               t=cython.double, ctrl_dt=cython.double, dt_phys=cython.double,
               x=cython.double, y=cython.double, z=cython.double, yaw=cython.double,
               yaw_prev=cython.double, rate=cython.double, ex=cython.double,
               ey=cython.double, eth=cython.double, left=cython.double, right=cython.double,
               v=cython.double, omega=cython.double, fx=cython.double, fy=cython.double,
               clear=cython.double, min_clear=cython.double, wl=cython.double,
               wr=cython.double, unit_radps=cython.double, unit_rpm=cython.double,
               top=cython.double, wheel_r=cython.double, half_b=cython.double,
               foot_r=cython.double, foot_off=cython.double, fine_margin=cython.double,
               gx=cython.double, gy=cython.double, still_x=cython.double,
               still_y=cython.double, still_t=cython.double, stuck_after=cython.double,
               settle=cython.double, units_l=cython.int, units_r=cython.int,
               limit_units=cython.int, cl=cython.longlong, cr=cython.longlong,
               off_l=cython.longlong, off_r=cython.longlong, mode_code=cython.int,
               qw=cython.double, qx=cython.double, qy=cython.double, qz=cython.double,
               arrived=cython.bint, arrived_at=cython.double, warned=cython.int,
               i=cython.Py_ssize_t, tx=cython.double, ty=cython.double, ttol=cython.double,
               c=Command, obs=Observation, nan=cython.double, odom=Odometry, gyro=Gyro,
               truth=ObstacleArrays, monitor=ContactMonitor, exact=ExactClearance,
               fpx=cython.double, fpy=cython.double, mocap=cython.Py_ssize_t,
               index=cython.Py_ssize_t)
def run_loop(
    world: World,
    config: LoopConfig,
    controller: Any,
    data: mujoco.MjData | None = None,
    on_tick: Callable[[int], None] | None = None,
) -> LoopResult:
    """Run one closed loop from ``config.start`` for at most ``config.duration_s``.

    ``controller`` is anything with ``step(obs) -> Command`` (and optionally ``reset(task)``),
    or a callable ``obs -> Command``. ``on_tick(row)`` is called after each tick's row is
    recorded (the live viewer's hook). A controller that raises or returns something that is not
    a finite command ends the run with the failure ``controller_error``, naming the tick.

    Returns the trace and the measures: ``true_pose``, ``odometry_pose``, ``odometry_error_m``,
    ``heading_error_rad``, ``path_length_m``, ``estimated_path_length_m``,
    ``min_clearance_m``, ``collisions``, ``first_collision_time_s``, ``max_wheel_rpm``,
    ``arrived``, ``arrival_time_s``, ``sim_time_s``, ``wall_time_s``, ``real_time_factor``,
    ``failure`` (None, or ``{"code", "text"}``) and ``mujoco_warnings``.
    """
    wall_start = time.perf_counter()
    model = world.model
    h = world.handles
    configure(world, config.friction, config.physics_dt_s)
    if data is None:
        data = mujoco.MjData(model)
    set_start_pose(world, data, *config.start)

    # --- the controller, its task and its map ---
    step = getattr(controller, "step", None)
    if step is None:
        if not callable(controller):
            raise TypeError(f"expected a controller with step(obs) or a callable, got "
                            f"{controller!r}")
        step = controller
    info = robot_info(world)
    targets = _targets(config)
    movers = _movers(world, config)
    mover_of = {index: (mocap, walker) for index, mocap, walker in movers}
    base_map: list = list(map_obstacles(world, config.map_radii_m))
    for i, (_mocap, walker) in mover_of.items():
        sx, sy, svx, svy = walker.state(0.0)
        base_map[i] = base_map[i]._replace(x_m=sx, y_m=sy, vx_mps=svx, vy_mps=svy, moving=True)
    known = config.known_map
    obstacles_now: tuple = tuple(base_map) if known else ()
    task = Task(targets[-1], targets, info, config.substeps * config.physics_dt_s,
                float(config.duration_s), obstacles_now, int(config.seed),
                "known" if known else "sensed")
    reset = getattr(controller, "reset", None)

    # --- sensors, odometry, measures ---
    rng = Generator(PCG64(config.seed))
    gyro = Gyro(config.gyro_noise_std_radps, config.gyro_bias_radps, rng)
    bits = config.encoder_bits
    off_l, off_r = config.encoder_offset_counts
    odom = Odometry(h.wheel_radius_m, h.wheel_separation_m, config.heading_source, bits)
    lq, rq, ld, rd = h.left_qpos, h.right_qpos, h.left_dof, h.right_dof
    la, ra = h.left_actuator, h.right_actuator
    qa = h.qpos_adr
    nq = model.nq
    qpos: cython.double[:] = data.qpos
    qvel: cython.double[:] = data.qvel
    ctrl: cython.double[:] = data.ctrl
    mocap_v: cython.double[:, :] = data.mocap_pos
    nmocap = model.nmocap
    warning_number = data.warning.number
    rate = gyro.read(float(data.sensordata[h.gyro_adr + 2]))  # at rest: the gyro's error alone
    cl = encoder_counts(qpos[lq], bits, off_l)
    cr = encoder_counts(qpos[rq], bits, off_r)
    odom.reset(*config.start, cl, cr, rate)

    nsub = config.substeps
    dt_phys = config.physics_dt_s
    ctrl_dt = nsub * dt_phys
    n_ticks = int(math.floor(config.duration_s / ctrl_dt + 1e-9))
    cap = min(n_ticks + 1, _FIRST_ROWS)
    table = np.zeros((cap, _NCOL))
    rows: cython.double[:, :] = table
    qpos_table = np.zeros((cap, nq))
    qrows: cython.double[:, :] = qpos_table
    mocap_table = np.zeros((cap, nmocap, 3))
    mrows: cython.double[:, :, :] = mocap_table
    events: list[tuple[float, str]] = []
    modes: dict[str, int] = dict(MODE_CODES)

    # the obstacles' true centres (moving ones updated every tick) and radii
    truth = ObstacleArrays(map_obstacles(world))  # circles as built (posts 5 mm), boxes
    foot_r = h.footprint_radius_m
    foot_off = h.footprint_offset_m
    monitor = ContactMonitor(model, h.robot_geoms, world.obstacle_geoms)
    exact = ExactClearance(model, h.robot_geoms, world.obstacle_geoms, data)
    lidar = None if config.lidar is None else Lidar(
        model, h.lidar_site, h.base_body, h.lidar_mount, config.lidar, ctrl_dt,
        Generator(PCG64([int(config.seed), 1])))  # a stream of its own: the gyro's is unchanged
    if lidar is not None:
        lidar.attach(data)
    scans: list = []
    fine_margin = fine_margin_m(world, [w for _, _, w in movers], ctrl_dt)
    wheel_r = h.wheel_radius_m
    half_b = h.half_track_m
    top = h.top_wheel_radps
    unit_radps = h.servo.unit_radps
    unit_rpm = h.servo.unit_rpm
    limit_units = h.servo.limit_units
    target_i = 0
    last_target = len(targets) - 1
    target = targets[0]
    ahead: dict = {}  # moving obstacles' states at the next tick, from the physics step
    map_radius = [o.radius_m for o in base_map]
    tx, ty, ttol = target.x_m, target.y_m, target.tolerance_m
    mj_step = mujoco.mj_step
    nan = math.nan
    gx, gy = targets[-1].x_m, targets[-1].y_m
    new_tuple = tuple.__new__

    min_clear = math.inf
    failure: dict | None = None
    arrived = False
    arrived_at = 0.0
    yaw_prev = 0.0
    still_x, still_y, still_t = config.start[0], config.start[1], 0.0
    stuck_after = config.stuck_timeout_s
    settle = config.settle_s
    done_rows = 0
    try:
        if reset is not None:
            try:
                reset(task)
            except Exception as err:
                raise _Fault(f"reset(task) raised {type(err).__name__}: {err}") from None
        for row in range(n_ticks + 1):
            t = row * ctrl_dt
            if movers:
                current = list(base_map)
                for index, _mocap, walker in movers:
                    state = ahead.pop(index, None)  # computed for the physics last tick
                    ox, oy, ovx, ovy = state if state is not None else walker.state(t)
                    truth.move(index, ox, oy)
                    current[index] = new_tuple(MapObstacle, (ox, oy, map_radius[index], ovx,
                                                             ovy, True, index, "circle", 0.0,
                                                             0.0, 0.0))
                if known:
                    obstacles_now = tuple(current)
            # --- ground truth of this instant ---
            x = qpos[qa]
            y = qpos[qa + 1]
            z = qpos[qa + 2]
            if not (abs(z) < 1.0 and (x + y) - (x + y) == 0.0):  # finite
                failure = {"code": "left_floor", "text": "the robot left the floor (or diverged)"}
                break
            qw = qpos[qa + 3]
            qx = qpos[qa + 4]
            qy = qpos[qa + 5]
            qz = qpos[qa + 6]
            yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            # --- sense: what the robot's own sensors report ---
            cl = encoder_counts(qpos[lq], bits, off_l)
            cr = encoder_counts(qpos[rq], bits, off_r)
            if row:
                rate = gyro.read(wrap_angle(yaw - yaw_prev) / ctrl_dt)  # mean rate over the tick
                odom.update(cl, cr, rate, ctrl_dt)
            yaw_prev = yaw
            ex = odom.x_m
            ey = odom.y_m
            eth = odom.heading_rad
            tick_events: tuple = ()
            while target_i < last_target and hypot(tx - ex, ty - ey) < ttol:
                tick_events += (f"waypoint {target_i} reached",)
                target_i += 1
                target = targets[target_i]
                tx, ty, ttol = target.x_m, target.y_m, target.tolerance_m
            # --- decide ---
            obs = Observation.__new__(Observation)
            obs.t_s = t
            obs.pose_est = new_tuple(Pose, (ex, ey, eth))
            obs.encoder_counts = (cl, cr)
            obs.gyro_radps = rate
            obs.target = target
            obs.obstacles = obstacles_now
            if lidar is not None and lidar.due(row):
                scan = lidar.scan(data, t, truth)
                scans.append(scan)
                obs.scan = scan
            else:
                obs.scan = None
            try:
                cmd = step(obs)
            except Exception as err:
                raise _Fault(f"raised {type(err).__name__}: {err}") from None
            if not isinstance(cmd, Command):
                raise _Fault(_command_fault(cmd))
            c = cython.cast(Command, cmd)
            if c.v_mps is not None and c.omega_radps is not None and c.left_radps is None \
                    and c.right_radps is None:
                v = _number(c.v_mps, "v_mps")
                omega = _number(c.omega_radps, "omega_radps")
                left, right = wheel_speeds(v, omega, wheel_r, half_b, top)
            elif c.left_radps is not None and c.right_radps is not None and c.v_mps is None \
                    and c.omega_radps is None:
                left = _number(c.left_radps, "left_radps")
                right = _number(c.right_radps, "right_radps")
                v, omega = twist_from_wheel_speeds(left, right, wheel_r, half_b)
            else:
                raise _Fault(_command_fault(cmd))
            units_l = quantize_units(left, unit_radps, limit_units)
            units_r = quantize_units(right, unit_radps, limit_units)
            ctrl[la] = units_l * unit_radps
            ctrl[ra] = units_r * unit_radps
            force = c.force_xy
            if force is None:
                fx = nan
                fy = nan
            elif isinstance(force, (tuple, list)) and len(force) == 2:
                fx = _number(force[0], "force_xy[0]")
                fy = _number(force[1], "force_xy[1]")
            else:
                raise _Fault(f"returned force_xy = {force!r:.40}, expected None or (fx, fy)")
            mode = c.mode
            if not isinstance(mode, str):
                raise _Fault(f"returned mode = {mode!r:.40}, expected a string")
            mode_code = modes.get(mode, -1)
            if mode_code < 0:
                mode_code = modes[mode] = len(modes)
            cmd_events = c.events
            if cmd_events:
                if not isinstance(cmd_events, (tuple, list)) or not all(
                        isinstance(text, str) for text in cmd_events):
                    raise _Fault(f"returned events = {cmd_events!r:.40}, expected a tuple "
                                 "of strings")
                tick_events += tuple(cmd_events)
            for text in tick_events:
                events.append((t, text))
            # --- measure (ground truth) ---
            fpx = x + foot_off * cos(yaw)
            fpy = y + foot_off * sin(yaw)
            clear = footprint_clearance(fpx, fpy, foot_r, truth)
            if clear < min_clear:
                min_clear = clear
            # the exact clearance: every physics step near an obstacle (below), else every
            # few ticks, and only when the footprint says an obstacle could come nearer
            if clear < exact.best_m and row % _EXACT_EVERY_TICKS == 0:
                exact.update(data, truth, fpx, fpy, foot_r)
            wl = qvel[ld]
            wr = qvel[rd]
            if row >= rows.shape[0]:
                table = np.concatenate([table, np.zeros_like(table)])
                qpos_table = np.concatenate([qpos_table, np.zeros_like(qpos_table)])
                mocap_table = np.concatenate([mocap_table, np.zeros_like(mocap_table)])
                mrows = mocap_table
                rows = table
                qrows = qpos_table
            rows[row, 0] = t
            rows[row, 1] = x
            rows[row, 2] = y
            rows[row, 3] = yaw
            rows[row, 4] = ex
            rows[row, 5] = ey
            rows[row, 6] = eth
            rows[row, 7] = v
            rows[row, 8] = omega
            rows[row, 9] = units_l * unit_rpm
            rows[row, 10] = units_r * unit_rpm
            rows[row, 11] = present_rpm(wl, unit_radps, unit_rpm)
            rows[row, 12] = present_rpm(wr, unit_radps, unit_rpm)
            rows[row, 13] = cl
            rows[row, 14] = cr
            rows[row, 15] = rate
            rows[row, 16] = fx
            rows[row, 17] = fy
            rows[row, 18] = hypot(gx - x, gy - y)
            rows[row, 19] = clear
            rows[row, 20] = mode_code
            for i in range(nq):
                qrows[row, i] = qpos[i]
            if nmocap:
                for i in range(nmocap):
                    mrows[row, i, 0] = mocap_v[i, 0]
                    mrows[row, i, 1] = mocap_v[i, 1]
                    mrows[row, i, 2] = mocap_v[i, 2]
            done_rows = row + 1
            if on_tick is not None:
                on_tick(row)
            if c.done and not arrived:
                arrived = True
                arrived_at = t
            if (x - still_x) ** 2 + (y - still_y) ** 2 > 1e-4:
                still_x, still_y, still_t = x, y, t
            elif not arrived and t - still_t >= stuck_after:
                failure = {"code": "stuck", "text": f"the robot has not moved 1 cm in "
                           f"{stuck_after:g} s (at {x:.3f}, {y:.3f}), short of its goal"}
                break
            if arrived and ((abs(wl) < 0.01 and abs(wr) < 0.01) or t - arrived_at >= settle):
                break
            if row == n_ticks:
                break
            # --- act ---
            if clear < fine_margin:
                for k in range(nsub):
                    for index, mocap, walker in movers:
                        state = walker.state(t + (k + 1) * dt_phys)
                        mocap_v[mocap, 0] = state[0]
                        mocap_v[mocap, 1] = state[1]
                        if k == nsub - 1:
                            ahead[index] = state
                    mj_step(model, data)
                    if monitor.check(data, t + (k + 1) * dt_phys):
                        events.append((float(data.time), "collision"))
                    # near an obstacle the exact clearance is measured every physics step
                    qw = qpos[qa + 3]
                    qz = qpos[qa + 6]
                    qx = qpos[qa + 4]
                    qy = qpos[qa + 5]
                    yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
                    fpx = qpos[qa] + foot_off * cos(yaw)
                    fpy = qpos[qa + 1] + foot_off * sin(yaw)
                    if footprint_clearance(fpx, fpy, foot_r, truth) < exact.best_m:
                        exact.update(data, truth, fpx, fpy, foot_r)
            else:
                for index, mocap, walker in movers:
                    state = walker.state(t + ctrl_dt)  # far from the robot: a whole tick
                    mocap_v[mocap, 0] = state[0]
                    mocap_v[mocap, 1] = state[1]
                    ahead[index] = state
                mj_step(model, data, nsub)
            if row % _WARNING_CHECK_TICKS == 0 and _warned(warning_number):
                failure = _warning_failure(data)
                break
    except _Fault as fault:
        tick = done_rows
        failure = {"code": "controller_error",
                   "text": f"the controller {fault} at tick {tick} (t = {tick * ctrl_dt:.2f} s)"}
    except KeyboardInterrupt:
        failure = {"code": "interrupted", "text": "the run was interrupted (Ctrl-C or SIGTERM)"}
    if failure is None and warning_number.any():
        failure = _warning_failure(data)
    names = tuple(sorted(modes, key=modes.__getitem__))
    trace = Trace(table[:done_rows].copy(), events, qpos_table[:done_rows].copy(),
                  mocap_table[:done_rows].copy(), names, scans)
    wall = time.perf_counter() - wall_start
    measures = run_measures(world.handles, data, trace.data, odom.pose, exact.best_m, monitor,
                            arrived_at if arrived else None, failure, wall)
    measures["min_footprint_clearance_m"] = None if math.isinf(min_clear) else min_clear
    return LoopResult(trace, measures)


@cython.cfunc
def _warned(counts: cython.int[:]) -> cython.bint:
    """True if any of MuJoCo's warning counters is set."""
    i: cython.Py_ssize_t
    for i in range(len(counts)):
        if counts[i]:
            return True
    return False


def _warning_failure(data: mujoco.MjData) -> dict:
    kinds = [mujoco.mjtWarning(i).name for i, n in enumerate(data.warning.number) if n]
    return {"code": "physics_warning", "text": "MuJoCo warned: " + ", ".join(kinds)}
