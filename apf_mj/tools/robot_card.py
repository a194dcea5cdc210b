"""A robot's calibration card: what the testbed reads from its model, and three open-loop drives
held to the closed form (``apf-mj robot check ROBOT``, ``docs/robots.md``).

:func:`robot_card` reads the robot as the testbed does (:class:`~apf_mj.sim.robot.RobotHandles`,
:func:`~apf_mj.sim.simulation.robot_info`) and drives it through the real loop with fixed wheel
speeds (:func:`apf_mj.tools.drive.drive`), three times:

- **straight**: both wheels at ``w``; the distance the base covers against ``v t``, ``v = w r``;
- **spin**: the wheels at ``-w`` and ``w``; the yaw rate against ``(w_r - w_l) r / track``;
- **circle**: the wheels at ``w / 2`` and ``w``; the radius of the circle through the base's path
  (least squares) against Eq. 7's ``R = (track / 2) (w_r + w_l) / (w_r - w_l)``.

``w`` is ``speed_fraction`` of the top wheel speed, rounded to whole units of the servo's
velocity register, so that the speeds the servo is given are the speeds of the closed form.
Each figure is measured on the true pose over the drive's last ``duration_s - settle_s``
seconds (the first ``settle_s`` are the servos' spin-up and a castor's swivel), and passes where
its relative error ``(measured - expected) / expected`` is within ``tolerance`` (1 %). Each
drive also gives the wheels' mean speeds over that window (their joints' angles), so that a miss
can be told apart: wheels slower than commanded is the motor's loop under load, wheels at their
command with the base behind them is slip.

The spin also measures the **effective track**, ``(w_r - w_l) r / yaw rate``: for a
differential drive the wheels' spacing (within the spin's error). A skid-steer's lateral slip
makes it wider than the spacing, and its Eq. 7 is written with the effective track
(:func:`eq7_track_m`). For a **skid-steer** (:data:`SKID_STEER`, a robot with chained wheels,
``docs/robots.md``) the tyres' scrub loads the motors whenever it turns, so its spin and circle
are held to the closed form of the wheel speeds it measured (their joints' angles over the
window), not of their command: the spin's yaw rate against ``(w_r - w_l) r / B_eff`` with the
effective track its file states (``effective_track_m``), the circle's radius against Eq. 7 with
the effective track the spin measured.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from apf_mj.errors import UsageError
from apf_mj.sim import names
from apf_mj.sim.actuators import RPM_TO_RADPS, servo_parameters
from apf_mj.sim.robots import RobotModel, resolve_robot
from apf_mj.sim.scene import World, build_world
from apf_mj.sim.simulation import robot_info
from apf_mj.tools.drive import drive

__all__ = ["TOLERANCE", "SPEED_FRACTION", "DURATION_S", "SETTLE_S", "DIFFERENTIAL", "SKID_STEER",
           "DriveCheck", "MotorReading", "SensorReading", "RobotCard", "eq7_track_m",
           "fit_circle_radius_m", "robot_card"]

#: The relative error a drive may have against its closed form (1 %).
TOLERANCE: float = 0.01
#: The drives' wheel speed, as a fraction of the top wheel speed.
SPEED_FRACTION: float = 0.25
#: How long each drive runs (simulated s).
DURATION_S: float = 2.0
#: How long each drive runs before it is measured (s): the servos' spin-up, a castor's swivel.
SETTLE_S: float = 0.5
#: :attr:`RobotCard.kinematics` of a robot with one driven wheel per side.
DIFFERENTIAL: str = "differential"
#: :attr:`RobotCard.kinematics` of a robot with a group of chained wheels per side.
SKID_STEER: str = "skid-steer"

_FILTERS = (int(mujoco.mjtDyn.mjDYN_FILTER), int(mujoco.mjtDyn.mjDYN_FILTEREXACT))


@dataclass(frozen=True)
class DriveCheck:
    """One open-loop drive held to its closed form."""

    name: str
    """``"straight"``, ``"spin"`` or ``"circle"``."""
    quantity: str
    """What is measured, with its unit: ``"distance_m"``, ``"yaw_rate_radps"``, ``"radius_m"``."""
    measured: float
    expected: float
    """The closed form's figure from the commanded wheel speeds and the model's radius and
    track."""
    error: float
    """``(measured - expected) / expected`` (signed; a fraction, 0.01 is 1 %)."""
    passed: bool
    """``|error| <= tolerance`` and the drive ran to its end."""
    command_rpm: tuple[float, float]
    """The wheel speeds the servos were given (left, right; rev/min, on the register's units)."""
    wheel_rpm: tuple[float, float]
    """The wheels' mean speeds over the measured window (left, right; rev/min)."""
    wheel_error: float
    """The wheels' largest relative miss of their command over the window: near 0 where the
    motors hold their speeds (a drive that misses then slips, or the radius or track read are
    not the ones it rolls on), larger where the motor's loop gives way under load."""
    failure: str | None = None
    """Why the drive ended early (the run's failure text), None where it ran its course."""


@dataclass(frozen=True)
class MotorReading:
    """The wheels' motor as the testbed reads it (the left actuator's; both are alike)."""

    name: str | None
    """Its name where the robot's handles have one (None: the model's actuator, unnamed)."""
    velocity_unit_rpm: float
    """The Goal Velocity register's unit (rev/min per unit)."""
    velocity_limit_units: int
    """The Velocity Limit (units)."""
    velocity_limit_rpm: float
    stall_torque_nm: float
    """The actuator's force range (the torque envelope at zero speed, N m)."""
    no_load_rpm: float | None
    """Stall torque over the joint's damping (None without either)."""
    time_constant_s: float | None
    """The command filter's time constant (the servo's own loop; None without a filter)."""
    velocity_gain_nms: float
    """The proportional velocity loop's gain (N m s/rad)."""
    top_wheel_rpm: float
    """The fastest a wheel is driven: the Velocity Limit or the no-load speed, the lower."""


@dataclass(frozen=True)
class SensorReading:
    """The sensors and sites the testbed reads."""

    gyro: bool
    lidar: bool
    lidar_mount: tuple[float, float, float]
    """The lidar site's (x m, y m, yaw rad) in the base frame (zeros without one)."""
    lidar_height_m: float
    control_point: bool
    control_point_offset_m: float
    """Paper A's d: the ``control_point`` site's x ahead of the axle (0 without one)."""


@dataclass(frozen=True)
class RobotCard:
    """What the testbed reads from a robot, and its drives against the closed form."""

    robot: str
    """The robot's name (a file's absolute path)."""
    file: str
    """Its MJCF file (absolute path)."""
    source: str
    """``"built-in"``, ``"registered"``, ``"entry point <dist>"`` or ``"file"``."""
    kinematics: str
    """:data:`DIFFERENTIAL` or :data:`SKID_STEER`."""
    wheel_radius_m: float
    track_m: float
    """The distance between the tyres' mid-planes (twice ``half_track_m``)."""
    effective_track_m: float | None
    """The track the spin implies (None where the spin did not turn): from the commanded wheel
    speeds for a differential drive, from the measured ones for a skid-steer."""
    footprint_radius_m: float
    footprint_offset_m: float
    """How far ahead of the axle the footprint circle is centred."""
    footprint_half_length_m: float
    footprint_half_width_m: float
    """The footprint rectangle's half sizes (centred where the circle is)."""
    top_speed_mps: float
    top_yaw_rate_radps: float
    mass_kg: float
    """The base's subtree mass: every body of the robot, from the model's inertials."""
    motor: MotorReading
    sensors: SensorReading
    drives: tuple[DriveCheck, ...]
    tolerance: float
    settings: dict = field(default_factory=dict)
    """How the drives ran: ``speed_fraction``, ``duration_s``, ``settle_s``, ``friction``,
    ``physics_dt_s``, ``ctrl_dt_s``."""

    @property
    def passed(self) -> bool:
        """Every drive within the tolerance."""
        return all(d.passed for d in self.drives)

    def to_dict(self) -> dict:
        """The card as JSON-ready data (``apf-mj robot check --json``): tuples as lists, a
        figure that is not finite (a drive that did not move) as None."""
        data = _json_ready(asdict(self))
        data["passed"] = self.passed
        return data


def _json_ready(value):
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def eq7_track_m(kinematics: str, track_m: float, effective_track_m: float | None) -> float:
    """The track Eq. 7's closed form is written with: a differential drive's wheel spacing, a
    skid-steer's effective track its spin measured (its lateral slip makes it wider than the
    wheels' spacing)."""
    if kinematics == DIFFERENTIAL:
        return track_m
    if kinematics == SKID_STEER:
        if effective_track_m is None:
            raise ValueError("a skid-steer's Eq. 7 needs the effective track its spin measured; "
                             "the spin did not turn")
        return effective_track_m
    raise ValueError(f"kinematics {kinematics!r}: expected {DIFFERENTIAL!r} or {SKID_STEER!r}")


def fit_circle_radius_m(x: np.ndarray, y: np.ndarray) -> float:
    """Radius of the least-squares circle through the points (an algebraic fit); NaN for
    fewer than three points or points that hold no circle (a robot that did not move)."""
    if len(x) < 3:
        return math.nan
    a = np.c_[2.0 * x, 2.0 * y, np.ones_like(x)]
    cx, cy, c = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    square = float(c + cx**2 + cy**2)
    return math.sqrt(square) if math.isfinite(square) and square > 0.0 else math.nan


def _check(tolerance: float, speed_fraction: float, duration_s: float, settle_s: float,
           friction: float) -> None:
    def finite(value: float) -> bool:
        return isinstance(value, (int, float)) and math.isfinite(value)

    if not (finite(tolerance) and 0.0 < tolerance < 1.0):
        raise UsageError.about("tolerance", "expected a fraction in (0, 1) (0.01 is 1 %), got "
                               "{got!r}", got=tolerance)
    if not (finite(speed_fraction) and 0.0 < speed_fraction <= 1.0):
        raise UsageError.about("speed_fraction", "expected a fraction in (0, 1] of the top "
                               "wheel speed, got {got!r}", got=speed_fraction)
    if not (finite(settle_s) and settle_s >= 0.0):
        raise UsageError.about("settle_s", "expected a number >= 0, got {got!r}",
                               got=settle_s)
    if not (finite(duration_s) and settle_s + 0.1 <= duration_s <= 600.0):
        raise UsageError.about("duration_s", "expected a number of seconds in [{settle_s} + 0.1, "
                               "600], got {got!r}", got=duration_s)
    if not (finite(friction) and 0.0 < friction <= 5.0):
        raise UsageError.about("friction", "expected a number in (0, 5], got {got!r}",
                               got=friction)


def _motor(world: World) -> MotorReading:
    h = world.handles
    p = servo_parameters(world.model, h.left_actuator)
    filtered = int(world.model.actuator_dyntype[h.left_actuator]) in _FILTERS
    no_load = (p.no_load_speed_radps / RPM_TO_RADPS
               if p.back_emf_damping_nms > 0 and p.stall_torque_nm > 0 else None)
    return MotorReading(
        # the motors' registry (issue 22, item 2) gives RobotHandles a motor_name
        name=getattr(h, "motor_name", None),
        velocity_unit_rpm=h.servo.unit_rpm,
        velocity_limit_units=h.servo.limit_units,
        velocity_limit_rpm=h.servo.limit_units * h.servo.unit_rpm,
        stall_torque_nm=p.stall_torque_nm,
        no_load_rpm=no_load,
        time_constant_s=p.time_constant_s if filtered else None,
        velocity_gain_nms=p.velocity_gain_nms,
        top_wheel_rpm=h.top_wheel_radps / RPM_TO_RADPS,
    )


def _sensors(world: World) -> SensorReading:
    h = world.handles
    point = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_SITE,
                              h.prefix + names.CONTROL_POINT_SITE) >= 0
    return SensorReading(
        gyro=True,  # the contract's: a robot without one is refused before
        lidar=h.lidar_site >= 0,
        lidar_mount=tuple(float(v) for v in h.lidar_mount),  # type: ignore[arg-type]
        lidar_height_m=h.lidar_height_m,
        control_point=point,
        control_point_offset_m=h.control_point_offset_m,
    )


