"""A skid-steer's import: the wheels of a side chained to its driven one, as the contract's
skid-steer has them (``docs/robots.md``, A skid-steer; the built-in ``jackal``).

A URDF whose sides hold more than one wheel each (:class:`~apf_mj.tools.urdf.layout.Drive`)
becomes a skid-steer:

- each other wheel of a side is the joint ``left_wheel_<suffix>`` (``right_wheel_<suffix>``),
  the suffix its URDF name less the words of its side (``rear_left_wheel`` becomes
  ``left_wheel_rear``; :func:`chained_names`), with its tyre ``<joint>_tire`` and no motor:
  free on its bearing (no damping, armature or friction loss), held 1:1 to the side's driven
  wheel by a joint equality (:func:`add_chains`, stiff: :data:`CHAIN_SOLREF`);
- every tyre is the built-in ``jackal``'s soft one (:data:`TYRE_SOLIMP`, :data:`TYRE_MARGIN_M`,
  :data:`IMPRATIO`): a rigid body on four stiff point contacts hops as it skids round a turn;
- the file states its ``effective_track_m``, measured by the spin test
  (:func:`measure_track`, :func:`apf_mj.tools.spin.measure_effective_track`) on the import
  itself, at a quarter of its top wheel speed, as ``apf-mj robot check`` spins it.
"""

from __future__ import annotations

import os
import re
import tempfile

import mujoco

from apf_mj.sim import names
from apf_mj.tools.urdf.source import UrdfSource

__all__ = ["CHAIN_SOLIMP", "CHAIN_SOLREF", "IMPRATIO", "SPIN_SPEED_FRACTION", "TYRE_MARGIN_M",
           "TYRE_SOLIMP", "add_chains", "chained_names", "free_wheel", "measure_track"]

#: A skid-steer's tyres: the contact's impedance rising from 0 over the first 2 mm (soft at
#: first touch, as a tyre's compliance), acting from 1 mm off the floor so that they settle
#: in the margin and roll on their radius; and the solver's impratio (the built-in jackal's).
TYRE_SOLIMP: tuple[float, ...] = (0.0, 0.95, 0.002, 0.5, 2.0)
TYRE_MARGIN_M: float = 0.001
IMPRATIO: float = 50.0
#: The chain's equality: stiff (two 5 ms steps), as the built-in jackal's.
CHAIN_SOLREF: tuple[float, float] = (0.01, 1.0)
CHAIN_SOLIMP: tuple[float, ...] = (0.95, 0.99, 0.001, 0.5, 2.0)
#: The spin test's wheel speed: this share of the top wheel speed (the calibration card's).
SPIN_SPEED_FRACTION: float = 0.25
#: The words of a wheel joint's name that say its side or that it is a wheel's joint.
_SIDE_WORDS = frozenset({"left", "right", "wheel", "joint"})


def chained_names(chained: tuple[tuple[str, str], ...]) -> dict[str, str]:
    """The contract's name of each chained wheel ``(side, URDF joint)``:
    ``<side>_wheel_<suffix>``, the suffix the joint's name less :data:`_SIDE_WORDS`
    (lower case, ``_`` between words), else (nothing left, or taken) a number from 2."""
    out: dict[str, str] = {}
    for side, joint in chained:
        driven = names.LEFT_WHEEL_JOINT if side == "left" else names.RIGHT_WHEEL_JOINT
        words = [w for w in re.split(r"[^0-9a-z]+", joint.lower()) if w and w not in _SIDE_WORDS]
        name = f"{driven}_{'_'.join(words)}" if words else ""
        n = 2
        while not name or name in out.values():
            name = f"{driven}_{n}"
            n += 1
        out[joint] = name
    return out


def free_wheel(joint: mujoco.MjsJoint) -> None:
    """A chained wheel's joint: free on its bearing (the side's motor is on its driven
    wheel)."""
    joint.frictionloss = 0.0
    joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    joint.stiffness = [0.0, 0.0, 0.0]
    joint.damping = [0.0, 0.0, 0.0]
    joint.armature = 0.0


def add_chains(spec: mujoco.MjSpec, chained: dict[str, str]) -> None:
    """A joint equality ``<joint>_chain`` holding each chained wheel (the values of
    ``chained``, the contract's names) 1:1 to its side's driven wheel."""
    for joint in chained.values():
        side = names.chained_wheel_side(joint)
        driven = names.LEFT_WHEEL_JOINT if side == "left" else names.RIGHT_WHEEL_JOINT
        spec.add_equality(name=f"{joint}_chain", type=mujoco.mjtEq.mjEQ_JOINT,
                          objtype=mujoco.mjtObj.mjOBJ_JOINT, name1=joint, name2=driven,
                          data=[0.0, 1.0] + [0.0] * (mujoco.mjNEQDATA - 2), active=1,
                          solref=list(CHAIN_SOLREF), solimp=list(CHAIN_SOLIMP))


def measure_track(xml: str, source: UrdfSource, top_wheel_radps: float) -> float:
    """The effective track (m) of the robot file ``xml`` (its meshes named by absolute paths):
    its spin test at :data:`SPIN_SPEED_FRACTION` of ``top_wheel_radps``, run from a file of a
    temporary folder. A :class:`~apf_mj.errors.UsageError` naming the URDF where the robot
    does not turn (its motor cannot drag its tyres round)."""
    from apf_mj.tools.spin import measure_effective_track

    with tempfile.TemporaryDirectory(prefix="apf_mj_spin_") as folder:
        path = os.path.join(folder, f"{source.name or 'robot'}.xml")
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(xml)
        try:
            spin = measure_effective_track(path, wheel_radps=SPIN_SPEED_FRACTION
                                           * top_wheel_radps)
        except ValueError:  # it did not turn
            spin = None
    if spin is None or not spin.effective_track_m > 0.0:
        raise source.error("its spin test did not turn it (the wheels commanded at "
                           f"{SPIN_SPEED_FRACTION:.0%} of their top speed): the motor cannot "
                           "drag a skid-steer's tyres round; pass a stronger {motor}=NAME")
    return float(spin.effective_track_m)
