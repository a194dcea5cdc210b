"""The closed loop: sensors -> odometry (Eq. 9) -> policy -> servos -> MuJoCo, per control tick.

One control tick reads the encoders and the gyro, advances the odometry, asks the policy (a
potential-field controller, or a fixed open-loop command for ``apf-mj drive``) for wheel speeds,
quantises them as the servo does, and advances the physics by ``ctrl_dt_s`` in one ``mj_step``
call. Ground truth is read only to record the trace and to measure the run. Near an obstacle the
physics is stepped one step at a time so that no robot-obstacle contact is missed between ticks.

The trace is a preallocated array with one row per tick (:data:`TRACE_COLUMNS`), so the loop does
not allocate as it runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import mujoco
import numpy as np
from numpy.random import PCG64, Generator  # imported here, not during the first run

from apf_mj import compiled as compiled_loop
from apf_mj.metrics import (
    ClearanceMeter,
    ContactMonitor,
    path_length_m,
    true_pose,
    wrap_angle,
)
from apf_mj.motion import PathWalker
from apf_mj.odometry import Odometry
from apf_mj.scene import World, configure, set_start_pose
from apf_mj.sensors import COUNTS_PER_REV, Gyro, encoder_counts

__all__ = [
    "TRACE_COLUMNS",
    "MODE_CODES",
    "LoopConfig",
    "PolicyOutput",
    "Policy",
    "ConstantWheelPolicy",
    "Trace",
    "LoopResult",
    "run_loop",
    "loop_measures",
    "moving_bodies",
    "start_run",
    "obstacle_listeners",
    "fine_margin_m",
]

TRACE_COLUMNS: tuple[str, ...] = (
    "t_s",
    "x_m", "y_m", "heading_rad",
    "est_x_m", "est_y_m", "est_heading_rad",
    "v_cmd_mps", "omega_cmd_radps",
    "left_cmd_rpm", "right_cmd_rpm",
    "left_rpm", "right_rpm",
    "left_counts", "right_counts",
    "gyro_radps",
    "force_x", "force_y",
    "goal_distance_m", "clearance_m",
    "mode",
)
"""Columns of :attr:`Trace.data`: true pose, estimate, commands (v, omega and per-wheel rpm as
sent to the servo), measured wheel speed (Present Velocity, rpm), encoder registers, gyro reading,
field force, true goal distance and clearance, and the controller mode code."""

#: Controller modes as stored in the trace's ``mode`` column.
MODE_CODES: dict[str, int] = {"open_loop": 0, "drive": 1, "escape": 2, "arrived": 3}

_COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}
#: MuJoCo's warning counters are checked every this many ticks (and at the end of the run).
_WARNING_CHECK_TICKS = 10


@dataclass(frozen=True)
class LoopConfig:
    """Everything a run needs besides the world and the policy."""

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
    settle_s: float = 1.0
    """After the policy reports arrival, the loop runs until the wheels stop, at most this long."""
    stuck_timeout_s: float = math.inf
    """The run fails ('stuck') once the robot has not moved 1 cm for this long before arriving."""
    moving: tuple[tuple[int, PathWalker], ...] = ()
    """Moving obstacles: (obstacle index, its walker). The world must hold them as mocap bodies."""

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return max(1, round(self.ctrl_dt_s / self.physics_dt_s))


class PolicyOutput(NamedTuple):
    """What a policy returns each tick."""

    left_radps: float
    right_radps: float
    v_mps: float
    omega_radps: float
    force_x: float = math.nan
    force_y: float = math.nan
    mode: int = 0
    events: tuple[str, ...] = ()
    done: bool = False


class Policy(Protocol):
    """Turns the odometry estimate into wheel-speed commands; never sees ground truth.

    With moving obstacles, :func:`run_loop` tells the policy where they are every tick: through
    ``move_obstacle(index, x_m, y_m)`` once per mover when the policy has that method, else
    through ``set_obstacles(centres)`` with all of them (an ``(N, 2)`` array), if it has that.
    """

    def reset(self) -> None:
        """Forget all state; called before a run."""

    def __call__(self, t_s: float, x_m: float, y_m: float, heading_rad: float) -> PolicyOutput:
        """Commands for the estimate ``(x_m, y_m, heading_rad)`` at time ``t_s``."""


@dataclass
class ConstantWheelPolicy:
    """Open loop: the same wheel speeds (rad/s) every tick, as ``apf-mj drive`` uses."""

    left_radps: float
    right_radps: float
    wheel_radius_m: float
    half_track_m: float

    def reset(self) -> None:
        """Nothing to reset."""

    def __call__(self, t_s: float, x_m: float, y_m: float, heading_rad: float) -> PolicyOutput:
        r, b = self.wheel_radius_m, self.half_track_m
        v = 0.5 * r * (self.right_radps + self.left_radps)
        omega = 0.5 * r * (self.right_radps - self.left_radps) / b
        return PolicyOutput(self.left_radps, self.right_radps, v, omega)


@dataclass
class Trace:
    """One row per control tick (columns :data:`TRACE_COLUMNS`) and the events seen.

    ``qpos`` (one row of ``MjData.qpos`` per tick) and ``mocap_pos`` (``MjData.mocap_pos`` per
    tick, shape (ticks, nmocap, 3)) let a renderer replay the run exactly.
    """

    data: np.ndarray
    events: list[tuple[float, str]] = field(default_factory=list)
    qpos: np.ndarray | None = None
    mocap_pos: np.ndarray | None = None

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[:, _COL[column]]

    def __len__(self) -> int:
        return int(self.data.shape[0])


@dataclass
class LoopResult:
    """The trace and the measured quantities of one run."""

    trace: Trace
    measures: dict
    """Ground-truth measures (see :func:`run_loop`)."""


def run_loop(
    world: World,
    config: LoopConfig,
    policy: Policy,
    data: mujoco.MjData | None = None,
    on_tick: Callable[[int], None] | None = None,
    compiled: bool | None = None,
) -> LoopResult:
    """Run one closed loop from ``config.start`` for at most ``config.duration_s``.

    ``compiled``: ``None`` (the default) runs the compiled loop of :mod:`apf_mj.compiled`
    whenever it can (no ``on_tick`` hook, the extension usable here), else this interpreted
    loop; ``False`` always runs this one; ``True`` insists on the compiled one
    (``RuntimeError`` if it is not available, ``ValueError`` with a hook). Both give the same
    results, bit for bit, for any policy: the compiled loop runs the built-in controllers in C
    and calls any other policy as this loop does.

    Returns the trace and a dict of measures: ``true_pose``, ``odometry_pose``,
    ``odometry_error_m``, ``heading_error_rad``, ``path_length_m``, ``encoder_path_length_m``,
    ``min_clearance_m``, ``collisions``, ``first_collision_time_s``, ``max_wheel_rpm``,
    ``arrived``, ``arrival_time_s``, ``sim_time_s``, ``wall_time_s``, ``real_time_factor``,
    ``failure`` (None, or ``{"code", "text"}``) and ``mujoco_warnings``.
    """
    if compiled is not False:
        if compiled and on_tick is not None:
            raise ValueError("run_loop: a tick hook (on_tick) needs the interpreted loop")
        if on_tick is None and (compiled or compiled_loop.available()):
            return compiled_loop.run_compiled(world, config, policy, data)
    wall_start = time.perf_counter()
    model = world.model
    h = world.handles
    data = start_run(world, config, policy, data)

    rng = Generator(PCG64(config.seed))
    gyro = Gyro(config.gyro_noise_std_radps, config.gyro_bias_radps, rng)
    bits = config.encoder_bits
    off_l, off_r = config.encoder_offset_counts
    odom = Odometry(h.wheel_radius_m, h.wheel_separation_m, config.heading_source, bits)
    qpos, qvel, ctrl = data.qpos, data.qvel, data.ctrl
    lq, rq, ld, rd = h.left_qpos, h.right_qpos, h.left_dof, h.right_dof
    la, ra = h.left_actuator, h.right_actuator
    qa = h.qpos_adr
    # at rest at the start: the first reading is the instantaneous MuJoCo gyro (zero) plus error
    rate0 = gyro.read(float(data.sensordata[h.gyro_adr + 2]))
    odom.reset(*config.start, encoder_counts(qpos[lq], bits, off_l),
               encoder_counts(qpos[rq], bits, off_r), rate0)

    nsub = config.substeps
    ctrl_dt = nsub * config.physics_dt_s
    n_ticks = int(math.floor(config.duration_s / ctrl_dt + 1e-9))
    # rows are kept as Python tuples and lists and become arrays once, at the end: a tuple
    # append costs a tenth of a numpy row assignment
    rows_log: list[tuple] = []
    qpos_rows: list[list[float]] = []
    mocap_rows: list[list[list[float]]] = []
    has_mocap = model.nmocap > 0
    events: list[tuple[float, str]] = []

    clearance = ClearanceMeter(h.footprint_radius_m, world.obstacle_xy, world.obstacle_radius_m)
    foot_off = h.footprint_offset_m  # the footprint circle's centre, ahead of the base origin
    monitor = ContactMonitor(model, h.robot_geoms, world.obstacle_geoms)
    movers = moving_bodies(world, config)
    obstacles_now = world.obstacle_xy.copy()  # current centres, what the policy is told
    move_obstacle, set_obstacles = obstacle_listeners(policy, movers)
    mocap_pos = data.mocap_pos
    fine_margin = fine_margin_m(world, movers, ctrl_dt)
    dt_phys = config.physics_dt_s
    gx, gy = config.goal_xy if config.goal_xy is not None else (math.nan, math.nan)
    warning_number = data.warning.number
    # the servo's quantisation (actuators.quantize_velocity) and the encoders' registers
    # (sensors.encoder_counts), inlined: the same arithmetic without a call and a tuple per wheel
    servo_units = h.servo.units
    unit_radps, unit_rpm = h.servo.unit_radps, h.servo.unit_rpm
    per_rad = COUNTS_PER_REV / (2.0 * math.pi)
    half_reg = 1 << (bits - 1)
    full_reg = 1 << bits
    floor = math.floor

    min_clear = math.inf
    failure: dict | None = None
    arrived_at: float | None = None
    yaw_prev = 0.0
    still_x, still_y, still_t = config.start[0], config.start[1], 0.0  # last place it moved from
    stuck_after = config.stuck_timeout_s
    done = 0  # rows of the trace that are complete
    try:
        for row in range(n_ticks + 1):
            t = row * ctrl_dt
            if movers:
                for index, _mocap, walker in movers:
                    ox, oy = walker.position(t)
                    clearance.move(index, ox, oy)
                    if move_obstacle is not None:
                        move_obstacle(index, ox, oy)
                    elif set_obstacles is not None:
                        obstacles_now[index, 0] = ox
                        obstacles_now[index, 1] = oy
                if set_obstacles is not None:
                    set_obstacles(obstacles_now)
            # --- ground truth of this instant ---
            q = qpos.tolist()  # one conversion; scalar reads from numpy cost more
            x, y, z = q[qa], q[qa + 1], q[qa + 2]
            if not (abs(z) < 1.0 and math.isfinite(x + y)):
                failure = {"code": "left_floor", "text": "the robot left the floor (or diverged)"}
                break
            qw, qx, qy, qz = q[qa + 3], q[qa + 4], q[qa + 5], q[qa + 6]
            yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            # --- sense (what the robot's own sensors report) ---
            cl = ((floor(q[lq] * per_rad) + off_l + half_reg) % full_reg) - half_reg
            cr = ((floor(q[rq] * per_rad) + off_r + half_reg) % full_reg) - half_reg
            if row:
                # the gyro reports the mean yaw rate over the tick (see apf_mj.sensors)
                rate = gyro.read(wrap_angle(yaw - yaw_prev) / ctrl_dt)
                odom.update(cl, cr, rate, ctrl_dt)
            else:
                rate = rate0
            yaw_prev = yaw
            ex, ey, eth = odom.x_m, odom.y_m, odom.heading_rad
            # --- decide ---
            out = policy(t, ex, ey, eth)
            units_l = servo_units(float(out.left_radps))  # as floats, whatever the policy gave
            units_r = servo_units(float(out.right_radps))
            ctrl[la] = units_l * unit_radps
            ctrl[ra] = units_r * unit_radps
            for text in out.events:
                events.append((t, text))
            # --- measure (ground truth) ---
            if foot_off:
                clear = clearance(x + foot_off * math.cos(yaw), y + foot_off * math.sin(yaw))
            else:
                clear = clearance(x, y)
            if clear < min_clear:
                min_clear = clear
            qv = qvel.tolist()
            wl, wr = qv[ld], qv[rd]
            rows_log.append((
                t, x, y, yaw, ex, ey, eth, out.v_mps, out.omega_radps,
                units_l * unit_rpm, units_r * unit_rpm,
                round(wl / unit_radps) * unit_rpm, round(wr / unit_radps) * unit_rpm,
                cl, cr, rate, out.force_x, out.force_y,
                math.hypot(gx - x, gy - y), clear, out.mode,
            ))
            qpos_rows.append(q)
            if has_mocap:
                mocap_rows.append(mocap_pos.tolist())
            done = row + 1
            if on_tick is not None:
                on_tick(row)
            if out.done and arrived_at is None:
                arrived_at = t
            if (x - still_x) ** 2 + (y - still_y) ** 2 > 1e-4:
                still_x, still_y, still_t = x, y, t
            elif arrived_at is None and t - still_t >= stuck_after:
                failure = {"code": "stuck", "text": f"the robot has not moved 1 cm in "
                           f"{stuck_after:g} s (at {x:.3f}, {y:.3f}), short of its goal"}
                break
            if arrived_at is not None and (
                (abs(wl) < 0.01 and abs(wr) < 0.01) or t - arrived_at >= config.settle_s
            ):
                break
            if row == n_ticks:
                break
            # --- act ---
            if clear < fine_margin:
                for k in range(nsub):
                    for _, mocap, walker in movers:
                        ox, oy = walker.position(t + (k + 1) * dt_phys)
                        mocap_pos[mocap, 0] = ox
                        mocap_pos[mocap, 1] = oy
                    mujoco.mj_step(model, data)
                    if monitor.check(data, t + (k + 1) * dt_phys):
                        events.append((float(data.time), "collision"))
            else:
                for _, mocap, walker in movers:
                    # obstacles far from the robot may move a whole tick at once
                    ox, oy = walker.position(t + ctrl_dt)
                    mocap_pos[mocap, 0] = ox
                    mocap_pos[mocap, 1] = oy
                mujoco.mj_step(model, data, nsub)
            if row % _WARNING_CHECK_TICKS == 0 and warning_number.any():
                failure = _warning_failure(data)
                break
    except KeyboardInterrupt:
        failure = {"code": "interrupted", "text": "the run was interrupted (Ctrl-C or SIGTERM)"}
    if failure is None and warning_number.any():
        failure = _warning_failure(data)
    rows = done
    table = np.array(rows_log[:rows], dtype=float).reshape(rows, len(TRACE_COLUMNS))
    qpos_table = np.array(qpos_rows[:rows], dtype=float).reshape(rows, model.nq)
    if has_mocap:
        mocap_table = np.array(mocap_rows[:rows], dtype=float).reshape(rows, model.nmocap, 3)
    else:
        mocap_table = np.empty((rows, 0, 3))
    trace = Trace(table, events, qpos_table, mocap_table)
    wall = time.perf_counter() - wall_start
    measures = loop_measures(world, data, trace, odom.pose, min_clear, monitor, arrived_at,
                             failure, wall)
    return LoopResult(trace, measures)


def loop_measures(
    world: World, data: mujoco.MjData, trace: Trace, odometry_pose: tuple[float, float, float],
    min_clear: float, monitor: ContactMonitor, arrived_at: float | None, failure: dict | None,
    wall_time_s: float,
) -> dict:
    """The measures :func:`run_loop` returns, from a finished run's state (also used by
    :mod:`apf_mj.batch`, so both report alike)."""
    tx, ty, tyaw = true_pose(data, world.handles)
    ox, oy, oheading = odometry_pose
    rows = len(trace)
    sim_time = float(data.time)
    return {
        "true_pose": [tx, ty, tyaw],
        "odometry_pose": [ox, oy, wrap_angle(oheading)],
        "odometry_error_m": math.hypot(ox - tx, oy - ty),
        "heading_error_rad": wrap_angle(oheading - tyaw),
        "path_length_m": path_length_m(trace.data[:, 1:3]),
        "estimated_path_length_m": path_length_m(trace.data[:, 4:6]),
        "min_clearance_m": None if math.isinf(min_clear) else float(min_clear),
        "collisions": monitor.collisions,
        "first_collision_time_s": monitor.first_collision_time_s,
        "max_wheel_rpm": float(np.max(np.abs(trace.data[:, 11:13]))) if rows else 0.0,
        "arrived": arrived_at is not None,
        "arrival_time_s": arrived_at,
        "sim_time_s": sim_time,
        "wall_time_s": wall_time_s,
        "real_time_factor": sim_time / wall_time_s if wall_time_s > 0 else math.inf,
        "failure": failure,
        "mujoco_warnings": int(data.warning.number.sum()),
    }


def start_run(world: World, config: LoopConfig, policy: Policy,
              data: mujoco.MjData | None = None) -> mujoco.MjData:
    """A run's start, for :func:`run_loop` and the compiled loop alike: the run's friction and
    time step in the model, ``data`` (a new one if None) at the start pose, the policy reset."""
    configure(world, config.friction, config.physics_dt_s)
    if data is None:
        data = mujoco.MjData(world.model)
    set_start_pose(world, data, *config.start)
    policy.reset()
    return data


def obstacle_listeners(policy: Policy, movers: list) -> tuple:
    """``(move_obstacle, set_obstacles)``: how ``policy`` is told of the movers each tick. A
    policy that can move one obstacle is told of each mover; another gets all the centres if it
    takes them; both are None without movers."""
    move_obstacle = getattr(policy, "move_obstacle", None) if movers else None
    set_obstacles = None if move_obstacle is not None or not movers else getattr(
        policy, "set_obstacles", None)
    return move_obstacle, set_obstacles


def moving_bodies(world: World, config: LoopConfig) -> list[tuple[int, int, PathWalker]]:
    """The moving obstacles of ``config`` as (obstacle index, mocap index, walker)."""
    movers = []
    for index, walker in config.moving:
        mocap = world.obstacle_mocap[index]
        if mocap < 0:
            raise ValueError(f"obstacle {index} moves but is not a mocap body of the world")
        movers.append((index, mocap, walker))
    return movers


def fine_margin_m(world: World, movers: list[tuple[int, int, PathWalker]],
                  ctrl_dt_s: float) -> float:
    """The clearance below which the physics is stepped one step at a time, so that no contact
    goes unseen: the footprint circle holds the robot, and robot and obstacle close in by at
    most this in a tick (plus 5 mm)."""
    h = world.handles
    closing_mps = h.max_wheel_radps * h.wheel_radius_m + max(
        (w.max_speed_mps for _, _, w in movers), default=0.0)
    return closing_mps * ctrl_dt_s + 0.005


def _warning_failure(data: mujoco.MjData) -> dict:
    kinds = [
        mujoco.mjtWarning(i).name for i, n in enumerate(data.warning.number) if n
    ]
    return {"code": "physics_warning", "text": "MuJoCo warned: " + ", ".join(kinds)}