@dataclass(frozen=True)
class _Window:
    """One drive's truth over its measured window."""

    dt_s: float
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    wheel_rpm: tuple[float, float]
    command_rpm: tuple[float, float]
    failure: str | None


def _drive(model: RobotModel, world: World, left_units: int, right_units: int,
           duration_s: float, settle_s: float, friction: float, physics_dt_s: float,
           ctrl_dt_s: float) -> _Window:
    h = world.handles
    unit = h.servo.unit_rpm
    result = drive(model, left_units * unit, right_units * unit, duration_s, friction=friction,
                   physics_dt_s=physics_dt_s, ctrl_dt_s=ctrl_dt_s)
    tr = result.loop.trace
    t = tr["t_s"]
    start = int(np.searchsorted(t, settle_s - 1e-9))
    start = min(start, max(len(t) - 2, 0))
    window = slice(start, len(t))
    dt = float(t[-1] - t[start]) if len(t) > 1 else 0.0
    qpos = tr.qpos
    if dt > 0 and qpos is not None:
        wheel = tuple(float((qpos[-1, q] - qpos[start, q]) / dt / RPM_TO_RADPS)
                      for q in (h.left_qpos, h.right_qpos))
    else:
        wheel = (0.0, 0.0)
    failure = result.summary["failure"]
    return _Window(dt, tr["x_m"][window], tr["y_m"][window],
                   np.unwrap(tr["heading_rad"])[window], wheel,  # type: ignore[arg-type]
                   tuple(result.summary["commanded_rpm"]),  # type: ignore[arg-type]
                   None if not failure else str(failure.get("text") or failure.get("code")))


