"""Wheel motors described by their data sheets, and the MuJoCo velocity servo each one makes.

A :class:`Motor` holds what a data sheet gives: the stall torque and the no-load speed at a
voltage (at the output shaft, or at the motor shaft with a gear ratio and an efficiency), the
command register's unit and limit, the encoder's counts per output revolution, and the
modelling choices of the velocity loop (its time constant and proportional gain, the rotor's
inertia). :func:`servo_gains` turns it into the parameters of the one actuator structure every
robot uses (``docs/motors.md``):

* a ``general`` actuator per wheel whose activation follows the command through a first-order
  filter of the loop's time constant (``dyntype="filterexact"``), with force
  ``(kv + c) * act - kv * qvel`` (``gainprm[0] = kv + c``, ``biasprm[2] = -kv``) clamped to the
  stall torque (``forcerange``), its ``ctrlrange`` the command limit;
* the wheel joint's damping ``c = stall torque / no-load speed`` (the back-EMF: the speed-torque
  line, so no command turns the wheel faster than the no-load speed) and its armature, the
  rotor's inertia times the gear ratio squared.

A robot's MJCF file names its motor with ``<custom><text name="motor" data="NAME"/></custom>``
(:data:`apf_mj.sim.names.MOTOR_TEXT`); without one it is the XL430 (:data:`DEFAULT_MOTOR`). A
file that names its motor is held to it by the robot contract
(:mod:`apf_mj.sim.robot_contract`): the name registered, its wheel actuators and joints that
motor's within 1 % (:func:`check_model_motor`); a fault is a
:class:`~apf_mj.errors.RobotModelError` naming the file and the element. :func:`apply_motor`
writes a motor into an :class:`mujoco.MjSpec` (an importer's or a test's model). The registry
(:data:`REGISTRY`) holds the shipped motors (:data:`SHIPPED`); :func:`register_motor` adds
one's own, and an installed package adds its own through the entry-point group
``apf_mj.motors`` (each names a :class:`Motor`, ``module:ATTR``).
"""

from __future__ import annotations

import importlib
import math
import numbers
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from importlib.metadata import entry_points
from types import MappingProxyType

import mujoco

from apf_mj.errors import MotorError, RobotModelError, did_you_mean
from apf_mj.sim import actuators, names
from apf_mj.sim.actuators import RPM_TO_RADPS, ServoParameters, VelocityServo, servo_parameters

__all__ = [
    "FIGURES_AT", "DEFAULT_MOTOR", "ENTRY_POINT_GROUP", "REL_TOL", "Motor", "SHIPPED",
    "MotorRegistry", "REGISTRY", "register_motor", "get_motor", "motor_names", "servo_gains",
    "apply_motor", "model_motor_name", "unknown_motor", "model_motor", "check_model_motor",
]

#: Where a motor's stall torque and no-load speed are given: at the output shaft (a servo's data
#: sheet, the wheel's figures) or at the motor shaft (a bare motor's, before its gearbox).
FIGURES_AT: tuple[str, ...] = ("output", "motor")
#: The motor of a robot file that names none: paper B's servo.
DEFAULT_MOTOR: str = "xl430_w250_11v1"
#: Entry-point group through which installed packages register motors (``module:ATTR``).
ENTRY_POINT_GROUP: str = "apf_mj.motors"
#: How closely a robot file's actuators must agree with the motor it names (relative).
REL_TOL: float = 0.01

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
_TEXT = mujoco.mjtObj.mjOBJ_TEXT


def _positive(value: object, field: str, *, zero: bool = False) -> float:
    ok = (isinstance(value, numbers.Real) and not isinstance(value, bool)
          and math.isfinite(value))  # type: ignore[arg-type]
    if not ok or value < 0 or (value == 0 and not zero):  # type: ignore[operator]
        raise MotorError(f"Motor: {field}: expected a finite number {'>=' if zero else '>'} 0, "
                         f"got {value!r}")
    return float(value)  # type: ignore[arg-type]


