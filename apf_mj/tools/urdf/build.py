"""``import_urdf``: a URDF made into a robot file of the robot contract (``docs/robots.md``,
:mod:`apf_mj.sim.robot_contract`), through MuJoCo's own URDF compiler and MjSpec edits.

MuJoCo parses the URDF (:mod:`.source`); its meshes are resolved (:mod:`.meshes`); the parts are
found at rest (:mod:`.layout`); then the spec is edited, not written from a template:

- the root link becomes the body ``base``, with the free joint ``base_freejoint``, its origin
  moved to the middle of the axle and its height to the wheels' radius (the floor at z = 0);
- the drive joints become ``left_wheel`` and ``right_wheel`` (turned round where their axis
  points right), each with a thin ellipsoid tyre on its mid-plane (``left_wheel_tire``,
  ``right_wheel_tire``: one contact under the axle, as ``ddmr_xl430``'s) and a velocity servo
  of the motor (``left_servo``, ``right_servo``: :mod:`.motor`); the wheels' own collision
  geometry is kept as their look;
- a side's other wheels (a skid-steer's) are chained to its driven one, the base's origin
  put in the middle of the wheels and the effective track measured (:mod:`.skid`);
- the casters' contacts are made frictionless (``condim`` 1, friction 0, contact priority);
- the IMU link becomes the site ``imu`` with the ``gyro`` (at the base's origin where the URDF
  has none), the scan link the site ``lidar`` (its heading kept, its roll and pitch dropped);
- the servo's command unit and limit are the custom numerics, the time step and solver those of
  the built-in robots, and every element is named.

The links stay bodies (MuJoCo's ``fusestatic`` writes frames, which dm_control's PyMJCF, the
world's composer, cannot read); a link without an ``<inertial>`` weighs nothing, as in the URDF.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

import apf_mj.tools.urdf.layout as layout
import apf_mj.tools.urdf.skid as skid
from apf_mj.errors import UsageError, Worded, one_line
from apf_mj.io import prepare_output_dir, write_text_atomic
from apf_mj.sim import motors, names
from apf_mj.tools.urdf.meshes import (
    MissingMesh,
    mesh_file_name,
    mesh_folder,
    missing_warning,
    resolve_meshes,
    stand_in_boxes,
)
from apf_mj.tools.urdf.motor import add_servo, motor_named
from apf_mj.tools.urdf.source import UrdfSource, read_urdf

__all__ = ["UrdfImport", "import_urdf"]

_G = mujoco.mjtGeom
_TYRE_HALF_WIDTH_M = 0.002
_TYRE_FRICTION = [1.0, 0.005, 0.0001]
_SOLREF = [0.005, 1.0]
_SOLIMP = [0.95, 0.99, 0.001, 0.5, 2.0]
_CASTER_SOLREF = [0.02, 1.0]
_VISUAL_GROUP = 2
#: Collision geoms of a link that has a look of its own: hidden in the viewer and the videos.
_HIDDEN_GROUP = 3


@dataclass(frozen=True)
class UrdfImport:
    """What :func:`import_urdf` wrote and read."""

    out: Path
    robot: str
    """The model's name (the URDF's ``<robot name>``)."""
    left_wheel: str
    right_wheel: str
    """The URDF joints driven as the wheels."""
    wheel_radius_m: float
    track_m: float
    """The distance between the driven tyres' mid-planes."""
    mass_kg: float
    motor: str
    casters: tuple[str, ...]
    """The links whose contacts were made frictionless."""
    imu_link: str | None
    lidar_link: str | None
    missing_meshes: tuple[MissingMesh, ...] = ()
    warnings: tuple[str, ...] = field(default=())
    """Lines for the user (:class:`~apf_mj.errors.Worded`: they may name arguments)."""
    chained: tuple[tuple[str, str], ...] = ()
    """A skid-steer's other wheels: ``(URDF joint, the robot file's joint)``, each chained to
    its side's driven wheel (empty: a differential drive)."""
    effective_track_m: float | None = None
    """A skid-steer's effective track, measured by its spin test (None: a differential
    drive, whose track is its wheels' spacing)."""

    @property
    def skid_steer(self) -> bool:
        """True where wheels are chained (a skid-steer)."""
        return bool(self.chained)


