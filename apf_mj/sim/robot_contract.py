"""The robot contract: what a robot's MJCF file must hold for the testbed to drive it.

A robot file is a pure robot model, as the built-ins' ``robot.xml`` are (the testbed adds the
floor, the light, the obstacles and the goal: :func:`apf_mj.sim.scene.build_world`). The names
it must use are those of :mod:`apf_mj.sim.names`; :data:`CONTRACT` lists each element with what
it must be, and :func:`check_robot_model` holds a compiled model to it, raising one
:class:`~apf_mj.errors.RobotModelError` for the first element that is missing or wrong::

    my_robot.xml: joint 'left_wheel': expected a hinge joint named 'left_wheel' (the left
    wheel, in the base's subtree), got none

:func:`check_robot_file` compiles a file (MuJoCo's own error on one line where it is not valid
MJCF), checks it and reads it as the world's composition will (PyMJCF). ``docs/robots.md``
states the contract for users.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
from dm_control import mjcf

from apf_mj.errors import RobotModelError
from apf_mj.sim import motors, names

__all__ = ["Part", "CONTRACT", "OPTIONAL", "RESERVED", "check_robot_model", "check_robot_file",
           "compile_robot_file", "read_robot_mjcf", "chained_wheels"]

_OBJ = mujoco.mjtObj


@dataclass(frozen=True)
class Part:
    """One element the contract names: its kind (``"joint"``), its name and what it must be."""

    kind: str
    name: str
    expected: str
    """What it must be, in words (the ``expected`` of the error where it is not)."""

    @property
    def element(self) -> str:
        """``"joint 'left_wheel'"``: how a message names it."""
        return f"{self.kind} {self.name!r}"


def _wheel_parts(side: str, joint: str, geom: str, actuator: str) -> tuple[Part, ...]:
    return (
        Part("joint", joint, f"a hinge joint named {joint!r} (the {side} wheel, in the base's "
                             "subtree)"),
        Part("geom", geom, f"a collidable sphere, ellipsoid, cylinder or capsule geom named "
                           f"{geom!r} on the body of joint {joint!r} (the {side} tyre: its "
                           "first size is the wheel radius)"),
        Part("actuator", actuator, f"an actuator named {actuator!r} driving joint {joint!r} as a "
                                   "velocity servo (ctrl in rad/s: an affine bias with velocity "
                                   f"feedback, biasprm[2] < 0; the {side} wheel's motor)"),
    )


#: The elements every robot file must hold, in the order they are checked.
CONTRACT: tuple[Part, ...] = (
    Part("body", names.BASE_BODY, f"a body named {names.BASE_BODY!r} (the robot's base, a child "
                                  "of the world body)"),
    Part("joint", names.BASE_FREEJOINT, f"a free joint named {names.BASE_FREEJOINT!r} on body "
                                        f"{names.BASE_BODY!r}"),
    *_wheel_parts("left", names.LEFT_WHEEL_JOINT, names.LEFT_WHEEL_GEOM, names.LEFT_ACTUATOR),
    *_wheel_parts("right", names.RIGHT_WHEEL_JOINT, names.RIGHT_WHEEL_GEOM,
                  names.RIGHT_ACTUATOR),
    Part("sensor", names.GYRO_SENSOR, f"a gyro sensor named {names.GYRO_SENSOR!r} on a site of "
                                      f"body {names.BASE_BODY!r} (the heading's rate)"),
)

#: Elements a robot may have, each checked where present.
OPTIONAL: tuple[Part, ...] = (
    Part("site", names.LIDAR_SITE, f"a site of body {names.BASE_BODY!r} (where the 2D lidar "
                                   "scans from, its x axis the scan's zero bearing)"),
    Part("site", names.CONTROL_POINT_SITE, f"a site of body {names.BASE_BODY!r} (paper A's "
                                           "control point, ahead of the axle)"),
    Part("numeric", names.SERVO_UNIT_NUMERIC, "one finite number > 0 (the servo's velocity "
                                              "unit, rev/min; absent: the motor's)"),
    Part("numeric", names.SERVO_LIMIT_NUMERIC, "one whole number >= 1 (the servo's Velocity "
                                               "Limit in units; absent: the motor's)"),
    Part("text", names.MOTOR_TEXT, "the name of a registered motor (apf_mj.sim.motors, "
                                   "docs/motors.md; absent: the XL430)"),
    Part("numeric", names.EFFECTIVE_TRACK_NUMERIC, "one finite number > 0 (the track the "
                                                   "robot turns as if it had, m; absent: the "
                                                   "wheels' spacing)"),
)

#: Names the testbed gives the elements it adds around a robot (a robot may not use them);
#: obstacles are ``obstacle_<i>`` geoms and bodies besides.
RESERVED: tuple[tuple[str, str], ...] = (
    ("geom", names.FLOOR_GEOM), ("site", names.GOAL_SITE), ("light", "sun"),
    ("texture", "skybox"), ("texture", "floor_texture"), ("material", "floor_material"),
)

_KINDS = {"body": _OBJ.mjOBJ_BODY, "joint": _OBJ.mjOBJ_JOINT, "geom": _OBJ.mjOBJ_GEOM,
          "actuator": _OBJ.mjOBJ_ACTUATOR, "sensor": _OBJ.mjOBJ_SENSOR, "site": _OBJ.mjOBJ_SITE,
          "numeric": _OBJ.mjOBJ_NUMERIC, "text": _OBJ.mjOBJ_TEXT, "light": _OBJ.mjOBJ_LIGHT,
          "texture": _OBJ.mjOBJ_TEXTURE, "material": _OBJ.mjOBJ_MATERIAL}
_JOINT_TYPES = {int(mujoco.mjtJoint.mjJNT_FREE): "a free", int(mujoco.mjtJoint.mjJNT_BALL):
                "a ball", int(mujoco.mjtJoint.mjJNT_SLIDE): "a slide",
                int(mujoco.mjtJoint.mjJNT_HINGE): "a hinge"}
_TYRE_TYPES = (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID,
               mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE)


def _a(word: str) -> str:
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


def _name(model: mujoco.MjModel, kind: mujoco.mjtObj, index: int) -> str:
    return mujoco.mj_id2name(model, kind, index) or f"#{index}"


def _in_subtree(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False


def _fault(model: mujoco.MjModel, part: Part, index: int, base: int) -> str | None:
    """What is wrong with the element ``index`` of ``part`` (None: nothing)."""
    m = model
    if part.kind == "body":
        parent = int(m.body_parentid[index])
        return None if parent == 0 else f"a child of body {_name(m, _OBJ.mjOBJ_BODY, parent)!r}"
    if part.kind == "joint":
        kind = int(m.jnt_type[index])
        body = int(m.jnt_bodyid[index])
        want = mujoco.mjtJoint.mjJNT_FREE if part.name == names.BASE_FREEJOINT \
            else mujoco.mjtJoint.mjJNT_HINGE
        if kind != int(want):
            return f"{_JOINT_TYPES.get(kind, 'another')} joint"
        if want == mujoco.mjtJoint.mjJNT_FREE:
            return None if body == base else \
                f"a free joint on body {_name(m, _OBJ.mjOBJ_BODY, body)!r}"
        return None if body != base and _in_subtree(m, body, base) else \
            f"a hinge joint on body {_name(m, _OBJ.mjOBJ_BODY, body)!r}"
    if part.kind == "geom":
        joint = mujoco.mj_name2id(m, _OBJ.mjOBJ_JOINT, names.LEFT_WHEEL_JOINT
                                  if part.name == names.LEFT_WHEEL_GEOM
                                  else names.RIGHT_WHEEL_JOINT)
        body = int(m.geom_bodyid[index])
        if int(m.geom_type[index]) not in (int(t) for t in _TYRE_TYPES):
            kind = mujoco.mjtGeom(int(m.geom_type[index])).name[7:].lower()
            return f"{_a(kind)} geom"
        if body != int(m.jnt_bodyid[joint]):
            return f"a geom on body {_name(m, _OBJ.mjOBJ_BODY, body)!r}"
        if not (m.geom_contype[index] or m.geom_conaffinity[index]):
            return "a geom that collides with nothing (contype and conaffinity 0)"
        return None
    if part.kind == "actuator":
        joint = mujoco.mj_name2id(m, _OBJ.mjOBJ_JOINT, names.LEFT_WHEEL_JOINT
                                  if part.name == names.LEFT_ACTUATOR
                                  else names.RIGHT_WHEEL_JOINT)
        if int(m.actuator_trntype[index]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            return "an actuator without a joint transmission"
        target = int(m.actuator_trnid[index, 0])
        if target != joint:
            return f"an actuator driving joint {_name(m, _OBJ.mjOBJ_JOINT, target)!r}"
        if int(m.actuator_biastype[index]) != int(mujoco.mjtBias.mjBIAS_AFFINE) \
                or not m.actuator_biasprm[index, 2] < 0:
            return "an actuator without velocity feedback (a torque motor?)"
        return None
    if part.kind == "sensor":
        if int(m.sensor_type[index]) != int(mujoco.mjtSensor.mjSENS_GYRO):
            kind = mujoco.mjtSensor(int(m.sensor_type[index])).name[7:].lower()
            return f"{_a(kind)} sensor"
        site = int(m.sensor_objid[index])
        body = int(m.site_bodyid[site])
        return None if body == base else \
            f"a gyro on body {_name(m, _OBJ.mjOBJ_BODY, body)!r}"
    if part.kind == "site":
        body = int(m.site_bodyid[index])
        return None if body == base else f"a site of body {_name(m, _OBJ.mjOBJ_BODY, body)!r}"
    if part.kind == "numeric":
        size = int(m.numeric_size[index])
        if size != 1:
            return f"{size} numbers"
        value = float(m.numeric_data[m.numeric_adr[index]])
        whole = part.name == names.SERVO_LIMIT_NUMERIC
        ok = math.isfinite(value) and (value >= 1 and value == round(value) if whole
                                       else value > 0)
        return None if ok else repr(value)
    if part.kind == "text":
        return motors.unknown_motor(motors.model_motor_name(model) or "")
    return None


def check_robot_model(model: mujoco.MjModel, file: str) -> None:
    """Hold ``model`` (a robot compiled alone, or a world holding one) to the contract:
    :data:`CONTRACT`, then :data:`OPTIONAL` where present (a named motor's servo with it:
    :func:`apf_mj.sim.motors.check_model_motor`), then :data:`RESERVED` (a robot file holds
    none of them). The first fault is a :class:`RobotModelError` naming ``file``."""
    base = mujoco.mj_name2id(model, _OBJ.mjOBJ_BODY, names.BASE_BODY)
    for part in (*CONTRACT, *OPTIONAL):
        index = mujoco.mj_name2id(model, _KINDS[part.kind], part.name)
        if index < 0:
            if part in OPTIONAL:
                continue
            raise RobotModelError(file, part.element, part.expected, "none")
        fault = _fault(model, part, index, base)
        if fault is not None:
            raise RobotModelError(file, part.element, part.expected, fault)
    motors.check_model_motor(model, source=file)  # the wheels as the motor the file names
    _check_chained_wheels(model, file, base)
    for kind, name in RESERVED:
        if mujoco.mj_name2id(model, _KINDS[kind], name) >= 0:
            raise _reserved(file, kind, name)
    for kind in ("geom", "body"):
        count = model.ngeom if kind == "geom" else model.nbody
        for index in range(count):
            name = mujoco.mj_id2name(model, _KINDS[kind], index) or ""
            if name.startswith(names.OBSTACLE_PREFIX):
                raise RobotModelError(file, f"{kind} {name!r}", "no name beginning with "
                                      f"{names.OBSTACLE_PREFIX!r} (the testbed's obstacles)",
                                      "one")


def chained_wheels(model: mujoco.MjModel, prefix: str = "") -> tuple[tuple[str, int], ...]:
    """A skid-steer's chained wheels: ``(side, joint id)`` of each joint named
    ``left_wheel_<suffix>`` or ``right_wheel_<suffix>``
    (:func:`apf_mj.sim.names.chained_wheel_side`), in the model's order; empty for a robot with
    one wheel per side."""
    out = []
    for j in range(model.njnt):
        side = names.chained_wheel_side(_name(model, _OBJ.mjOBJ_JOINT, j), prefix)
        if side is not None:
            out.append((side, j))
    return tuple(out)


def _chain_fault(model: mujoco.MjModel, joint: int, driven: int) -> str | None:
    """What is wrong with the equality that should chain ``joint`` to ``driven`` 1:1."""
    found = None
    for e in range(model.neq):
        if int(model.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT):
            continue
        pair = {int(model.eq_obj1id[e]), int(model.eq_obj2id[e])}
        if joint in pair:
            found = e
            if pair == {joint, driven}:
                break
    if found is None:
        return "no joint equality holding it"
    e = found
    pair = {int(model.eq_obj1id[e]), int(model.eq_obj2id[e])}
    eq = _name(model, _OBJ.mjOBJ_EQUALITY, e)
    if pair != {joint, driven}:
        other = (pair - {joint}).pop() if len(pair) > 1 else joint
        return f"equality {eq!r} holding it to joint {_name(model, _OBJ.mjOBJ_JOINT, other)!r}"
    coef = [float(c) for c in model.eq_data[e, :5]]
    if coef != [0.0, 1.0, 0.0, 0.0, 0.0]:
        return f"equality {eq!r} with polycoef {' '.join(f'{c:g}' for c in coef)}"
    if not bool(model.eq_active0[e]):
        return f"equality {eq!r} inactive"
    return None


def _check_chained_wheels(model: mujoco.MjModel, file: str, base: int) -> None:
    """A skid-steer's other wheels per side (``left_wheel_<suffix>``): each a hinge in the
    base's subtree with its tyre ``<joint>_tire`` (round, collidable, on the joint's body, of
    the driven tyre's radius within 1 %), held 1:1 to the side's driven wheel by a joint
    equality, and driven by no actuator of its own."""
    for side, joint in chained_wheels(model):
        jname = _name(model, _OBJ.mjOBJ_JOINT, joint)
        driven_name = names.LEFT_WHEEL_JOINT if side == "left" else names.RIGHT_WHEEL_JOINT
        driven = mujoco.mj_name2id(model, _OBJ.mjOBJ_JOINT, driven_name)
        element = f"joint {jname!r}"
        body = int(model.jnt_bodyid[joint])
        if int(model.jnt_type[joint]) != int(mujoco.mjtJoint.mjJNT_HINGE) \
                or body == base or not _in_subtree(model, body, base):
            kind = _JOINT_TYPES.get(int(model.jnt_type[joint]), "another")
            raise RobotModelError(file, element, f"a hinge joint (a wheel of the {side} side "
                                  f"chained to {driven_name!r}, in the base's subtree)",
                                  f"{kind} joint on body "
                                  f"{_name(model, _OBJ.mjOBJ_BODY, body)!r}")
        tyre_name = names.tire_geom(jname)
        tyre = mujoco.mj_name2id(model, _OBJ.mjOBJ_GEOM, tyre_name)
        driven_tyre = mujoco.mj_name2id(model, _OBJ.mjOBJ_GEOM, names.tire_geom(driven_name))
        want = (f"a collidable sphere, ellipsoid, cylinder or capsule geom named {tyre_name!r} "
                f"on the body of joint {jname!r}, of the radius of {names.tire_geom(driven_name)!r}"
                " within 1 %")
        if tyre < 0:
            raise RobotModelError(file, f"geom {tyre_name!r}", want, "none")
        radius = float(model.geom_size[tyre, 0])
        driven_radius = float(model.geom_size[driven_tyre, 0])
        if int(model.geom_type[tyre]) not in (int(t) for t in _TYRE_TYPES):
            got = _a(mujoco.mjtGeom(int(model.geom_type[tyre])).name[7:].lower()) + " geom"
        elif int(model.geom_bodyid[tyre]) != body:
            got = f"a geom on body {_name(model, _OBJ.mjOBJ_BODY, int(model.geom_bodyid[tyre]))!r}"
        elif not (model.geom_contype[tyre] or model.geom_conaffinity[tyre]):
            got = "a geom that collides with nothing (contype and conaffinity 0)"
        elif not math.isclose(radius, driven_radius, rel_tol=0.01):
            got = f"radius {radius:g} (the driven tyre's {driven_radius:g})"
        else:
            got = None
        if got is not None:
            raise RobotModelError(file, f"geom {tyre_name!r}", want, got)
        for a in range(model.nu):
            if int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT) \
                    and int(model.actuator_trnid[a, 0]) == joint:
                raise RobotModelError(file, element, f"a wheel driven through its chain to "
                                      f"{driven_name!r}, by no actuator of its own (a side's "
                                      "wheels share its one motor)",
                                      f"actuator {_name(model, _OBJ.mjOBJ_ACTUATOR, a)!r}")
        fault = _chain_fault(model, joint, driven)
        if fault is not None:
            raise RobotModelError(file, element, f"a joint equality chaining it 1:1 to "
                                  f"{driven_name!r} (<joint joint1={jname!r} "
                                  f"joint2={driven_name!r} polycoef=\"0 1 0 0 0\"/>, active)",
                                  fault)


def _mujoco_error(err: Exception) -> str:
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return "MuJoCo's error: " + "; ".join(lines or [type(err).__name__])


def _check_names(spec: mujoco.MjSpec, file: str) -> None:
    """The contract's elements present and the reserved names absent, read from the parsed
    file (before compiling it: a missing wheel joint is named as such, not as the actuator's
    dangling reference MuJoCo's compiler would report)."""
    for part in CONTRACT:
        if getattr(spec, part.kind)(part.name) is None:
            raise RobotModelError(file, part.element, part.expected, "none")
    for kind, name in RESERVED:
        if getattr(spec, kind)(name) is not None:
            raise _reserved(file, kind, name)


def _reserved(file: str, kind: str, name: str) -> RobotModelError:
    return RobotModelError(file, f"{kind} {name!r}", "no element of that name (the testbed "
                           "adds it: a robot file holds the robot only)", "one")


def compile_robot_file(path: str, shown: str | None = None) -> mujoco.MjModel:
    """MuJoCo's compilation of the robot file ``path`` alone (its meshes and includes relative
    to it), the contract's names checked first; where it is not valid MJCF, a
    :class:`RobotModelError` naming ``shown`` (default: ``path``) with MuJoCo's error on one
    line."""
    file = path if shown is None else shown
    try:
        spec = mujoco.MjSpec.from_file(path)
    except Exception as err:
        raise RobotModelError(file, "", "valid MJCF", _mujoco_error(err)) from None
    _check_names(spec, file)
    try:
        return spec.compile()
    except Exception as err:
        raise RobotModelError(file, "", "valid MJCF", _mujoco_error(err)) from None


def read_robot_mjcf(path: str, shown: str | None = None) -> mjcf.RootElement:
    """The robot file ``path`` read by dm_control's PyMJCF, which composes the world around it
    (its assets read relative to the file); a :class:`RobotModelError` naming ``shown``
    (default: ``path``) where PyMJCF cannot read it."""
    file = path if shown is None else shown
    try:
        return mjcf.from_path(path)
    except Exception as err:
        text = " ".join(str(err).split()) or type(err).__name__
        raise RobotModelError(file, "", "MJCF that dm_control's PyMJCF can read (the world is "
                              "composed with it)", f"{type(err).__name__}: {text}") from None


def check_robot_file(path: str, shown: str | None = None) -> mujoco.MjModel:
    """The robot file ``path`` compiled (:func:`compile_robot_file`), held to the contract
    (:func:`check_robot_model`) and read as the world's composition reads it
    (:func:`read_robot_mjcf`); returns the compiled model. Errors name ``shown`` (default:
    ``path``: a robot's :attr:`~apf_mj.sim.robots.RobotModel.shown`)."""
    file = path if shown is None else shown
    model = compile_robot_file(path, file)
    check_robot_model(model, file)
    read_robot_mjcf(path, file)
    return model