def _count(value: object, field: str) -> int:
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
        raise MotorError(f"Motor: {field}: expected a whole number >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True, kw_only=True)
class Motor:
    """A wheel motor and its velocity controller, from its data sheet (SI units in the names).

    The stall torque and the no-load speed are those at ``voltage_v``, at the output shaft
    (``figures_at="output"``, a servo's figures) or at the motor shaft (``"motor"``: the wheel
    then gets ``stall * gear_ratio * gear_efficiency`` and ``no_load / gear_ratio``).
    """

    stall_torque_nm: float
    """Stall torque at ``voltage_v`` (N m), where ``figures_at`` says."""
    no_load_speed_radps: float
    """No-load speed at ``voltage_v`` (rad/s), where ``figures_at`` says."""
    unit_rpm: float
    """The speed command's unit (rev/min per unit: a Dynamixel's 0.229)."""
    limit_units: int
    """The command limit in units (a Dynamixel's Velocity Limit register)."""
    counts_per_rev: int
    """Encoder counts per revolution of the output shaft (the wheel); an encoder on the motor
    shaft gives its counts times the gear ratio."""
    time_constant_s: float
    """Time constant of the velocity loop's first-order response to a command step (s)."""
    velocity_gain_nms: float
    """The loop's proportional gain kv (N m per rad/s of speed error) on the wheel."""
    gear_ratio: float = 1.0
    """Gearbox reduction (motor turns per output turn)."""
    figures_at: str = "output"
    """``"output"`` or ``"motor"``: where the stall torque and the no-load speed are given."""
    gear_efficiency: float = 1.0
    """Share of the motor's torque the gearbox passes on (figures at the motor only)."""
    rotor_inertia_kgm2: float = 0.0
    """The motor rotor's inertia (kg m^2); the wheel sees it times the gear ratio squared."""
    voltage_v: float | None = None
    """The supply voltage the figures are given at (V; documentation)."""
    description: str = ""
    """One line: what the motor is."""
    sources: tuple[str, ...] = ()
    """Where each figure comes from (data-sheet pages, estimates)."""

    def __post_init__(self) -> None:
        for field in ("stall_torque_nm", "no_load_speed_radps", "unit_rpm", "time_constant_s",
                      "velocity_gain_nms", "gear_ratio"):
            _positive(getattr(self, field), field)
        _positive(self.rotor_inertia_kgm2, "rotor_inertia_kgm2", zero=True)
        _count(self.limit_units, "limit_units")
        _count(self.counts_per_rev, "counts_per_rev")
        if self.figures_at not in FIGURES_AT:
            choices = ", ".join(map(repr, FIGURES_AT))
            raise MotorError(f"Motor: figures_at: expected one of {choices}, got "
                             f"{self.figures_at!r}{did_you_mean(self.figures_at, FIGURES_AT)}")
        efficiency = _positive(self.gear_efficiency, "gear_efficiency")
        if efficiency > 1.0:
            raise MotorError(f"Motor: gear_efficiency: expected a share in (0, 1], "
                             f"got {self.gear_efficiency!r}")
        if self.voltage_v is not None:
            _positive(self.voltage_v, "voltage_v")

    @property
    def wheel_stall_torque_nm(self) -> float:
        """Stall torque at the wheel (N m): the servo's force limit."""
        if self.figures_at == "motor":
            return self.stall_torque_nm * self.gear_ratio * self.gear_efficiency
        return self.stall_torque_nm

    @property
    def wheel_no_load_speed_radps(self) -> float:
        """No-load speed at the wheel (rad/s): no command turns the wheel faster."""
        if self.figures_at == "motor":
            return self.no_load_speed_radps / self.gear_ratio
        return self.no_load_speed_radps

    @property
    def back_emf_damping_nms(self) -> float:
        """The speed-torque line's slope at the wheel: stall torque over no-load speed."""
        return self.wheel_stall_torque_nm / self.wheel_no_load_speed_radps

    @property
    def reflected_inertia_kgm2(self) -> float:
        """The rotor's inertia seen at the wheel (kg m^2), the joint's armature."""
        return self.rotor_inertia_kgm2 * self.gear_ratio**2

    @property
    def unit_radps(self) -> float:
        """One command unit in rad/s."""
        return self.unit_rpm * RPM_TO_RADPS

    @property
    def limit_radps(self) -> float:
        """The largest commandable speed (rad/s)."""
        return self.limit_units * self.unit_radps

    @property
    def top_wheel_radps(self) -> float:
        """The fastest the motor really turns a wheel: its command limit or its no-load speed,
        whichever is lower (rad/s)."""
        return min(self.limit_radps, self.wheel_no_load_speed_radps)

    def servo(self) -> VelocityServo:
        """The command path: quantisation to :attr:`unit_rpm`, clamping to :attr:`limit_units`."""
        return VelocityServo(self.unit_rpm, self.limit_units)


def servo_gains(motor: Motor) -> ServoParameters:
    """The MuJoCo servo of ``motor`` (the one function that derives it; see the module): force
    limit the wheel's stall torque, velocity gain kv, joint damping the back-EMF, armature the
    reflected rotor inertia, filter time constant, ``ctrlrange`` the command limit. As
    :func:`apf_mj.sim.actuators.servo_parameters` reads them back from a compiled model."""
    return ServoParameters(
        stall_torque_nm=motor.wheel_stall_torque_nm,
        velocity_gain_nms=motor.velocity_gain_nms,
        back_emf_damping_nms=motor.back_emf_damping_nms,
        armature_kgm2=motor.reflected_inertia_kgm2,
        time_constant_s=motor.time_constant_s,
        ctrl_limit_radps=motor.limit_radps,
    )


# --- the shipped motors ------------------------------------------------------------------------

_XL430_PAGE = "https://emanual.robotis.com/docs/en/dxl/x/xl430-w250/"
_XM430_PAGE = "https://emanual.robotis.com/docs/en/dxl/x/xm430-w210/"

#: The motors that ship, by name (``docs/motors.md`` has their figures and sources); read-only.
SHIPPED: Mapping[str, Motor] = MappingProxyType({
    "xl430_w250_11v1": Motor(
        stall_torque_nm=actuators.STALL_TORQUE_NM,
        no_load_speed_radps=actuators.NO_LOAD_SPEED_RPM * RPM_TO_RADPS,
        voltage_v=11.1,
        gear_ratio=actuators.GEAR_RATIO,
        unit_rpm=actuators.VELOCITY_UNIT_RPM,
        limit_units=actuators.VELOCITY_LIMIT_UNITS,
        counts_per_rev=4096,
        time_constant_s=actuators.SERVO_TIME_CONSTANT_S,
        velocity_gain_nms=actuators.SERVO_VELOCITY_GAIN_NMS,
        rotor_inertia_kgm2=actuators.ROTOR_INERTIA_KGM2,
        description="Dynamixel XL430-W250-T at 11.1 V (paper B's robot, ddmr_xl430)",
        sources=(
            f"stall torque 1.4 N m and no-load speed 57 rev/min at 11.1 V, gear ratio 258.5:1, "
            f"4096 pulse/rev: ROBOTIS e-Manual, XL430-W250-T specifications ({_XL430_PAGE})",
            "Goal Velocity unit 0.229 rev/min, Velocity Limit (address 44) initial value 265: "
            "the same page's control table",
            "rotor inertia 7.5e-8 kg m^2: an order-of-magnitude estimate (not published)",
            "loop: 15 ms first-order response, kv = 2.0 N m s/rad: a modelling choice that "
            "reproduces a fast, stiff velocity mode",
        ),
    ),
    "xm430_w210_12v": Motor(
        stall_torque_nm=3.0,
        no_load_speed_radps=77.0 * RPM_TO_RADPS,
        voltage_v=12.0,
        gear_ratio=212.6,
        unit_rpm=0.229,
        limit_units=330,
        counts_per_rev=4096,
        time_constant_s=0.015,
        velocity_gain_nms=1.65,
        rotor_inertia_kgm2=1.0e-7,
        description="Dynamixel XM430-W210-T at 12 V (the TurtleBot3 Waffle's and Waffle Pi's)",
        sources=(
            f"stall torque 3.0 N m (2.3 A) and no-load speed 77 rev/min at 12 V, gear ratio "
            f"212.6:1, 4096 pulse/rev: ROBOTIS e-Manual, XM430-W210-T/R specifications "
            f"({_XM430_PAGE})",
            "Goal Velocity unit 0.229 rev/min, Velocity Limit (address 44) initial value 330 "
            "(75.6 rev/min): the same page's control table",
            "rotor inertia 1.0e-7 kg m^2 (a coreless motor of its size): an order-of-magnitude "
            "estimate (not published)",
            "loop: 15 ms first-order response as the XL430's (the same X-series firmware); "
            "kv = 1.65 N m s/rad, so that the loop's own time constant, armature / (kv + c) = "
            "0.00452 / 2.02 = 2.2 ms, is the XL430's (0.005 / 2.2345), which the 5 ms physics "
            "step resolves: modelling choices",
        ),
    ),
    "generic_dc_geared": Motor(
        stall_torque_nm=0.06,
        no_load_speed_radps=10000.0 * RPM_TO_RADPS,
        voltage_v=12.0,
        gear_ratio=50.0,
        figures_at="motor",
        gear_efficiency=0.7,
        unit_rpm=0.1,
        limit_units=2000,
        counts_per_rev=64 * 50,
        time_constant_s=0.03,
        velocity_gain_nms=1.0,
        rotor_inertia_kgm2=1.0e-6,
        description="a generic 12 V brushed DC motor on a 50:1 gearbox with a velocity "
                    "controller (a starting point for one's own)",
        sources=(
            "assumed, typical of a 37 mm 12 V gearmotor: at the motor shaft a no-load speed of "
            "10 000 rev/min and a stall torque of 0.06 N m at 12 V; a 50:1 gearbox of 70 % "
            "efficiency, so 200 rev/min and 2.1 N m at the wheel",
            "encoder: 64 counts per motor revolution (16 lines in quadrature) times 50 = 3200 "
            "counts per wheel revolution",
            "command: 0.1 rev/min units, limit 2000 units (200 rev/min, the no-load speed)",
            "rotor inertia 1.0e-6 kg m^2 (a 37 mm motor's rotor); loop: a PI speed loop of "
            "30 ms first-order response, kv = 1.0 N m s/rad (armature / (kv + c) = 0.0025 / "
            "1.1 = 2.3 ms, about the XL430's 2.2 ms)",
        ),
    ),
    "castor_drive_24v": Motor(
        stall_torque_nm=15.0,
        no_load_speed_radps=20.0,
        voltage_v=24.0,
        gear_ratio=30.0,
        unit_rpm=0.1,
        limit_units=1950,
        counts_per_rev=4096,
        time_constant_s=0.04,
        velocity_gain_nms=20.0,
        rotor_inertia_kgm2=5e-5,
        description="paper A's castor_wmr drive: a 24 V, 150-200 W industrial wheel drive with "
                    "a 30:1 gearbox (estimates)",
        sources=(
            "every figure an engineering estimate for a 100 kg vehicle (paper A gives only its "
            "speeds): apf_mj/models/castor_wmr/robot.xml's header gives the reasoning",
        ),
    ),
    "jackal_dc_geared_24v": Motor(
        stall_torque_nm=18.0,
        no_load_speed_radps=2.0 / 0.098,
        voltage_v=24.0,
        gear_ratio=20.5,
        unit_rpm=0.01,
        limit_units=19488,
        counts_per_rev=1024 * 41 // 2,
        time_constant_s=0.02,
        velocity_gain_nms=10.0,
        rotor_inertia_kgm2=6e-5,
        description="the jackal's drive, one per side: a 24 V geared brushed DC motor with a "
                    "velocity controller, 20.5:1 (estimates but the no-load speed)",
        sources=(
            "no-load speed at the wheels 2.0 / 0.098 = 20.41 rad/s: Clearpath's published top "
            "speed of 2.0 m/s on its 0.098 m wheels (apf_mj/models/jackal/README.md)",
            "stall torque 18 N m per side at the wheels: an estimate sized so that the "
            "skid-steer spins in place on carpet (4.7 N m of tyre scrub per side at friction 1) "
            "up to 5.3 rad/s, past jackal_control's 4.0 rad/s limit, and still turns at 1.5 m/s; "
            "the robot file's header gives the reasoning",
            "gear ratio 20.5:1 and rotor inertia 6e-5 kg m^2: a 24 V motor of 100-150 W "
            "turning 420 rad/s with no load (estimates); encoder: 256 lines in quadrature on "
            "the motor shaft, 1024 x 20.5 = 20992 counts per wheel revolution (an estimate)",
            "command: float rad/s of the wheels (jackal_msgs/Drive), modelled as 0.01 rev/min "
            "units with a limit of 19488 units = 20.408 rad/s, the top speed",
            "loop: 20 ms first-order response; kv = 10 N m s/rad, so that armature / (kv + c) "
            "= 0.0252 / 10.88 = 2.3 ms, as the other shipped motors: modelling choices",
        ),
    ),
})


# --- the registry ------------------------------------------------------------------------------

class MotorRegistry:
    """Names to :class:`Motor`: the shipped motors, those registered, and the entry points
    (read on first use)."""

    def __init__(self) -> None:
        self._motors: dict[str, Motor] = dict(SHIPPED)
        self._sources: dict[str, str] = dict.fromkeys(SHIPPED, "shipped")
        self._pending: dict[str, tuple[str, str]] = {}
        self._entry_points_read = False

    def register(self, name: str, motor: Motor, *, replace: bool = False) -> Motor:
        """Register ``motor`` under ``name`` (a shipped name only with ``replace=True``)."""
        if not isinstance(name, str) or not _NAME.match(name):
            raise MotorError("register_motor: expected a name of letters, digits, '_', '-' or "
                             f"'.', got {name!r}")
        if not isinstance(motor, Motor):
            raise MotorError(f"register_motor({name!r}): expected an apf_mj.Motor, got "
                             f"{type(motor).__name__}")
        old = self._motors.get(name)
        if old is not None and old != motor and not replace:
            raise MotorError(f"register_motor: {name!r} is already registered "
                             f"({self._sources[name]}); pass replace=True to replace it")
        self._pending.pop(name, None)
        self._motors[name] = motor
        self._sources[name] = "registered"
        return motor

    def _read_entry_points(self) -> None:
        if self._entry_points_read:
            return
        self._entry_points_read = True
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            if ep.name not in self._motors:
                dist = getattr(getattr(ep, "dist", None), "name", "?")
                self._pending[ep.name] = (ep.value, f"entry point {dist}")

    def _load(self, name: str, where: str) -> Motor:
        path, source = self._pending[name]
        module_name, _, attr = path.partition(":")
        try:
            value: object = importlib.import_module(module_name)
            for part in attr.split("."):
                value = getattr(value, part)
        except Exception as err:  # the package's module is missing or raised
            raise MotorError(f"{where}: motor {name!r} ({source}, {path!r}) could not be "
                             f"loaded: {type(err).__name__}: {err}") from None
        if not isinstance(value, Motor):
            raise MotorError(f"{where}: motor {name!r} ({source}, {path!r}): expected an "
                             f"apf_mj.Motor, got {type(value).__name__}")
        del self._pending[name]
        self._motors[name], self._sources[name] = value, source
        return value

    def get(self, name: str, where: str = "motor") -> Motor:
        """The motor named ``name``; an unknown name is a :class:`~apf_mj.errors.MotorError`
        ``"<where>: expected one of ..., got 'x' (did you mean 'y'?)"``."""
        motor = self._motors.get(name) if isinstance(name, str) else None
        if motor is not None:
            return motor
        self._read_entry_points()
        if isinstance(name, str) and name in self._pending:
            return self._load(name, where)
        known = self.names()
        raise MotorError(f"{where}: expected the name of a motor (one of "
                         f"{', '.join(map(repr, known))}), got {name!r}"
                         f"{did_you_mean(name, known)}")

    def names(self) -> tuple[str, ...]:
        """Every known name: the shipped motors, then the registered ones, then the entry
        points not loaded yet."""
        self._read_entry_points()
        return (*self._motors, *(n for n in self._pending if n not in self._motors))

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self.names()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())