def _mujoco_words(err: Exception) -> str:
    return "; ".join(line.strip() for line in str(err).splitlines() if line.strip()) \
        or type(err).__name__


def _parse(source: UrdfSource) -> mujoco.MjSpec:
    try:
        spec = mujoco.MjSpec.from_string(source.text)
    except Exception as err:  # MuJoCo's ValueError
        raise source.error("MuJoCo's URDF compiler: {why}", why=_mujoco_words(err)) \
            from None
    spec.modelname = source.name
    return spec


def _root(spec: mujoco.MjSpec, source: UrdfSource) -> mujoco.MjsBody:
    roots = list(spec.worldbody.bodies)
    if len(roots) != 1:
        raise source.error("expected one root link, got {roots}",
                          roots=", ".join(b.name for b in roots) or "none")
    root = roots[0]
    kinds = [j.type for j in root.joints]
    if any(k != mujoco.mjtJoint.mjJNT_FREE for k in kinds):
        raise source.error("root link {link}: expected no joint to the world, or a "
                          "floating one", link=repr(root.name))
    return root


#: What a link on a joint weighs where the URDF gives it neither an inertial nor a geom.
_BARE_MASS_KG, _BARE_INERTIA_KGM2 = 1e-3, 1e-7


def _weigh_bare_links(spec: mujoco.MjSpec) -> None:
    """A URDF link without ``<inertial>`` weighs nothing, which MuJoCo refuses of a body on a
    joint: one with no collision geom either is given :data:`_BARE_MASS_KG` (with some,
    MuJoCo weighs them; a look weighs nothing). The root, on a URDF's floating joint, is held
    by the links fixed to it."""
    for body in list(spec.bodies)[1:]:
        moves = [j for j in body.joints if j.type != mujoco.mjtJoint.mjJNT_FREE]
        if moves and not body.explicitinertial and not any(_collides(g) for g in body.geoms):
            body.explicitinertial = True
            body.mass = _BARE_MASS_KG
            body.inertia = [_BARE_INERTIA_KGM2] * 3


def _compile(spec: mujoco.MjSpec, source: UrdfSource) -> mujoco.MjModel:
    try:
        return spec.copy().compile()
    except Exception as err:
        raise source.error("MuJoCo cannot compile it: {why}", why=_mujoco_words(err)) \
            from None


def _rest(spec: mujoco.MjSpec, source: UrdfSource, root: mujoco.MjsBody) -> layout.Rest:
    model = _compile(spec, source)
    return layout.Rest(model, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root.name))


def _collides(geom: mujoco.MjsGeom) -> bool:
    return bool(geom.contype or geom.conaffinity)


def _name_geoms(spec: mujoco.MjSpec) -> None:
    """Name every geom ``<link>_collision`` or ``<link>_visual`` (numbered from the second)."""
    taken = {g.name for g in spec.geoms if g.name}
    for geom in spec.geoms:
        if geom.name:
            continue
        stem = f"{geom.parent.name}_{'collision' if _collides(geom) else 'visual'}"
        name, n = stem, 1
        while name in taken:
            n += 1
            name = f"{stem}_{n}"
        geom.name = name
        taken.add(name)


#: Names the contract gives (or the testbed reserves), by kind: a URDF element that has one
#: and is not that element is renamed ``<name>_urdf``.
_CONTRACT_NAMES = {
    "body": {names.BASE_BODY},
    "joint": {names.BASE_FREEJOINT, names.LEFT_WHEEL_JOINT, names.RIGHT_WHEEL_JOINT},
    "geom": {names.LEFT_WHEEL_GEOM, names.RIGHT_WHEEL_GEOM, names.FLOOR_GEOM},
    "site": {names.BASE_SITE, names.LIDAR_SITE, names.CONTROL_POINT_SITE, names.GOAL_SITE},
}


