"""Robot geometry, limits and MuJoCo handles, read from the compiled model.

Nothing here is typed twice: the wheel radius, the track, the footprint and the servo limit come
from the MJCF file, so a changed model changes the controller's kinematics and the metrics with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from apf_mj.sim import motors, names
from apf_mj.sim.actuators import VelocityServo, servo_parameters
from apf_mj.sim.motors import Motor
from apf_mj.sim.robot_contract import chained_wheels

__all__ = ["RobotHandles", "robot_handles", "footprint_radius_m", "footprint_offset_m",
           "footprint_rectangle_m"]

_GEOM = mujoco.mjtObj.mjOBJ_GEOM
_BODY = mujoco.mjtObj.mjOBJ_BODY
_JOINT = mujoco.mjtObj.mjOBJ_JOINT
_ACTUATOR = mujoco.mjtObj.mjOBJ_ACTUATOR
_SENSOR = mujoco.mjtObj.mjOBJ_SENSOR
_SITE = mujoco.mjtObj.mjOBJ_SITE


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(model, kind, name)
    if index < 0:
        raise KeyError(f"model has no {kind.name[6:].lower()} named {name!r}")
    return int(index)


@dataclass(frozen=True)
class RobotHandles:
    """Indices into MjModel/MjData arrays and the robot's geometry, in SI units."""

    prefix: str
    base_body: int
    qpos_adr: int
    """Start of the free joint's 7 qpos entries (x, y, z, qw, qx, qy, qz)."""
    qvel_adr: int
    left_qpos: int
    right_qpos: int
    left_dof: int
    right_dof: int
    left_actuator: int
    right_actuator: int
    gyro_adr: int
    """Start of the 3 gyro readings in ``sensordata`` (site frame, rad/s)."""
    robot_geoms: tuple[int, ...]
    """Every collidable geom of the robot."""
    wheel_radius_m: float
    half_track_m: float
    """Half the distance between the wheels' mid-planes (paper A's b; paper B's L)."""
    footprint_radius_m: float
    """Radius of the footprint circle: centred on the symmetry axis, ``footprint_offset_m`` ahead
    of the base origin, it holds the whole robot seen from above."""
    footprint_offset_m: float
    """How far ahead of the base origin (the axle midpoint) the footprint circle is centred: the
    middle of the robot's extent along its symmetry axis (0 for a robot symmetric fore and aft)."""
    footprint_half_length_m: float
    """Half the length of the footprint rectangle: centred where the circle is, aligned with the
    base, it holds the whole robot seen from above (``footprint_half_width_m`` across)."""
    footprint_half_width_m: float
    """Half the width of the footprint rectangle (the robot's widest point from its axis)."""
    servo_limit_radps: float
    """The servo's velocity limit (rad/s): the largest speed a command can ask for."""
    top_wheel_radps: float
    """The fastest the servo really turns a wheel: its Velocity Limit or the motor's no-load
    speed, whichever is lower (57 rev/min at 11.1 V for the XL430, under its 60.7 rev/min
    limit). (v, omega) commands are scaled to this, so that a turn is never lost to
    saturation."""
    servo: VelocityServo
    """The servo's command path (unit and Velocity Limit from the model's custom numerics, else
    from its motor)."""
    control_point_offset_m: float = 0.0
    """Paper A's d: how far ahead of the axle the ``control_point`` site is (0 without one)."""
    lidar_site: int = -1
    """The ``lidar`` site (-1: the robot has no lidar)."""
    lidar_mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """The lidar's (x, y, yaw) in the base frame."""
    lidar_height_m: float = 0.0
    """The lidar's height above the floor at rest (its beams' plane)."""
    motor: Motor = motors.SHIPPED[motors.DEFAULT_MOTOR]
    """The wheels' motor (:mod:`apf_mj.sim.motors`): the one the model's ``motor`` text names,
    else the XL430; its encoder counts per revolution are the encoders'."""
    motor_name: str = motors.DEFAULT_MOTOR
    """Its name in the registry."""
    tyre_geoms: tuple[int, ...] = ()
    """Every tyre: the driven wheels' (left, right), then a skid-steer's chained wheels' (the
    run's floor friction is written into each)."""
    chained_joints: tuple[int, ...] = ()
    """A skid-steer's chained wheels (joints ``left_wheel_<suffix>``, ``right_wheel_<suffix>``,
    each held by a joint equality to its side's driven wheel); empty: one wheel a side."""
    effective_half_track_m: float = 0.0
    """Half the track the robot turns with: half the model's ``effective_track_m`` numeric, a
    skid-steer's effective track, or :attr:`half_track_m` without it (0 given: the same). Eq. 7
    of the command adapter, the odometry's Eq. 9 and the controllers' ``RobotInfo.half_track_m``
    use it."""

    def __post_init__(self) -> None:
        if not self.effective_half_track_m > 0.0:
            object.__setattr__(self, "effective_half_track_m", self.half_track_m)

    @property
    def wheel_separation_m(self) -> float:
        """Distance between the wheels (paper B's 2L)."""
        return 2.0 * self.half_track_m

    @property
    def effective_track_m(self) -> float:
        """The track the robot turns with (twice :attr:`effective_half_track_m`)."""
        return 2.0 * self.effective_half_track_m

    @property
    def skid_steer(self) -> bool:
        """True for a robot with more than one wheel a side (chained wheels)."""
        return bool(self.chained_joints)