#: The process's registry (what :func:`register_motor` writes to). Worker processes of a local
#: sweep inherit it; Ray workers see the shipped motors and the entry points only.
REGISTRY = MotorRegistry()


def register_motor(name: str, motor: Motor, *, replace: bool = False) -> Motor:
    """Register ``motor`` as ``name``: a robot file's ``<text name="motor" data="name"/>``
    then gets it."""
    return REGISTRY.register(name, motor, replace=replace)


def get_motor(name: str, where: str = "motor") -> Motor:
    """The registered motor ``name`` (:meth:`MotorRegistry.get`)."""
    return REGISTRY.get(name, where)


def motor_names() -> tuple[str, ...]:
    """Every registered motor's name."""
    return REGISTRY.names()


# --- motors in models --------------------------------------------------------------------------

def _wheels(prefix: str) -> tuple[tuple[str, str], ...]:
    return ((prefix + names.LEFT_WHEEL_JOINT, prefix + names.LEFT_ACTUATOR),
            (prefix + names.RIGHT_WHEEL_JOINT, prefix + names.RIGHT_ACTUATOR))


def apply_motor(spec: mujoco.MjSpec, motor: Motor | str, prefix: str = "") -> Motor:
    """Give a robot's spec ``motor`` (a :class:`Motor` or a registered name): each wheel
    joint's damping and armature and each wheel actuator's velocity servo
    (:func:`servo_gains`); a name is also written as the spec's ``motor`` text element. The
    wheel joints and actuators are those of :mod:`apf_mj.sim.names` (with ``prefix``)."""
    named = motor if isinstance(motor, str) else None
    motor = get_motor(motor) if isinstance(motor, str) else motor
    gains = servo_gains(motor)
    for joint_name, actuator_name in _wheels(prefix):
        joint, actuator = spec.joint(joint_name), spec.actuator(actuator_name)
        if joint is None or actuator is None:
            kind, missing = ("joint", joint_name) if joint is None else ("actuator",
                                                                         actuator_name)
            raise MotorError(f"apply_motor: the spec has no {kind} named {missing!r}")
        joint.damping = [gains.back_emf_damping_nms, 0.0, 0.0]
        joint.armature = gains.armature_kgm2
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.target = joint_name
        actuator.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
        actuator.dynprm = [gains.time_constant_s] + [0.0] * 9
        actuator.actearly = True
        actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        actuator.gainprm = [gains.velocity_gain_nms + gains.back_emf_damping_nms] + [0.0] * 9
        actuator.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        actuator.biasprm = [0.0, 0.0, -gains.velocity_gain_nms] + [0.0] * 7
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.ctrlrange = [-gains.ctrl_limit_radps, gains.ctrl_limit_radps]
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-gains.stall_torque_nm, gains.stall_torque_nm]
    if named is not None:
        text = spec.text(prefix + names.MOTOR_TEXT)
        if text is None:
            text = spec.add_text(name=prefix + names.MOTOR_TEXT)
        text.data = named
    return motor