def _clear_names(spec: mujoco.MjSpec) -> None:
    """Rename the URDF's elements that have a name of :data:`_CONTRACT_NAMES` (``<name>_urdf``)
    or the obstacles' prefix, and joints named as a chained wheel (``urdf_<name>``); the
    importer then names its own."""
    kinds = {"body": list(spec.bodies)[1:], "joint": spec.joints, "geom": spec.geoms,
             "site": spec.sites}
    for kind, elements in kinds.items():
        for element in elements:
            if element.name in _CONTRACT_NAMES[kind]:
                element.name = f"{element.name}_urdf"
            if element.name.startswith(names.OBSTACLE_PREFIX) or (
                    kind == "joint" and names.chained_wheel_side(element.name) is not None):
                element.name = f"urdf_{element.name}"  # (a chained wheel's: the importer's)


def _quat_z_to(vector: np.ndarray) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, np.asarray(vector, dtype=float))
    return quat.tolist()


def _yaw_quat(rot: np.ndarray) -> list[float]:
    yaw = math.atan2(float(rot[1, 0]), float(rot[0, 0]))
    return [math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)]


def _rigid_bodies(body: mujoco.MjsBody) -> list[mujoco.MjsBody]:
    """``body`` and the bodies fixed to it (its descendants through no joint)."""
    out = [body]
    for child in body.bodies:
        if not child.joints:
            out.extend(_rigid_bodies(child))
    return out


def _make_wheel(spec: mujoco.MjSpec, rest: layout.Rest, wheel: layout.Wheel,
                body: mujoco.MjsBody, joint: mujoco.MjsJoint,
                names_: tuple[str, str, str | None], skid_steer: bool) -> None:
    """Make ``joint`` the wheel ``names_`` (joint, tyre, servo; no servo: a chained wheel,
    free on its bearing): its axis pointing left, its servo, its tyre (a skid-steer's soft,
    :mod:`.skid`); the URDF's collision geometry of the wheel is kept as its look."""
    joint_name, tyre_name, servo_name = names_
    joint.name = joint_name
    axis = np.asarray(joint.axis, dtype=float) * wheel.axis_sign
    axis = axis / np.linalg.norm(axis)
    joint.axis = axis
    if servo_name is None:
        skid.free_wheel(joint)
    else:
        add_servo(spec, servo_name, joint)
    geoms = [g for b in _rigid_bodies(body) for g in b.geoms]
    looks = [g for g in geoms if not _collides(g)]
    for geom in [g for g in geoms if _collides(g)]:
        if looks:
            spec.delete(geom)
        else:  # the tyre's shape as the URDF has it, drawn only
            geom.contype = geom.conaffinity = 0
            geom.group = _VISUAL_GROUP
            geom.density = 0.0
            geom.name = geom.name.replace("_collision", "_visual")
    pos, rot = rest.frame(mujoco.mj_name2id(rest.model, mujoco.mjtObj.mjOBJ_BODY, wheel.body))
    centre = rot.T @ (np.asarray(wheel.centre) - pos)
    body.add_geom(
        name=tyre_name, type=_G.mjGEOM_ELLIPSOID,
        size=[wheel.radius_m, wheel.radius_m, _TYRE_HALF_WIDTH_M], pos=centre.tolist(),
        quat=_quat_z_to(axis), priority=1, condim=3, friction=_TYRE_FRICTION, solref=_SOLREF,
        solimp=list(skid.TYRE_SOLIMP) if skid_steer else _SOLIMP,
        margin=skid.TYRE_MARGIN_M if skid_steer else 0.0,
        density=0.0 if body.explicitinertial else 1000.0,
        rgba=[0.1, 0.1, 0.1, 1.0], group=_HIDDEN_GROUP if looks else 0)


