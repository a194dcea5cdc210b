# cython: annotation_typing=False
"""The Dynamixel XL430-W250-T velocity servo as the simulator models it: command quantisation and
clamping, its documented parameters and their sources (docs/robot.md), read-back of the model's
actuator. Compiled by Cython where the extension is built (types in ``actuators.pxd``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
from cython.cimports.libc.math import fabs, floor

from apf_mj.control import fields

__all__ = [
    "VELOCITY_UNIT_RPM", "VELOCITY_LIMIT_UNITS", "STALL_TORQUE_NM", "NO_LOAD_SPEED_RPM",
    "GEAR_RATIO", "ROTOR_INERTIA_KGM2", "SERVO_TIME_CONSTANT_S", "SERVO_VELOCITY_GAIN_NMS",
    "BACK_EMF_DAMPING_NMS", "REFLECTED_INERTIA_KGM2", "RPM_TO_RADPS", "ServoCommand",
    "quantize_velocity", "VelocityServo", "ServoParameters", "servo_parameters"
]

#: Resolution of Goal Velocity / Present Velocity (rev/min per unit).
VELOCITY_UNIT_RPM: float = 0.229
#: Velocity Limit register default (units of :data:`VELOCITY_UNIT_RPM`), about 60.7 rev/min.
VELOCITY_LIMIT_UNITS: int = 265
#: Stall torque at 11.1 V (N m).
STALL_TORQUE_NM: float = 1.4
#: No-load speed at 11.1 V (rev/min).
NO_LOAD_SPEED_RPM: float = 57.0
#: Gearbox reduction.
GEAR_RATIO: float = 258.5
#: Estimated rotor inertia of the motor (kg m^2); see the module docstring.
ROTOR_INERTIA_KGM2: float = 7.5e-8
#: Time constant of the command filter standing in for the servo's internal loop (s).
SERVO_TIME_CONSTANT_S: float = 0.015
#: Proportional gain of the velocity loop (N m per rad/s of error).
SERVO_VELOCITY_GAIN_NMS: float = 2.0

#: rev/min -> rad/s.
RPM_TO_RADPS: float = 2.0 * math.pi / 60.0
#: Back-EMF as damping: stall torque over no-load speed (N m s/rad).
BACK_EMF_DAMPING_NMS: float = STALL_TORQUE_NM / (NO_LOAD_SPEED_RPM * RPM_TO_RADPS)
#: Rotor inertia seen at the wheel through the gearbox (kg m^2), the joint's armature.
REFLECTED_INERTIA_KGM2: float = ROTOR_INERTIA_KGM2 * GEAR_RATIO**2



class ServoCommand(NamedTuple):
    """A wheel-speed command as the servo stores it."""

    units: int
    """Goal Velocity register value (signed, in velocity units)."""
    radps: float
    """The same speed in rad/s, what the MuJoCo actuator receives as ``ctrl``."""
    rpm: float
    """The same speed in rev/min."""


def quantize_units(radps: float, unit_radps: float, limit_units: int) -> int:
    """The Goal Velocity register value for a wheel-speed command (rad/s): the nearest unit
    (ties away from zero, as a register write of ``round(rpm/0.229)`` would), clamped to
    ``+-limit_units``. Non-finite input is a stop command."""
    if not fields.is_finite(radps):
        return 0
    scaled = radps / unit_radps
    units = int(floor(fabs(scaled) + 0.5)) if fabs(scaled) < 1e9 else limit_units
    if units > limit_units:
        units = limit_units
    return -units if scaled < 0.0 else units


def present_rpm(radps: float, unit_radps: float, unit_rpm: float) -> float:
    """A measured wheel speed as the Present Velocity register reports it (rev/min)."""
    return floor(radps / unit_radps + 0.5) * unit_rpm


def quantize_velocity(
    radps: float,
    limit_units: int = VELOCITY_LIMIT_UNITS,
    unit_rpm: float = VELOCITY_UNIT_RPM,
) -> ServoCommand:
    """Quantise a wheel-speed command (rad/s) to the servo's unit and clamp it to the limit
    (:func:`quantize_units`), as register value, rad/s and rev/min."""
    unit_radps = unit_rpm * RPM_TO_RADPS
    units = quantize_units(float(radps), unit_radps, limit_units)
    return ServoCommand(units, units * unit_radps, units * unit_rpm)


class VelocityServo:
    """The command path of one robot's velocity servos: its unit and its Velocity Limit.

    Robots carry their servo's register unit and limit in their MJCF file as ``<custom>``
    numerics (``servo_velocity_unit_rpm``, ``servo_velocity_limit_units``); see
    :func:`apf_mj.sim.robot.robot_handles`.
    """

    def __init__(self, unit_rpm: float = VELOCITY_UNIT_RPM,
                 limit_units: int = VELOCITY_LIMIT_UNITS) -> None:
        self.unit_rpm = float(unit_rpm)
        self.limit_units = int(limit_units)
        self._unit_radps = self.unit_rpm * RPM_TO_RADPS

    @property
    def limit_radps(self) -> float:
        """The largest commandable speed (rad/s)."""
        return self.limit_units * self._unit_radps

    @property
    def unit_radps(self) -> float:
        """One velocity unit in rad/s."""
        return self._unit_radps

    def command(self, radps: float) -> ServoCommand:
        """The register value for a wheel-speed command (see :func:`quantize_velocity`)."""
        return quantize_velocity(radps, self.limit_units, self.unit_rpm)

    def units(self, radps: float) -> int:
        """Only the register value of :meth:`command` (its ``units``)."""
        return quantize_units(float(radps), self._unit_radps, self.limit_units)

    def present_rpm(self, radps: float) -> float:
        """A measured wheel speed as the Present Velocity register reports it (rev/min)."""
        return present_rpm(float(radps), self._unit_radps, self.unit_rpm)


@dataclass(frozen=True)
class ServoParameters:
    """The servo parameters as compiled into a model, read back for checks and documentation."""

    stall_torque_nm: float
    velocity_gain_nms: float
    back_emf_damping_nms: float
    armature_kgm2: float
    time_constant_s: float
    ctrl_limit_radps: float

    @property
    def no_load_speed_radps(self) -> float:
        """Speed at which the torque envelope reaches zero (rad/s)."""
        return self.stall_torque_nm / self.back_emf_damping_nms


def servo_parameters(model: mujoco.MjModel, actuator_id: int) -> ServoParameters:
    """Read the servo parameters of actuator ``actuator_id`` from a compiled model."""
    joint_id = int(model.actuator_trnid[actuator_id, 0])
    dof = int(model.jnt_dofadr[joint_id])
    return ServoParameters(
        stall_torque_nm=float(model.actuator_forcerange[actuator_id, 1]),
        velocity_gain_nms=float(-model.actuator_biasprm[actuator_id, 2]),
        back_emf_damping_nms=float(model.dof_damping[dof]),
        armature_kgm2=float(model.dof_armature[dof]),
        time_constant_s=float(model.actuator_dynprm[actuator_id, 0]),
        ctrl_limit_radps=float(model.actuator_ctrlrange[actuator_id, 1]),
    )
