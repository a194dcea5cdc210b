"""The wheel motor an imported robot is given: its parameters and the MuJoCo velocity servo they
make (the structure of ``apf_mj/models/ddmr_xl430/robot.xml``, read back by
:func:`apf_mj.sim.actuators.servo_parameters`).

Only the XL430-W250-T at 11.1 V is known here (its numbers are those of
:mod:`apf_mj.sim.actuators`, which cites their sources). The motor registry of issue 22's
part 2 replaces :data:`MOTORS` when it lands; the actuator structure stays the same.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

from apf_mj.errors import UsageError, did_you_mean
from apf_mj.sim import actuators as xl430

__all__ = ["Motor", "MOTORS", "DEFAULT_MOTOR", "motor_named", "add_servo"]


@dataclass(frozen=True)
class Motor:
    """A geared velocity servo, as the testbed models one."""

    name: str
    description: str
    stall_torque_nm: float
    no_load_speed_rpm: float
    """At the wheel (after the gearbox)."""
    reflected_inertia_kgm2: float
    """The rotor's inertia seen at the wheel (the joint's armature)."""
    time_constant_s: float
    """The command filter standing in for the servo's internal loop."""
    velocity_gain_nms: float
    """The loop's proportional gain (N m per rad/s of error)."""
    velocity_unit_rpm: float
    """The command's unit (rev/min per unit)."""
    velocity_limit_units: int
    """The largest command, in units."""

    @property
    def back_emf_damping_nms(self) -> float:
        """Stall torque over no-load speed (N m s/rad), the joint's damping."""
        return self.stall_torque_nm / (self.no_load_speed_rpm * xl430.RPM_TO_RADPS)

    @property
    def ctrl_limit_radps(self) -> float:
        """The command limit in rad/s (the actuator's ``ctrlrange``)."""
        return self.velocity_limit_units * self.velocity_unit_rpm * xl430.RPM_TO_RADPS


#: The motors ``robot import --motor`` knows, by name.
MOTORS: dict[str, Motor] = {
    "xl430_w250": Motor(
        "xl430_w250", "Dynamixel XL430-W250-T at 11.1 V (ROBOTIS e-Manual; apf_mj/sim/"
        "actuators.py)", xl430.STALL_TORQUE_NM, xl430.NO_LOAD_SPEED_RPM,
        xl430.REFLECTED_INERTIA_KGM2, xl430.SERVO_TIME_CONSTANT_S,
        xl430.SERVO_VELOCITY_GAIN_NMS, xl430.VELOCITY_UNIT_RPM, xl430.VELOCITY_LIMIT_UNITS),
}
#: The motor of a robot imported without ``motor``: paper B's servo.
DEFAULT_MOTOR = "xl430_w250"


def motor_named(name: str | None) -> Motor:
    """The motor ``name`` (None: :data:`DEFAULT_MOTOR`); ``-`` and case do not matter."""
    if name is None:
        return MOTORS[DEFAULT_MOTOR]
    key = str(name).strip().lower().replace("-", "_")
    if key in MOTORS:
        return MOTORS[key]
    raise UsageError.about("motor", "expected one of {known}, got {got!r}{near}", value=None,
                           known=", ".join(MOTORS), got=name,
                           near=did_you_mean(key, MOTORS))


def add_servo(spec: mujoco.MjSpec, name: str, joint: mujoco.MjsJoint, motor: Motor) -> None:
    """Make ``joint`` a wheel of ``motor`` (damping, armature) and add its velocity servo
    ``name``: ``filterexact`` dynamics, a gain of the loop's gain plus the back-EMF damping
    (its feed-forward) and a velocity bias, ``ctrlrange`` the command limit and
    ``forcerange`` the stall torque."""
    joint.damping = [motor.back_emf_damping_nms, 0.0, 0.0]
    joint.armature = motor.reflected_inertia_kgm2
    joint.frictionloss = 0.0
    joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    joint.stiffness = [0.0, 0.0, 0.0]
    limit, stall = motor.ctrl_limit_radps, motor.stall_torque_nm
    spec.add_actuator(
        name=name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
        dyntype=mujoco.mjtDyn.mjDYN_FILTEREXACT, dynprm=[motor.time_constant_s] + [0.0] * 9,
        actearly=True, gaintype=mujoco.mjtGain.mjGAIN_FIXED,
        gainprm=[motor.velocity_gain_nms + motor.back_emf_damping_nms] + [0.0] * 9,
        biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        biasprm=[0.0, 0.0, -motor.velocity_gain_nms] + [0.0] * 7,
        ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE, ctrlrange=[-limit, limit],
        forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE, forcerange=[-stall, stall],
    )