def _contacts(spec: mujoco.MjSpec, casters: set[str], massless: set[str]) -> None:
    """Contact settings of the robot's geoms: casters frictionless, the rest as the built-in
    robots'; looks drawn in group 2, collision geoms hidden where their link has a look."""
    looks = {g.parent.name for g in spec.geoms if not _collides(g)}
    for geom in spec.geoms:
        body = geom.parent.name
        if body in massless:
            geom.density = 0.0
        if not _collides(geom):
            geom.group = _VISUAL_GROUP
            geom.density = 0.0
            continue
        geom.group = _HIDDEN_GROUP if body in looks else 0
        if geom.name in casters:
            geom.condim, geom.priority = 1, 1
            geom.friction = [0.0, 0.0, 0.0]
            geom.solref = _CASTER_SOLREF
        else:
            geom.condim = 3
            geom.solref = _SOLREF
        geom.solimp = _SOLIMP


def _move_base(root: mujoco.MjsBody, origin: np.ndarray, height_m: float) -> None:
    """Put the base's origin at ``origin`` (root frame), ``height_m`` above the floor."""
    root.pos = [0.0, 0.0, height_m]
    root.quat = [1.0, 0.0, 0.0, 0.0]
    for child in (*root.bodies, *root.geoms, *root.sites, *root.cameras, *root.lights):
        child.pos = np.asarray(child.pos) - origin
    if root.explicitinertial:
        root.ipos = np.asarray(root.ipos) - origin


def _header(source: UrdfSource, result: dict, motor: motors.Motor, stand_ins: int) -> str:
    chained = result["chained"]
    where = ("at the wheels' centre height, in the middle of the wheels" if chained else
             "on the axle, midway between the wheels")
    lines = [
        f"{source.name}: imported by apf-mj robot import from {source.path.name}, through "
        "MuJoCo's URDF compiler and MjSpec edits (apf_mj/tools/urdf).",
        f"wheels: {result['left_wheel']} (left), {result['right_wheel']} (right); radius "
        f"{result['wheel_radius_m']:.4f} m, track {result['track_m']:.4f} m (their collision "
        f"geometry); base origin {where}.",
    ]
    if chained:
        lines += [
            "a skid-steer: " + ", ".join(f"{urdf} ({mine})" for urdf, mine in chained)
            + " chained 1:1 to their side's driven wheel (a joint equality each), the "
            "side's one motor on the driven wheel; soft tyres, as the built-in jackal's.",
            f"effective track {result['effective_track_m']:.4f} m: measured by the spin test "
            f"(apf_mj/tools/spin.py) at {skid.SPIN_SPEED_FRACTION:.0%} of the top wheel speed."]
    lines += [
        f"casters (frictionless contacts): {', '.join(result['casters']) or 'none'}.",
        f"imu site: {result['imu_link'] or 'none in the URDF: the base origin'}; lidar site: "
        f"{result['lidar_link'] or 'none'}.",
        f"motor: {motor.description}.",
    ]
    if stand_ins:
        lines.append(f"{stand_ins} link(s) whose collision meshes were not found collide as "
                     "the box of their inertia.")
    text = "\n  ".join(lines).replace("--", "- -")
    return f"\n  {text}\n"


def _check_out(out: str | os.PathLike[str]) -> Path:
    path = Path(os.fspath(out)).expanduser()
    if path.suffix.lower() != ".xml":
        raise UsageError.about("out", "expected a file name ending in .xml, got {got!r}",
                               got=os.fspath(out))
    if path.is_dir():
        raise UsageError.about("out", "expected a file, got the folder {got!r}",
                               got=os.fspath(out))
    return path


def _loose_warning(source: UrdfSource, loose: list[str]) -> str:
    many = len(loose) > 1
    return Worded("{urdf_file}: {joints}: not driven and carrying no caster, {they} only as "
                  "the robot's motion moves {them}", urdf_file=one_line(source.shown),
                  joints=one_line(source.joint_list(tuple(loose))),
                  they="they move" if many else "it moves", them="them" if many else "it")