def _geom_horizontal_reach(model: mujoco.MjModel, data: mujoco.MjData, geom: int,
                           origin: np.ndarray, rot: np.ndarray) -> float:
    """Farthest horizontal distance of a geom's points from ``origin`` (in the base frame)."""
    pos = rot.T @ (data.geom_xpos[geom] - origin)
    mat = rot.T @ data.geom_xmat[geom].reshape(3, 3)
    size = model.geom_size[geom]
    gtype = int(model.geom_type[geom])
    centre = math.hypot(pos[0], pos[1])
    if gtype == int(mujoco.mjtGeom.mjGEOM_SPHERE):
        return centre + size[0]
    if gtype in (int(mujoco.mjtGeom.mjGEOM_CYLINDER), int(mujoco.mjtGeom.mjGEOM_CAPSULE)):
        axis = mat[:, 2]
        reach = 0.0
        for sign in (-1.0, 1.0):
            end = pos + sign * size[1] * axis
            # the disc (or hemisphere) at each end reaches radius r in the horizontal plane
            reach = max(reach, math.hypot(end[0], end[1]) + size[0])
        if gtype == int(mujoco.mjtGeom.mjGEOM_CYLINDER):
            # tighter bound for a disc whose axis is horizontal: r along the horizontal direction
            # perpendicular to the axis only
            ax = axis[:2]
            if abs(axis[2]) < 1e-9 and np.linalg.norm(ax) > 0:
                perp = np.array([-ax[1], ax[0]]) / np.linalg.norm(ax)
                reach = 0.0
                for s1 in (-1.0, 1.0):
                    for s2 in (-1.0, 1.0):
                        corner = pos[:2] + s1 * size[1] * ax + s2 * size[0] * perp
                        reach = max(reach, float(np.hypot(*corner)))
        return reach
    if gtype == int(mujoco.mjtGeom.mjGEOM_ELLIPSOID):
        # the farthest of a dense set of surface points (1e-4 of the size or better)
        theta = np.linspace(0.0, np.pi, 91)[:, None]
        phi = np.linspace(0.0, 2.0 * np.pi, 181)[None, :]
        unit = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                         np.cos(theta) + 0.0 * phi], axis=-1).reshape(-1, 3)
        points = pos + (unit * size) @ mat.T
        return float(np.max(np.hypot(points[:, 0], points[:, 1])))
    if gtype == int(mujoco.mjtGeom.mjGEOM_BOX):
        reach = 0.0
        for sx in (-1, 1):
            for sy in (-1, 1):
                for sz in (-1, 1):
                    corner = pos + mat @ (size * np.array([sx, sy, sz]))
                    reach = max(reach, math.hypot(corner[0], corner[1]))
        return reach
    return centre + float(model.geom_rbound[geom])


