"""The wheel motor an imported robot is given: a motor of the registry
(:mod:`apf_mj.sim.motors`, the XL430-W250 at 11.1 V by default), written into the spec by
:func:`apf_mj.sim.motors.apply_motor`, the one text of the servo's structure."""

from __future__ import annotations

import mujoco

from apf_mj.errors import UsageError, did_you_mean
from apf_mj.sim import motors

__all__ = ["DEFAULT_MOTOR", "motor_named", "add_servo"]

#: The motor of a robot imported without ``motor``: paper B's servo.
DEFAULT_MOTOR = "xl430_w250_11v1"


def motor_named(name: str | None) -> str:
    """The registered motor name ``name`` stands for (None: :data:`DEFAULT_MOTOR`); ``-``
    and case do not matter; a :class:`~apf_mj.errors.UsageError` for an unknown one."""
    if name is None:
        return DEFAULT_MOTOR
    known = motors.motor_names()
    key = str(name).strip().lower().replace("-", "_")
    if key in known:
        return key
    raise UsageError.about("motor", "expected one of {known}, got {got!r}{near}", value=None,
                           known=", ".join(known), got=name, near=did_you_mean(key, known))


def add_servo(spec: mujoco.MjSpec, name: str, joint: mujoco.MjsJoint) -> None:
    """Make ``joint`` a free-turning wheel with an actuator ``name`` whose servo
    :func:`apf_mj.sim.motors.apply_motor` then writes."""
    joint.frictionloss = 0.0
    joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    joint.stiffness = [0.0, 0.0, 0.0]
    spec.add_actuator(name=name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