def _casters(rest: layout.Rest, wheels: tuple[layout.Wheel, ...]) -> set[str]:
    """The collision geoms, the wheels' excepted, that reach the floor the wheels stand on."""
    m = rest.model
    floor_z = float(np.mean([w.centre[2] - w.radius_m for w in wheels]))
    gap = max(layout.CASTER_GAP_M, 0.05 * min(w.radius_m for w in wheels))
    wheel_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, w.body) for w in wheels]
    return {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in rest.collision_geoms()
            if not any(rest.below(int(m.geom_bodyid[g]), w) for w in wheel_ids)
            and layout.lowest_z_m(rest, g) < floor_z + gap}


def _sensors_and_options(spec: mujoco.MjSpec, motor_name: str, skid_steer: bool) -> None:
    """The gyro on ``imu``, the wheels' servos of ``motor_name`` (with its ``motor`` text), and
    the built-in robots' time step and solver (a skid-steer's impratio the jackal's)."""
    spec.add_sensor(name=names.GYRO_SENSOR, type=mujoco.mjtSensor.mjSENS_GYRO,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=names.BASE_SITE)
    motors.apply_motor(spec, motor_name)
    spec.option.timestep = 0.005
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = skid.IMPRATIO if skid_steer else 10.0
    spec.compiler.autolimits = True


@dataclass
class _Parts:
    """What the URDF's compilation at rest says its parts are (:func:`_find_parts`)."""

    source: UrdfSource
    spec: mujoco.MjSpec
    root: mujoco.MjsBody
    rest: layout.Rest
    drive: layout.Drive
    wheels: tuple[layout.Wheel, layout.Wheel]
    """The driven wheels, left and right."""
    chained: tuple[tuple[str, layout.Wheel], ...]
    """``(side, wheel)`` of a skid-steer's other wheels."""
    missing: tuple[MissingMesh, ...]
    stand_ins: int
    casters: set[str]
    loose: list[str]
    imu: str | None
    lidar: str | None
    massless: set[str]


def _measure_chained(source: UrdfSource, rest: layout.Rest, drive: layout.Drive,
                     wheels: tuple[layout.Wheel, layout.Wheel]
                     ) -> tuple[tuple[str, layout.Wheel], ...]:
    """The chained wheels measured; each of its side's driven wheel's radius within 1 % (the
    chain turns them 1:1), else a :class:`~apf_mj.errors.UsageError`."""
    out = []
    for side, joint in drive.chained:
        wheel = layout.measure_wheel(source, rest, joint)
        driven = wheels[0] if side == "left" else wheels[1]
        if not math.isclose(wheel.radius_m, driven.radius_m, rel_tol=0.01):
            raise source.error("wheel joint {joint}: radius {radius} m, the driven {driven}'s "
                               "{driven_radius} m: a skid-steer's wheels of a side turn "
                               "together (1:1), so they must be alike within 1 %",
                               joint=repr(joint), radius=f"{wheel.radius_m:.4f}",
                               driven=repr(driven.joint),
                               driven_radius=f"{driven.radius_m:.4f}")
        out.append((side, wheel))
    return tuple(out)


def _find_parts(source: UrdfSource, folder: Path | None, left_wheel: str | None,
                right_wheel: str | None, lidar_link: str | None,
                imu_link: str | None) -> _Parts:
    """Parse the URDF and find its parts (see the module); nothing edited yet but the
    bare links' mass, the meshes' paths, the geoms' names and stand-ins."""
    spec = _parse(source)
    _weigh_bare_links(spec)
    missing = resolve_meshes(spec, source.path.parent, folder)
    _name_geoms(spec)
    root = _root(spec, source)
    rest = _rest(spec, source, root)
    drive = layout.find_drive(source, rest, left_wheel, right_wheel)
    wheels = (layout.measure_wheel(source, rest, drive.left),
              layout.measure_wheel(source, rest, drive.right))
    chained = _measure_chained(source, rest, drive, wheels)
    every = (*wheels, *(w for _, w in chained))
    stand_ins = stand_in_boxes(spec, rest, missing, {w.body for w in every})
    if stand_ins:
        rest = _rest(spec, source, root)
    casters = _casters(rest, every)
    return _Parts(
        source=source, spec=spec, root=root, rest=rest, drive=drive, wheels=wheels,
        chained=chained, missing=missing, stand_ins=stand_ins, casters=casters,
        loose=layout.free_joints(rest, drive.joints, casters),
        imu=layout.find_link(source, rest, imu_link, layout.IMU_LINKS, layout.IMU_WORDS,
                             "imu_link"),
        lidar=layout.find_link(source, rest, lidar_link, layout.LIDAR_LINKS,
                               layout.LIDAR_WORDS, "lidar_link"),
        massless={b.name for b in spec.bodies[1:] if not b.explicitinertial and not b.joints})


