"""The compiled closed loop: :func:`apf_mj.sim.run_loop`, in C.

:func:`run_compiled` runs the same closed loop as the interpreted :func:`apf_mj.sim.run_loop`
(sensors, Eq. 9 odometry, the controller, Eq. 7, the servo, ground-truth metrics, the trace,
moving obstacles, contact detection, the end conditions) in the extension module
``apf_mj._cloop``, which calls MuJoCo's ``mj_step`` directly. A run costs little more than its
physics steps, and its results are **bit for bit** those of the interpreted loop: every
operation is the C form of the Python one, in the same order (the module's notes), and tests
compare every trace array, event and measure exactly.

The policies :func:`apf_mj.runner.make_policy` builds (a
:class:`~apf_mj.runner.ControllerPolicy` around an
:class:`~apf_mj.controllers.ApfForceController` or
:class:`~apf_mj.controllers.DistanceVectorController`, on a route of waypoints or not) run
wholly in C while their field has fewer than :data:`~apf_mj.fields.VECTORISE_MIN_OBSTACLES`
obstacles, and so does :class:`~apf_mj.sim.ConstantWheelPolicy` (``apf-mj drive``). Any other
policy, and a built-in one whose field sums with numpy, is called from the compiled loop every
tick exactly as the interpreted loop calls it (and told of moving obstacles the same way), so
only its own Python costs. :func:`policy_kind` says which. A tick hook (``on_tick``, the live
viewer's) needs the interpreted loop. :func:`status` says whether the compiled loop is usable
here, and if not, why: the extension is optional (it needs a C compiler when the package is
built), it must have been built against the running MuJoCo's headers, and its arithmetic must
match the interpreter's on this machine (checked once per process). ``APF_MJ_COMPILED=0`` in
the environment turns it off (every run interpreted, for comparison or to rule it out).
"""

from __future__ import annotations

import ctypes
import glob
import math
import os
import time
from functools import lru_cache
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.random import PCG64, Generator

from apf_mj.controllers import (
    _ESCAPE_ENDED_EVENTS,
    _GOAL_EVENTS,
    _STALL_EVENTS,
    MODE_ARRIVED,
    MODE_DRIVE,
    MODE_ESCAPE,
    ApfForceController,
    DistanceVectorController,
    RouteController,
    waypoint_event,
)
from apf_mj.fields import VECTORISE_MIN_OBSTACLES
from apf_mj.metrics import ClearanceMeter, ContactMonitor
from apf_mj.scene import World
from apf_mj.sensors import COUNTS_PER_REV, Gyro, encoder_counts

if TYPE_CHECKING:  # apf_mj.sim imports this module
    from apf_mj.sim import LoopConfig, LoopResult, Policy

__all__ = ["ENV_SWITCH", "status", "available", "policy_kind", "run_compiled", "replay"]

_MODE_CODE = {MODE_DRIVE: 1, MODE_ESCAPE: 2, MODE_ARRIVED: 3}
_MODE_NAME = {code: name for name, code in _MODE_CODE.items()}
_PATH_MODE = {"stop": 0, "loop": 1, "reverse": 2}
#: Rows the trace arrays are made for at first; they double when full.
_FIRST_ROWS = 4096


#: Set to ``0`` in the environment (before the process starts) to run every loop interpreted.
ENV_SWITCH = "APF_MJ_COMPILED"


@lru_cache(maxsize=1)
def _library():
    """The extension module and MuJoCo's ``mj_step`` address, or the reason there are none."""
    if os.environ.get(ENV_SWITCH, "").strip() == "0":
        return None, 0, f"turned off by {ENV_SWITCH}=0"
    try:
        from apf_mj import _cloop
    except ImportError as exc:
        return None, 0, f"the extension apf_mj._cloop is not built ({exc})"
    if _cloop.MJ_VERSION_HEADER != mujoco.mj_version():
        return None, 0, (f"apf_mj._cloop was built for MuJoCo {_cloop.MJ_VERSION_HEADER}, "
                         f"this is {mujoco.mj_version()} (reinstall apf-mj to rebuild it)")
    folder = os.path.dirname(mujoco.__file__)
    names = sorted(glob.glob(os.path.join(folder, "libmujoco.so*"))
                   + glob.glob(os.path.join(folder, "libmujoco*.dylib"))
                   + glob.glob(os.path.join(folder, "mujoco.dll")))
    if not names:
        return None, 0, f"MuJoCo's shared library was not found in {folder}"
    try:
        lib = ctypes.CDLL(names[0])
        address = ctypes.cast(lib.mj_step, ctypes.c_void_p).value
    except (OSError, AttributeError) as exc:
        return None, 0, f"mj_step could not be found in {names[0]} ({exc})"
    if not _arithmetic_matches(_cloop):
        return None, 0, ("the compiled arithmetic differs from the interpreter's on this "
                         "machine (hypot, remainder, atan2)")
    return _cloop, address, None