def _geom_extent(model: mujoco.MjModel, data: mujoco.MjData, geom: int, origin: np.ndarray,
                 rot: np.ndarray) -> tuple[float, float, float, float]:
    """``(x_lo, x_hi, y_lo, y_hi)`` of a geom's points seen from above, in the base frame about
    ``origin`` (exact for spheres, capsules, cylinders, boxes and ellipsoids; other shapes by
    their bounding sphere)."""
    pos = rot.T @ (data.geom_xpos[geom] - origin)
    mat = rot.T @ data.geom_xmat[geom].reshape(3, 3)
    size = model.geom_size[geom]
    gtype = int(model.geom_type[geom])
    if gtype == int(mujoco.mjtGeom.mjGEOM_SPHERE):
        half = np.array([size[0], size[0]])
    elif gtype in (int(mujoco.mjtGeom.mjGEOM_CYLINDER), int(mujoco.mjtGeom.mjGEOM_CAPSULE)):
        axis = mat[:, 2]
        length = size[1] * np.abs(axis[:2])  # the segment between the end centres
        if gtype == int(mujoco.mjtGeom.mjGEOM_CYLINDER):  # a disc's horizontal half extent
            disc = size[0] * np.sqrt(np.clip(1.0 - axis[:2] ** 2, 0.0, 1.0))
        else:
            disc = np.array([size[0], size[0]])
        half = length + disc
    elif gtype == int(mujoco.mjtGeom.mjGEOM_BOX):
        half = np.abs(mat[:2, :]) @ size
    elif gtype == int(mujoco.mjtGeom.mjGEOM_ELLIPSOID):
        half = np.sqrt((mat[:2, :] * size) ** 2 @ np.ones(3))
    else:
        half = np.array([model.geom_rbound[geom]] * 2)
    return (float(pos[0] - half[0]), float(pos[0] + half[0]), float(pos[1] - half[1]),
            float(pos[1] + half[1]))


def footprint_rectangle_m(model: mujoco.MjModel, geoms: tuple[int, ...], base_body: int,
                          offset_m: float = 0.0) -> tuple[float, float]:
    """``(half_length, half_width)`` of the smallest rectangle aligned with ``base_body`` and
    centred ``offset_m`` ahead of its origin on its axis that holds ``geoms`` seen from above,
    at the model's rest pose."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[base_body].reshape(3, 3).copy()
    half_length = half_width = 0.0
    for g in geoms:
        x_lo, x_hi, y_lo, y_hi = _geom_extent(model, data, g, data.xpos[base_body], rot)
        half_length = max(half_length, x_hi - offset_m, offset_m - x_lo)
        half_width = max(half_width, y_hi, -y_lo)
    return half_length, half_width


def footprint_radius_m(model: mujoco.MjModel, geoms: tuple[int, ...], base_body: int,
                       offset_m: float = 0.0) -> float:
    """Footprint radius of ``geoms`` about the point ``offset_m`` ahead of ``base_body``'s
    origin, at the model's rest pose."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[base_body].reshape(3, 3).copy()
    centre = data.xpos[base_body] + rot @ np.array([offset_m, 0.0, 0.0])
    return max(_geom_horizontal_reach(model, data, g, centre, rot) for g in geoms)