def model_motor_name(model: mujoco.MjModel, prefix: str = "") -> str | None:
    """The motor a compiled robot model names (its ``motor`` text element), None without one."""
    index = mujoco.mj_name2id(model, _TEXT, prefix + names.MOTOR_TEXT)
    if index < 0:
        return None
    start, size = int(model.text_adr[index]), int(model.text_size[index])
    return bytes(model.text_data[start:start + size]).rstrip(b"\0").decode("utf-8",
                                                                          "replace").strip()


def unknown_motor(name: str) -> str | None:
    """What is wrong with a robot file's motor name (the ``got`` of its error), None for a
    registered one: ``"'xm43' (did you mean 'xm430_w210_12v'?)"``."""
    if name in REGISTRY:
        return None
    return f"{name!r}{did_you_mean(name, REGISTRY.names())}"


def model_motor(model: mujoco.MjModel, prefix: str = "",
                source: str = "the robot model") -> tuple[str, Motor]:
    """The name and :class:`Motor` of a compiled robot model (:data:`DEFAULT_MOTOR` where it
    names none); an unknown name is a :class:`~apf_mj.errors.RobotModelError`, one line naming
    ``source`` (the file) and the element: ``"my_robot.xml: text 'motor': expected the name of
    a motor (one of ...), got 'xm43' (did you mean 'xm430_w210_12v'?)"``."""
    name = model_motor_name(model, prefix)
    if name is None:
        return DEFAULT_MOTOR, get_motor(DEFAULT_MOTOR)
    fault = unknown_motor(name)
    if fault is not None:
        known = ", ".join(map(repr, REGISTRY.names()))
        raise RobotModelError(source, f"text {prefix + names.MOTOR_TEXT!r}",
                              f"the name of a motor (one of {known})", fault)
    return name, get_motor(name)