def _base_origin(parts: _Parts) -> np.ndarray:
    """Where the base's origin goes (root frame): midway between the driven wheels, and for a
    skid-steer in the middle of its wheels' span along x."""
    origin = 0.5 * (np.asarray(parts.wheels[0].centre) + np.asarray(parts.wheels[1].centre))
    if parts.chained:
        xs = [w.centre[0] for w in (*parts.wheels, *(w for _, w in parts.chained))]
        origin[0] = 0.5 * (min(xs) + max(xs))
    return origin


def _edit(parts: _Parts, motor_name: str) -> dict[str, str]:
    """Edit the spec into the robot file (see the module); returns the chained wheels' names
    (URDF joint -> the file's)."""
    spec, root, rest, m = parts.spec, parts.root, parts.rest, parts.rest.model
    skid_steer = bool(parts.chained)
    origin = _base_origin(parts)
    height = float(np.mean([w.radius_m for w in parts.wheels]))  # the axle above the floor
    sites = {}
    for link, site in ((parts.imu, names.BASE_SITE), (parts.lidar, names.LIDAR_SITE)):
        if link is not None:
            sites[site] = rest.frame(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, link))

    # the edits, from here on the spec only
    _contacts(spec, parts.casters, parts.massless)
    chained_names = skid.chained_names(parts.drive.chained)
    wheels = [(w, spec.body(w.body), spec.joint(w.joint), side) for w, side in zip(
        parts.wheels, ((names.LEFT_WHEEL_JOINT, names.LEFT_WHEEL_GEOM, names.LEFT_ACTUATOR),
                       (names.RIGHT_WHEEL_JOINT, names.RIGHT_WHEEL_GEOM,
                        names.RIGHT_ACTUATOR)), strict=True)]
    wheels += [(w, spec.body(w.body), spec.joint(w.joint), (chained_names[w.joint],
                names.tire_geom(chained_names[w.joint]), None)) for _, w in parts.chained]
    _clear_names(spec)
    root.name = names.BASE_BODY
    free = next(iter(root.joints), None)
    if free is None:
        free = root.add_freejoint()
    free.name = names.BASE_FREEJOINT
    _move_base(root, origin, height)
    for wheel, body, joint, side in wheels:
        _make_wheel(spec, rest, wheel, body, joint, side, skid_steer)
    skid.add_chains(spec, chained_names)
    imu_pos = sites[names.BASE_SITE][0] - origin if parts.imu is not None else np.zeros(3)
    root.add_site(name=names.BASE_SITE, pos=imu_pos.tolist(), size=[0.005, 0.0, 0.0])
    if parts.lidar is not None:
        pos, rot = sites[names.LIDAR_SITE]
        root.add_site(name=names.LIDAR_SITE, pos=(pos - origin).tolist(),
                      quat=_yaw_quat(rot), size=[0.005, 0.0, 0.0])
    _sensors_and_options(spec, motor_name, skid_steer)
    return chained_names


def _checked(parts: _Parts, out: str | os.PathLike[str]) -> mujoco.MjModel:
    """The spec compiled and held to the robot contract."""
    from apf_mj.sim.robot_contract import check_robot_model

    model = _compile(parts.spec, parts.source)
    check_robot_model(model, os.fspath(out))
    return model