def _arithmetic_matches(module) -> bool:
    """The compiled ``math.hypot``, ``math.remainder``, ``math.atan2`` and the numpy ``hypot``
    the clearance uses, against the interpreter's on a fixed probe of arguments."""
    rng = Generator(PCG64(20261213))
    n = 4000
    scales = 10.0 ** rng.integers(-6, 4, n)
    a = np.concatenate([rng.standard_normal(n) * scales, [0.0, -0.0, 1.0, -1.0, 3.0, 1e-310],
                        [math.pi, -math.pi, 2 * math.pi, 7.5 * math.pi]])
    b = np.concatenate([rng.standard_normal(n) * scales[::-1], [0.0, 0.0, -0.0, 0.0, 4.0, 2e-310],
                        [1.0, -1.0, 0.0, 1.0]])
    a = np.ascontiguousarray(a)
    b = np.ascontiguousarray(b)
    out = np.empty((a.size, 5))
    module.probe_math(a, b, out)
    tau = 2.0 * math.pi
    for i, (x, y) in enumerate(zip(a.tolist(), b.tolist(), strict=True)):
        wrapped = math.remainder(x, tau)
        expected = (math.hypot(x, y), math.remainder(x, tau), math.atan2(x, y),
                    math.pi if wrapped == -math.pi else wrapped)
        got = (out[i, 0], out[i, 1], out[i, 2], out[i, 4])
        if any(g != e and not (math.isnan(g) and math.isnan(e))
               for g, e in zip(got, expected, strict=True)):
            return False
    return bool(np.array_equal(out[:, 3], np.hypot(a, b)))


def status() -> str | None:
    """``None`` when the compiled loop can run here, else why not (one line)."""
    return _library()[2]


def available() -> bool:
    """True when the compiled loop can run here (:func:`status` is ``None``)."""
    return _library()[2] is None


def replay(model: mujoco.MjModel, data: mujoco.MjData, ctrl_radps: np.ndarray, left: int,
           right: int, substeps: int) -> None:
    """Raw stepping without the interpreter, for the benchmarks: for each row ``(left, right)``
    of ``ctrl_radps`` set the two actuators and step ``substeps`` times, in C."""
    module, step_address, why = _library()
    if module is None:
        raise RuntimeError(f"the compiled loop is not available: {why}")
    module.replay(model._address, data._address, step_address,
                  np.ascontiguousarray(ctrl_radps, dtype=np.float64), left, right, substeps)


def _controller_of(world: World, policy: Policy) -> tuple:
    """``(kind, controller, route)``: ``"apf"``/``"dv"`` for a built-in controller whose field
    the compiled loop sums itself, ``"constant"``, or ``"python"`` (the policy is called)."""
    from apf_mj.runner import ControllerPolicy
    from apf_mj.sim import ConstantWheelPolicy

    if type(policy) is ConstantWheelPolicy:
        return "constant", None, None
    if type(policy) is not ControllerPolicy:
        return "python", None, None
    controller = policy.controller
    route = None
    if type(controller) is RouteController:
        route = controller
        controller = controller.inner
    kind = {ApfForceController: "apf", DistanceVectorController: "dv"}.get(type(controller))
    if kind is None:
        return "python", None, None
    n = controller._obstacles.n
    if n >= VECTORISE_MIN_OBSTACLES or n != len(world.obstacle_geoms):
        return "python", None, None
    return kind, controller, route


def policy_kind(world: World, policy: Policy) -> str:
    """How the compiled loop runs ``policy`` in ``world``: ``"apf_force"`` or
    ``"distance_vector"`` (a built-in controller, its field summed in C), ``"constant"``
    (:class:`~apf_mj.sim.ConstantWheelPolicy`), or ``"python"`` (any other policy, and a
    built-in one whose field sums with numpy: the policy is called every tick)."""
    names = {"apf": "apf_force", "dv": "distance_vector"}
    kind = _controller_of(world, policy)[0]
    return names.get(kind, kind)