def _differs(got: float, want: float) -> bool:
    return not math.isclose(got, want, rel_tol=REL_TOL, abs_tol=1e-12)


def _command_limit_radps(model: mujoco.MjModel, prefix: str, motor: Motor) -> float:
    """The command limit the robot runs with: its register numerics where it has them."""
    values = []
    for numeric, default in ((names.SERVO_UNIT_NUMERIC, motor.unit_rpm),
                             (names.SERVO_LIMIT_NUMERIC, float(motor.limit_units))):
        index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, prefix + numeric)
        values.append(default if index < 0 else float(model.numeric_data[model.numeric_adr[index]]))
    return values[0] * round(values[1]) * RPM_TO_RADPS


def check_model_motor(model: mujoco.MjModel, prefix: str = "", source: str = "the robot model",
                      command_limit_radps: float | None = None) -> None:
    """Hold a compiled robot's wheel actuators and joints to the motor it names (nothing to
    hold where it names none): the actuator structure of :func:`servo_gains` and its figures
    within :data:`REL_TOL`, a ``ctrlrange`` that does not cut the command limit
    (``command_limit_radps``; default the robot's: its register numerics, else the motor's).
    A :class:`~apf_mj.errors.RobotModelError` names the file (``source``), the actuator and
    the first figure that differs."""
    if model_motor_name(model, prefix) is None:
        return
    name, motor = model_motor(model, prefix, source)
    want = servo_gains(motor)
    limit = (_command_limit_radps(model, prefix, motor) if command_limit_radps is None
             else command_limit_radps)
    servo = f"motor {name!r}'s servo (apf_mj.sim.motors.apply_motor writes it)"
    for _, actuator_name in _wheels(prefix):
        aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator_name)
        if aid < 0 or int(model.actuator_trntype[aid]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            continue  # the robot contract reports a missing actuator
        element = f"actuator {actuator_name!r}"
        if (int(model.actuator_dyntype[aid]) != int(mujoco.mjtDyn.mjDYN_FILTEREXACT)
                or int(model.actuator_gaintype[aid]) != int(mujoco.mjtGain.mjGAIN_FIXED)
                or int(model.actuator_biastype[aid]) != int(mujoco.mjtBias.mjBIAS_AFFINE)):
            dyn = mujoco.mjtDyn(int(model.actuator_dyntype[aid])).name[7:].lower()
            gain = mujoco.mjtGain(int(model.actuator_gaintype[aid])).name[8:].lower()
            bias = mujoco.mjtBias(int(model.actuator_biastype[aid])).name[8:].lower()
            got = f"dyntype {dyn}, gaintype {gain}, biastype {bias}"
            raise RobotModelError(source, element, f"{servo}: dyntype filterexact, gaintype "
                                  "fixed, biastype affine", got)
        got = servo_parameters(model, aid)
        for what, g, w in (
                ("force range (the stall torque)", got.stall_torque_nm, want.stall_torque_nm),
                ("velocity gain -biasprm[2]", got.velocity_gain_nms, want.velocity_gain_nms),
                ("joint damping (the back-EMF)", got.back_emf_damping_nms,
                 want.back_emf_damping_nms),
                ("gainprm[0] (kv + damping)", float(model.actuator_gainprm[aid, 0]),
                 want.velocity_gain_nms + want.back_emf_damping_nms),
                ("joint armature (the reflected rotor inertia)", got.armature_kgm2,
                 want.armature_kgm2),
                ("dynprm[0] (the loop's time constant)", got.time_constant_s,
                 want.time_constant_s)):
            if _differs(g, w):
                raise RobotModelError(source, element, f"{servo}: {what} {w:.6g}", f"{g:.6g}")
        if got.ctrl_limit_radps < limit * (1.0 - 1e-3):
            raise RobotModelError(source, element, f"{servo}: a ctrlrange of at least "
                                  f"+-{limit:.6g} rad/s (the command limit)",
                                  f"+-{got.ctrl_limit_radps:.6g}")