def _effective_track(parts: _Parts, model: mujoco.MjModel, out: str | os.PathLike[str]
                     ) -> float:
    """A skid-steer's effective track, measured by its spin test (:mod:`.skid`) and written
    as the ``effective_track_m`` numeric."""
    from apf_mj.sim.robot import robot_handles

    track = skid.measure_track(parts.spec.to_xml(), parts.source,
                               robot_handles(model).top_wheel_radps)
    track = round(track, 4)  # 0.1 mm
    parts.spec.add_numeric(name=names.EFFECTIVE_TRACK_NUMERIC, data=[track])
    return track


def _write(parts: _Parts, out_path: Path) -> None:
    """The spec written to ``out_path`` (its meshes named relative to its folder), once
    dm_control's PyMJCF, the world's composer, has read it."""
    from dm_control import mjcf

    spec = parts.spec
    target = Path(os.path.abspath(out_path))
    spec.modelfiledir = str(target.parent)  # where the meshes' relative paths start
    for mesh in spec.meshes:
        mesh.file = mesh_file_name(Path(mesh.file), target.parent)
    xml = spec.to_xml()
    try:
        mjcf.from_xml_string(xml, model_dir=str(target.parent) if spec.meshes else None)
    except Exception as err:  # what the world's composer would say
        raise parts.source.error("its import is MJCF dm_control cannot read: {why}",
                                 why=_mujoco_words(err)) from None
    prepare_output_dir(target.parent, "out")
    write_text_atomic(target, xml)


def import_urdf(urdf: str | os.PathLike[str], out: str | os.PathLike[str], *,
                left_wheel: str | None = None, right_wheel: str | None = None,
                motor: str | None = None, lidar_link: str | None = None,
                imu_link: str | None = None,
                mesh_dir: str | os.PathLike[str] | None = None) -> UrdfImport:
    """Import the URDF file ``urdf`` as the robot file ``out`` (``.../NAME.xml``; its folder is
    made) and return what was read (see the module for what is done).

    ``left_wheel``/``right_wheel``: the joints to drive (default: the continuous joint on each
    side, or the side's front-most where it has several: a skid-steer, the others chained to
    it); ``motor``: a registered motor (:mod:`apf_mj.sim.motors`; default: the XL430);
    ``lidar_link``/``imu_link``: the links of the scan and the gyro (default: found by name);
    ``mesh_dir``: where ``package://`` meshes are (:mod:`~apf_mj.tools.urdf.meshes`).
    A :class:`~apf_mj.errors.UsageError` (one line naming the URDF and what to pass) where a
    wheel is missing or a choice is ambiguous; nothing is written then.
    """
    from apf_mj.sim.robot import robot_handles

    out_path = _check_out(out)
    folder = mesh_folder(mesh_dir)
    the_motor = motor_named(motor)
    source = read_urdf(urdf)
    parts = _find_parts(source, folder, left_wheel, right_wheel, lidar_link, imu_link)
    chained_names = _edit(parts, the_motor)
    model = _checked(parts, out)
    effective = None
    if parts.chained:
        effective = _effective_track(parts, model, out)
        model = _checked(parts, out)
    handles = robot_handles(model)
    m = parts.rest.model
    caster_links = tuple(sorted({parts.rest.body_name(int(m.geom_bodyid[mujoco.mj_name2id(
        m, mujoco.mjtObj.mjOBJ_GEOM, g)])) for g in parts.casters}))
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.BASE_BODY)
    found = dict(left_wheel=parts.drive.left, right_wheel=parts.drive.right,
                 wheel_radius_m=handles.wheel_radius_m, track_m=handles.wheel_separation_m,
                 casters=caster_links, imu_link=parts.imu, lidar_link=parts.lidar,
                 chained=tuple(chained_names.items()), effective_track_m=effective)
    parts.spec.comment = _header(source, found, motors.get_motor(the_motor), parts.stand_ins)
    _write(parts, out_path)
    warnings = ([missing_warning(source, parts.missing, folder)] if parts.missing else []) + \
        ([_loose_warning(source, parts.loose)] if parts.loose else [])
    return UrdfImport(out=out_path, robot=source.name, mass_kg=float(model.body_subtreemass[base]),
                      motor=the_motor, missing_meshes=parts.missing, warnings=tuple(warnings),
                      **found)