def run_compiled(world: World, config: LoopConfig, policy: Policy,
                 data: mujoco.MjData | None = None) -> LoopResult:
    """:func:`apf_mj.sim.run_loop`, compiled: the same :class:`~apf_mj.sim.LoopResult`, bit for
    bit (see :func:`policy_kind` for how ``policy`` is run)."""
    from apf_mj.sim import (
        TRACE_COLUMNS,
        LoopResult,
        Trace,
        _warning_failure,
        fine_margin_m,
        loop_measures,
        moving_bodies,
        obstacle_listeners,
        start_run,
    )

    module, step_address, why = _library()
    if module is None:
        raise RuntimeError(f"the compiled loop is not available: {why}")
    kind, controller, route = _controller_of(world, policy)
    wall_start = time.perf_counter()
    model = world.model
    h = world.handles
    data = start_run(world, config, policy, data)

    nsub = config.substeps
    ctrl_dt = nsub * config.physics_dt_s
    n_ticks = int(math.floor(config.duration_s / ctrl_dt + 1e-9))
    rows_max = n_ticks + 1
    capacity = min(rows_max, _FIRST_ROWS)  # grown as the run goes on (long runs end early)

    # the gyro as run_loop reads it: the first reading here, the noise of the others ahead
    gyro = Gyro(config.gyro_noise_std_radps, config.gyro_bias_radps,
                Generator(PCG64(config.seed)))
    rate0 = gyro.read(float(data.sensordata[h.gyro_adr + 2]))
    noise = gyro.noise_ahead(max(1, n_ticks))

    bits = config.encoder_bits
    off_l, off_r = config.encoder_offset_counts
    qpos = data.qpos
    movers = moving_bodies(world, config)
    path_x: list[float] = []
    path_y: list[float] = []
    path_cum: list[float] = []
    starts: list[int] = []
    lengths: list[int] = []
    for _, _, walker in movers:
        starts.append(len(path_x))
        lengths.append(len(walker._xs))
        path_x += walker._xs
        path_y += walker._ys
        path_cum += walker._cum

    clearance = ClearanceMeter(h.footprint_radius_m, world.obstacle_xy, world.obstacle_radius_m)
    monitor = ContactMonitor(model, h.robot_geoms, world.obstacle_geoms)
    n_obstacle_geoms = len(world.obstacle_geoms)
    gx_t, gy_t = config.goal_xy if config.goal_xy is not None else (math.nan, math.nan)

    def f64(values) -> np.ndarray:
        return np.ascontiguousarray(np.asarray(values, dtype=np.float64).reshape(-1))

    def i64(values) -> np.ndarray:
        return np.ascontiguousarray(np.asarray(values, dtype=np.int64).reshape(-1))

    empty = np.zeros(0)
    c: dict = {
        "model": model, "data": data,
        "model_address": model._address, "data_address": data._address,
        "mj_step_address": step_address,
        "nq": model.nq, "nmocap": model.nmocap, "ngeom": model.ngeom,
        "qa": h.qpos_adr, "lq": h.left_qpos, "rq": h.right_qpos, "ld": h.left_dof,
        "rd": h.right_dof, "la": h.left_actuator, "ra": h.right_actuator,
        "nsub": nsub, "n_ticks": n_ticks, "ctrl_dt": ctrl_dt, "dt_phys": config.physics_dt_s,
        "off_l": off_l, "off_r": off_r, "half_reg": 1 << (bits - 1), "full_reg": 1 << bits,
        "last_l": encoder_counts(qpos[h.left_qpos], bits, off_l),
        "last_r": encoder_counts(qpos[h.right_qpos], bits, off_r),
        "per_rad": COUNTS_PER_REV / (2.0 * math.pi),
        "metres_per_count": 2.0 * math.pi * h.wheel_radius_m / COUNTS_PER_REV,
        "separation": h.wheel_separation_m, "use_gyro": config.heading_source == "gyro",
        "bias": gyro.bias_radps, "noiseless": gyro.noise_std_radps == 0.0,
        "noise": f64(noise), "noise_index": 0,
        "odom": tuple(float(v) for v in config.start), "rate0": rate0,
        "unit_radps": h.servo.unit_radps, "unit_rpm": h.servo.unit_rpm,
        "limit_units": h.servo.limit_units,
        "wheel_r": 1.0, "half_b": 1.0, "max_wheel": math.inf,
        "const_left": 0.0, "const_right": 0.0,
        "goal": (0.0, 0.0), "final_goal": (0.0, 0.0), "stop_radius": 0.0, "active_stop": 0.0,
        "mode": 0, "ocx": empty, "ocy": empty, "oro": empty,
        "k_att": 0.0, "k_rep": 0.0, "safe": 1.0, "max_speed": 0.0, "speed_gain": 0.0,
        "heading_gain": 0.0, "max_yaw": 0.0, "stall_progress": 0.0, "escape_progress": 0.0,
        "escape_timeout": 0.0, "stall_to_progress": 0.0, "history": np.zeros(1),
        "history_len": 1, "head": 0, "count": 0, "escape_t0": 0.0, "escape_dg0": 0.0,
        "v_max": 0.0, "omega_max": 0.0, "k_r": 1.0, "eta": 0.0, "rho0": 1.0, "cp_offset": 0.0,
        "routed": route is not None, "wpx": empty, "wpy": empty, "wptol": empty,
        "wp_index": 0,
        "trace_goal": (gx_t, gy_t), "footprint": float(h.footprint_radius_m),
        "foot_off": float(h.footprint_offset_m),
        "fine_margin": fine_margin_m(world, movers, ctrl_dt),
        "kx": f64(world.obstacle_xy[:, 0]), "ky": f64(world.obstacle_xy[:, 1]),
        "kr": f64(world.obstacle_radius_m), "clear_vector": bool(clearance._vector),
        "robot_geom": np.ascontiguousarray(monitor._robot, dtype=np.uint8),
        "obstacle_of_geom": i64(monitor._obstacle_index),
        "touching": np.zeros(n_obstacle_geoms, dtype=np.uint8),
        "touching_now": np.zeros(n_obstacle_geoms, dtype=np.uint8),
        "last_contact": np.full(n_obstacle_geoms, -np.inf),
        "separation_s": monitor._separation_s,
        "mv_index": i64([m[0] for m in movers]), "mv_mocap": i64([m[1] for m in movers]),
        "mv_start": i64(starts), "mv_count": i64(lengths),
        "mv_mode": i64([_PATH_MODE[m[2].mode] for m in movers]),
        "mv_speed": f64([m[2].speed_mps for m in movers]),
        "mv_t0": f64([m[2].start_time_s for m in movers]),
        "mv_length": f64([m[2].length_m for m in movers]),
        "path_x": f64(path_x), "path_y": f64(path_y), "path_cum": f64(path_cum),
        "settle_s": float(config.settle_s), "stuck_after": float(config.stuck_timeout_s),
        "start_x": float(config.start[0]), "start_y": float(config.start[1]),
        "trace": np.zeros((capacity, len(TRACE_COLUMNS))),
        "qpos_out": np.zeros((capacity, model.nq)),
        "mocap_out": np.zeros((capacity, 3 * model.nmocap)),
    }
    if kind == "python":
        # the policy itself is called every tick, and told of the movers as run_loop tells it
        move_obstacle, set_obstacles = obstacle_listeners(policy, movers)
        c.update(kind=3, policy=policy, move_obstacle=move_obstacle,
                 set_obstacles=set_obstacles, obstacles_now=world.obstacle_xy.copy())
    elif kind == "constant":
        c.update(kind=2, const_left=float(policy.left_radps),
                 const_right=float(policy.right_radps), wheel_r=float(policy.wheel_radius_m),
                 half_b=float(policy.half_track_m))
    else:
        obstacles = controller._obstacles
        c.update(
            wheel_r=policy._r, half_b=policy._b, max_wheel=policy._max,
            goal=(controller._gx, controller._gy), stop_radius=controller._stop_radius,
            active_stop=controller._active_stop_radius, mode=_MODE_CODE[controller._mode],
            ocx=f64(obstacles._cxs), ocy=f64(obstacles._cys), oro=f64(obstacles._ros),
        )
        if route is not None:
            c.update(final_goal=route._goal, wpx=f64([p[0] for p in route._points]),
                     wpy=f64([p[1] for p in route._points]), wptol=f64(route._tolerances),
                     wp_index=route._index)
        if kind == "apf":
            c.update(
                kind=0, k_att=controller._k_att, k_rep=obstacles.k_rep,
                safe=obstacles.safe_distance_m, max_speed=controller._max_speed,
                speed_gain=controller._speed_gain, heading_gain=controller._heading_gain,
                max_yaw=controller._max_yaw, stall_progress=controller._stall_progress,
                escape_progress=controller._escape_progress,
                escape_timeout=controller._escape_timeout,
                stall_to_progress=controller._stall_speed_to_progress,
                history=f64(controller._history), history_len=controller._history_len,
                head=controller._head, count=controller._count,
                escape_t0=controller._escape_t0, escape_dg0=controller._escape_dg0,
            )
        else:
            c.update(kind=1, v_max=controller._v_max, omega_max=controller._omega_max,
                     k_r=controller._k_r, eta=obstacles.eta, rho0=obstacles.influence_m,
                     cp_offset=controller._d)
    loop = module.ClosedLoop(c)

    failure: dict | None = None
    try:
        code = loop.run()
        while code == module.STATUS_FULL:
            capacity = min(rows_max, 2 * capacity)
            for key in ("trace", "qpos_out", "mocap_out"):
                grown = np.zeros((capacity, c[key].shape[1]))
                grown[:loop.row] = c[key][:loop.row]
                c[key] = grown
            loop.grow(c["trace"], c["qpos_out"], c["mocap_out"])
            code = loop.run()
    except KeyboardInterrupt:
        code = None
        failure = {"code": "interrupted", "text": "the run was interrupted (Ctrl-C or SIGTERM)"}
    if code == module.STATUS_LEFT_FLOOR:
        failure = {"code": "left_floor", "text": "the robot left the floor (or diverged)"}
    elif code == module.STATUS_STUCK:
        failure = {"code": "stuck", "text": f"the robot has not moved 1 cm in "
                   f"{config.stuck_timeout_s:g} s (at {loop.stuck_x:.3f}, {loop.stuck_y:.3f}), "
                   "short of its goal"}
    elif code == module.STATUS_WARNING:
        failure = _warning_failure(data)
    elif code == module.STATUS_NAN_ANGLE:
        raise ValueError("cannot convert float NaN to integer")
    if failure is None and data.warning.number.any():
        failure = _warning_failure(data)
    if controller is not None:
        _write_back(loop, controller, route, c)

    rows = loop.row
    events = [(t, _event_text(code_, arg)) for t, code_, arg in loop.events]
    # copies: a run that ended early leaves most of the arrays unused
    table = c["trace"][:rows].copy()
    qpos_table = c["qpos_out"][:rows].copy()
    mocap_table = c["mocap_out"][:rows].reshape(rows, model.nmocap, 3).copy() if model.nmocap \
        else np.empty((rows, 0, 3))
    trace = Trace(table, _split_events(events), qpos_table, mocap_table)
    monitor.collisions = loop.collisions
    monitor.first_collision_time_s = None if math.isnan(loop.first_collision_s) \
        else loop.first_collision_s
    arrived_at = None if math.isnan(loop.arrived_at) else loop.arrived_at
    wall = time.perf_counter() - wall_start
    measures = loop_measures(world, data, trace, (loop.odom_x, loop.odom_y, loop.odom_heading),
                             loop.min_clear, monitor, arrived_at, failure, wall)
    return LoopResult(trace, measures)