def footprint_offset_m(model: mujoco.MjModel, geoms: tuple[int, ...], base_body: int) -> float:
    """Middle of the robot's extent along its x axis, relative to the base origin (m)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[base_body].reshape(3, 3)
    lo, hi = math.inf, -math.inf
    for g in geoms:
        pos = rot.T @ (data.geom_xpos[g] - data.xpos[base_body])
        reach = float(model.geom_rbound[g])
        lo = min(lo, pos[0] - reach)
        hi = max(hi, pos[0] + reach)
    middle = 0.5 * (lo + hi)
    return 0.0 if abs(middle) < 1e-9 else middle


def _site_offset(model: mujoco.MjModel, data: mujoco.MjData, base: int, name: str) -> float:
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    if site < 0:
        return 0.0
    rot = data.xmat[base].reshape(3, 3)
    return float((rot.T @ (data.site_xpos[site] - data.xpos[base]))[0])


def _site_mount(model: mujoco.MjModel, data: mujoco.MjData, base: int,
                site: int) -> tuple[float, float, float]:
    """A site's (x, y, yaw) in the base body's frame (zeros without the site)."""
    if site < 0:
        return (0.0, 0.0, 0.0)
    rot = data.xmat[base].reshape(3, 3)
    rel = rot.T @ (data.site_xpos[site] - data.xpos[base])
    srot = rot.T @ data.site_xmat[site].reshape(3, 3)
    return (float(rel[0]), float(rel[1]), float(math.atan2(srot[1, 0], srot[0, 0])))


def _numeric(model: mujoco.MjModel, name: str, default: float) -> float:
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if index < 0:
        return float(default)
    return float(model.numeric_data[model.numeric_adr[index]])


def _no_load_radps(model: mujoco.MjModel, *actuators: int) -> float:
    """The slower wheel's no-load speed: stall torque over the back-EMF damping (inf for an
    actuator without a force limit or damping)."""
    speeds = []
    for a in actuators:
        p = servo_parameters(model, a)
        speeds.append(p.no_load_speed_radps if p.back_emf_damping_nms > 0
                      and p.stall_torque_nm > 0 else math.inf)
    return min(speeds)


def robot_handles(model: mujoco.MjModel, prefix: str = "",
                  source: str = "the robot model") -> RobotHandles:
    """Look up the robot's elements (named as in :mod:`apf_mj.sim.names`, plus ``prefix``).

    The motor is the one the model names (:func:`apf_mj.sim.motors.model_motor`; ``source``,
    the file, is what an error about an unknown name names). The command's unit and limit are
    the model's ``servo_velocity_*`` numerics where it has them (a register set otherwise),
    else the motor's."""
    base = _id(model, _BODY, prefix + names.BASE_BODY)
    free = _id(model, _JOINT, prefix + names.BASE_FREEJOINT)
    left_j = _id(model, _JOINT, prefix + names.LEFT_WHEEL_JOINT)
    right_j = _id(model, _JOINT, prefix + names.RIGHT_WHEEL_JOINT)
    left_g = _id(model, _GEOM, prefix + names.LEFT_WHEEL_GEOM)
    right_g = _id(model, _GEOM, prefix + names.RIGHT_WHEEL_GEOM)
    gyro = _id(model, _SENSOR, prefix + names.GYRO_SENSOR)
    left_a = _id(model, _ACTUATOR, prefix + names.LEFT_ACTUATOR)
    right_a = _id(model, _ACTUATOR, prefix + names.RIGHT_ACTUATOR)

    # every collidable geom in the robot's subtree
    robot_bodies = {base}
    for body in range(model.nbody):
        parent = body
        while parent > 0:
            if parent == base:
                robot_bodies.add(body)
                break
            parent = int(model.body_parentid[parent])
    geoms = tuple(
        g for g in range(model.ngeom)
        if int(model.geom_bodyid[g]) in robot_bodies
        and (model.geom_contype[g] or model.geom_conaffinity[g])
    )
    offset = footprint_offset_m(model, geoms, base)
    half_length, half_width = footprint_rectangle_m(model, geoms, base, offset)
    motor_name, motor = motors.model_motor(model, prefix, source)
    servo = VelocityServo(
        _numeric(model, prefix + names.SERVO_UNIT_NUMERIC, motor.unit_rpm),
        int(round(_numeric(model, prefix + names.SERVO_LIMIT_NUMERIC, motor.limit_units))),
    )
    lidar = mujoco.mj_name2id(model, _SITE, prefix + names.LIDAR_SITE)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[base].reshape(3, 3)
    left_y = (rot.T @ (data.geom_xpos[left_g] - data.xpos[base]))[1]
    right_y = (rot.T @ (data.geom_xpos[right_g] - data.xpos[base]))[1]
    half_track = float(abs(left_y - right_y) / 2.0)
    chained = tuple(j for _, j in chained_wheels(model, prefix))
    tyres = (left_g, right_g, *(
        int(mujoco.mj_name2id(model, _GEOM, names.tire_geom(mujoco.mj_id2name(model, _JOINT, j))))
        for j in chained))
    effective = 0.5 * _numeric(model, prefix + names.EFFECTIVE_TRACK_NUMERIC, 2.0 * half_track)
    return RobotHandles(
        prefix=prefix,
        base_body=base,
        qpos_adr=int(model.jnt_qposadr[free]),
        qvel_adr=int(model.jnt_dofadr[free]),
        left_qpos=int(model.jnt_qposadr[left_j]),
        right_qpos=int(model.jnt_qposadr[right_j]),
        left_dof=int(model.jnt_dofadr[left_j]),
        right_dof=int(model.jnt_dofadr[right_j]),
        left_actuator=left_a,
        right_actuator=right_a,
        gyro_adr=int(model.sensor_adr[gyro]),
        robot_geoms=geoms,
        wheel_radius_m=float(model.geom_size[left_g, 0]),
        half_track_m=half_track,
        footprint_radius_m=footprint_radius_m(model, geoms, base, offset),
        footprint_offset_m=offset,
        footprint_half_length_m=half_length,
        footprint_half_width_m=half_width,
        servo_limit_radps=servo.limit_radps,
        top_wheel_radps=min(servo.limit_radps, _no_load_radps(model, left_a, right_a)),
        servo=servo,
        control_point_offset_m=_site_offset(model, data, base, prefix + names.CONTROL_POINT_SITE),
        lidar_site=lidar,
        lidar_mount=_site_mount(model, data, base, lidar),
        lidar_height_m=float(data.site_xpos[lidar][2]) if lidar >= 0 else 0.0,
        motor=motor,
        motor_name=motor_name,
        tyre_geoms=tuple(g for g in tyres if g >= 0),
        chained_joints=chained,
        effective_half_track_m=half_track if effective == half_track else effective,
    )