def _check_line(name: str, quantity: str, measured: float, expected: float, tolerance: float,
                window: _Window) -> DriveCheck:
    error = (measured - expected) / expected if expected != 0 else math.inf
    if not math.isfinite(measured):
        error = math.inf
    passed = window.failure is None and abs(error) <= tolerance
    wheel_error = max(abs(got - asked) / abs(asked)
                      for got, asked in zip(window.wheel_rpm, window.command_rpm, strict=True))
    return DriveCheck(name, quantity, float(measured), float(expected), float(error), passed,
                      window.command_rpm, window.wheel_rpm, float(wheel_error), window.failure)


def robot_card(
    robot: str | os.PathLike[str] | RobotModel,
    tolerance: float = TOLERANCE,
    speed_fraction: float = SPEED_FRACTION,
    duration_s: float = DURATION_S,
    settle_s: float = SETTLE_S,
    friction: float = 1.0,
    physics_dt_s: float = 0.005,
    ctrl_dt_s: float = 0.02,
) -> RobotCard:
    """The calibration card of ``robot`` (a name, an MJCF file relative to the current folder,
    or a resolved model): what the testbed reads from it, and the straight, spin and circle
    drives against the closed form (the module's docstring says how each is measured).

    A robot file is held to the contract first: a :class:`~apf_mj.errors.RobotModelError` (one
    line naming the element) where it breaks it; a bad argument is a
    :class:`~apf_mj.errors.UsageError` naming it. ``friction`` is the floor's (the tyres'
    sliding friction, as ``floor.friction``)."""
    _check(tolerance, speed_fraction, duration_s, settle_s, friction)
    model = resolve_robot(robot)
    world = build_world(model)  # a file's fault: one line, before anything runs
    h = world.handles
    info = robot_info(world)
    r, track = h.wheel_radius_m, h.wheel_separation_m
    unit_radps = h.servo.unit_radps
    fast = max(1, round(speed_fraction * h.top_wheel_radps / unit_radps))
    slow = max(1, round(fast / 2))
    run = {"duration_s": duration_s, "settle_s": settle_s, "friction": friction,
           "physics_dt_s": physics_dt_s, "ctrl_dt_s": ctrl_dt_s}
    w = fast * unit_radps

    straight = _drive(model, world, fast, fast, **run)
    distance = float(math.hypot(straight.x_m[-1] - straight.x_m[0],
                                straight.y_m[-1] - straight.y_m[0]))
    spin = _drive(model, world, -fast, fast, **run)
    turned = float(spin.heading_rad[-1] - spin.heading_rad[0])
    yaw_rate = turned / spin.dt_s if spin.dt_s > 0 else 0.0
    circle = _drive(model, world, slow, fast, **run)
    radius = fit_circle_radius_m(circle.x_m, circle.y_m)

    kinematics = SKID_STEER if h.skid_steer else DIFFERENTIAL
    ws = slow * unit_radps
    # a skid-steer's closed form: the wheel speeds measured (the scrub loads the motors)
    spin_l, spin_r, circle_l, circle_r = (-w, w, ws, w) if kinematics == DIFFERENTIAL else (
        *(v * RPM_TO_RADPS for v in spin.wheel_rpm), *(v * RPM_TO_RADPS for v in circle.wheel_rpm))
    spin_track = track if kinematics == DIFFERENTIAL else h.effective_track_m
    effective = (spin_r - spin_l) * r / yaw_rate if abs(yaw_rate) > 1e-9 else None
    eq7_track = eq7_track_m(kinematics, track, effective) if effective is not None else track
    drives = (
        _check_line("straight", "distance_m", distance, w * r * straight.dt_s, tolerance,
                    straight),
        _check_line("spin", "yaw_rate_radps", yaw_rate, (spin_r - spin_l) * r / spin_track,
                    tolerance, spin),
        _check_line("circle", "radius_m", radius,
                    0.5 * eq7_track * (circle_r + circle_l) / (circle_r - circle_l)
                    if circle_r != circle_l else math.inf, tolerance, circle),
    )
    return RobotCard(
        robot=model.name, file=model.path, source=model.source, kinematics=kinematics,
        wheel_radius_m=r, track_m=track, effective_track_m=effective,
        footprint_radius_m=h.footprint_radius_m, footprint_offset_m=h.footprint_offset_m,
        footprint_half_length_m=h.footprint_half_length_m,
        footprint_half_width_m=h.footprint_half_width_m,
        top_speed_mps=info.max_speed_mps, top_yaw_rate_radps=info.max_yaw_rate_radps,
        mass_kg=float(world.model.body_subtreemass[h.base_body]),
        motor=_motor(world), sensors=_sensors(world), drives=drives, tolerance=tolerance,
        settings={"speed_fraction": speed_fraction, **run},
    )