def _event_text(code: int, arg: int) -> tuple[str, ...]:
    from apf_mj import _cloop

    if code == _cloop.EVENT_STALL:
        return _STALL_EVENTS
    if code == _cloop.EVENT_ESCAPE_ENDED:
        return _ESCAPE_ENDED_EVENTS
    if code == _cloop.EVENT_GOAL:
        return _GOAL_EVENTS
    if code == _cloop.EVENT_WAYPOINT:
        return (waypoint_event(arg),)
    if code == _cloop.EVENT_TEXT:
        return (arg,)
    return ("collision",)


def _split_events(events: list[tuple[float, tuple[str, ...]]]) -> list[tuple[float, str]]:
    return [(float(t), text) for t, texts in events for text in texts]


def _write_back(loop, controller, route, c: dict) -> None:
    """Leave the Python controller as the interpreted loop would: its goal, mode, stall
    history and obstacles' centres, and the route's target."""
    controller._gx, controller._gy = loop.gx, loop.gy
    controller._goal = (loop.gx, loop.gy)
    controller._active_stop_radius = loop.active_stop
    controller._mode = _MODE_NAME[loop.mode]
    obstacles = controller._obstacles
    for i, (x, y) in enumerate(zip(c["ocx"].tolist(), c["ocy"].tolist(), strict=True)):
        if obstacles._cxs[i] != x or obstacles._cys[i] != y:
            obstacles.move(i, x, y)
    if isinstance(controller, ApfForceController):
        controller._history[:] = c["history"].tolist()
        controller._head, controller._count = loop.head, loop.count
        controller._escape_t0, controller._escape_dg0 = loop.escape_t0, loop.escape_dg0
    if route is not None:
        route._index = loop.wp_index
