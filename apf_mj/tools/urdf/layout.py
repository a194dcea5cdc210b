"""What an imported URDF's parts are, read from MuJoCo's compilation of it at rest: the drive
wheels, their radius and mid-planes, the casters, and the IMU and scan links.

Everything is measured in the frame of the URDF's root link (x forward, y left, z up, as
REP 103 has it), with every joint at zero:

- **wheels**: the continuous joints whose axis lies across the base (along y) and that hang
  from the base through fixed joints only (a caster's wheel hangs from its swivel); left and
  right by their side of the base (y > 0 is left). One a side is the side's driven wheel (the
  one given, else the side's only one, else its front-most); a side's others are chained to
  it, a skid-steer's (:class:`Drive`). A wheel's radius and mid-plane come from
  its collision geometry (a cylinder, sphere, capsule or ellipsoid about the axle, or a mesh's
  vertices), else from the axle's height above a ``*footprint`` root link (REP 120 puts it on
  the floor);
- **the floor**: the wheels' lowest points;
- **casters**: collision geoms other than the wheels' whose lowest point is within
  :data:`CASTER_GAP_M` (or 5 % of the wheel radius) of the floor, on fixed links or on swivel
  joints;
- **the IMU and the scan links**: a link given by name, else the first of
  :data:`IMU_LINKS` / :data:`LIDAR_LINKS` the URDF has, else the one link whose name holds
  one of the words of :data:`IMU_WORDS` / :data:`LIDAR_WORDS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from apf_mj.errors import Argument, did_you_mean
from apf_mj.tools.urdf.source import UrdfSource

__all__ = ["CASTER_GAP_M", "IMU_LINKS", "IMU_WORDS", "LIDAR_LINKS", "LIDAR_WORDS", "Drive",
           "Rest", "Wheel", "find_drive", "find_link", "free_joints", "lowest_z_m",
           "measure_wheel"]

#: How close to the floor a geom's lowest point must come to be a caster (m), at least.
CASTER_GAP_M: float = 0.003
#: Link names taken for the IMU, in order of preference.
IMU_LINKS: tuple[str, ...] = ("imu_link", "imu", "imu_frame", "base_imu", "imu_sensor_link")
IMU_WORDS: tuple[str, ...] = ("imu",)
#: Link names taken for the 2D lidar, in order of preference.
LIDAR_LINKS: tuple[str, ...] = (
    "base_scan", "laser", "lidar", "scan", "laser_link", "lidar_link", "base_laser",
    "base_laser_link", "laser_frame", "front_laser", "hokuyo_link", "rplidar_link",
    "lds_link", "scan_link")
LIDAR_WORDS: tuple[str, ...] = ("scan", "laser", "lidar", "hokuyo", "rplidar", "lds", "sick")
#: A wheel's axle lies within this angle of the base's y axis.
_AXLE_TOLERANCE_RAD = math.radians(20.0)
#: A side's front-most wheel is ahead of its others by this much at least (m), or none is.
_AHEAD_M = 1e-3

_G = mujoco.mjtGeom


class Rest:
    """A compiled URDF at rest (every joint at zero), poses in its root link's frame."""

    def __init__(self, model: mujoco.MjModel, root: int) -> None:
        self.model = model
        self.root = root
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        self.data = data
        self._rot = data.xmat[root].reshape(3, 3).copy()
        self._origin = data.xpos[root].copy()

    def point(self, world: np.ndarray) -> np.ndarray:
        """A world point in the root frame."""
        return self._rot.T @ (np.asarray(world) - self._origin)

    def vector(self, world: np.ndarray) -> np.ndarray:
        """A world direction in the root frame."""
        return self._rot.T @ np.asarray(world)

    def frame(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        """A body's position and rotation matrix in the root frame."""
        return (self.point(self.data.xpos[body]),
                self._rot.T @ self.data.xmat[body].reshape(3, 3))

    def geom_frame(self, geom: int) -> tuple[np.ndarray, np.ndarray]:
        """A geom's position and rotation matrix in the root frame."""
        return (self.point(self.data.geom_xpos[geom]),
                self._rot.T @ self.data.geom_xmat[geom].reshape(3, 3))

    def body_name(self, body: int) -> str:
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, body) or f"#{body}"

    def rigid_to(self, body: int, ancestor: int) -> bool:
        """``body`` is ``ancestor`` or hangs from it through bodies without joints."""
        while body != ancestor:
            if body <= 0 or self.model.body_jntnum[body] > 0:
                return False
            body = int(self.model.body_parentid[body])
        return True

    def below(self, body: int, ancestor: int) -> bool:
        """``body`` is in ``ancestor``'s subtree."""
        while body > 0:
            if body == ancestor:
                return True
            body = int(self.model.body_parentid[body])
        return False

    def collision_geoms(self) -> list[int]:
        m = self.model
        return [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]

    def mesh_points(self, geom: int) -> np.ndarray:
        """A mesh geom's vertices in the root frame."""
        m = self.model
        mesh = int(m.geom_dataid[geom])
        start, count = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
        pos, rot = self.geom_frame(geom)
        return pos + m.mesh_vert[start:start + count] @ rot.T


@dataclass(frozen=True)
class Wheel:
    """A drive wheel as measured at rest (root frame)."""

    joint: str
    """The URDF joint."""
    body: str
    """Its link."""
    radius_m: float
    centre: tuple[float, float, float]
    """The middle of the tyre (on its mid-plane, on the axle)."""
    axis_sign: float
    """+1 where the joint's axis points left (+y), -1 where it must be turned round so that a
    positive speed drives forward."""


@dataclass(frozen=True)
class Drive:
    """The wheel joints: each side's driven one and the side's others, chained to it (a
    skid-steer's; none for a differential drive), in the URDF's order."""

    left: str
    right: str
    left_chained: tuple[str, ...] = ()
    right_chained: tuple[str, ...] = ()

    @property
    def chained(self) -> tuple[tuple[str, str], ...]:
        """``(side, joint)`` of every chained wheel, the left side's first."""
        return (tuple(("left", j) for j in self.left_chained)
                + tuple(("right", j) for j in self.right_chained))

    @property
    def joints(self) -> tuple[str, ...]:
        """Every wheel joint: the driven ones, then the chained ones."""
        return (self.left, self.right, *self.left_chained, *self.right_chained)


def _side_joints(source: UrdfSource, rest: Rest
                 ) -> tuple[list[tuple[str, float]], list[tuple[str, float]]]:
    """The continuous joints that can be wheels, left and right, each with its axle's x."""
    m = rest.model
    left, right = [], []
    for name in source.continuous:
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            continue
        body = int(m.jnt_bodyid[j])
        axis = rest.vector(rest.data.xaxis[j])
        if abs(axis[1]) < math.cos(_AXLE_TOLERANCE_RAD):
            continue  # a swivel, or a wheel turned another way
        if not rest.rigid_to(int(m.body_parentid[body]), rest.root):
            continue  # a caster's wheel
        x, y = rest.point(rest.data.xanchor[j])[:2]
        (left if y > 0 else right).append((name, float(x)))
    return left, right


def _given_joint(source: UrdfSource, given: str, param: str) -> str:
    joint = source.joints.get(given)
    if joint is None or joint.type not in ("continuous", "revolute"):
        what = "no joint" if joint is None else f"a {joint.type} joint"
        raise source.error("{flag}: expected a continuous joint, got {what} named "
                           "{given}{near} (its continuous joints: {joints})",
                           flag=Argument(param), what=what, given=repr(given),
                           near=did_you_mean(given, source.joints),
                           joints=source.joint_list(source.continuous))
    return given


def _driven(source: UrdfSource, side: str, param: str,
            candidates: list[tuple[str, float]]) -> str:
    """The side's driven wheel where none is given: its only one, else its front-most."""
    ways = "y > 0" if side == "left" else "y < 0"
    if not candidates:
        raise source.error(f"no {side} wheel: no continuous joint on the {side} of the "
                           f"base ({ways}) with its axle across it (its continuous joints: "
                           "{joints}); pass {flag}=JOINT", flag=Argument(param),
                           joints=source.joint_list(source.continuous))
    ahead = sorted(candidates, key=lambda c: -c[1])
    if len(ahead) == 1 or ahead[0][1] - ahead[1][1] >= _AHEAD_M:
        return ahead[0][0]
    raise source.error(f"{len(candidates)} continuous joints could be the {side} wheel "
                       "({joints}), none ahead of the others; pass {flag}=JOINT",
                       flag=Argument(param),
                       joints=source.joint_list(tuple(c[0] for c in candidates)))


def find_drive(source: UrdfSource, rest: Rest, left: str | None,
               right: str | None) -> Drive:
    """The wheels (see the module): the driven joints given, else the one continuous joint
    each side, else the side's front-most; the side's other wheels chained to it. A
    :class:`~apf_mj.errors.UsageError` naming the URDF and what to pass where a side has none
    or no front-most one."""
    found = _side_joints(source, rest)
    chosen = []
    for side, given, param, candidates in (("left", left, "left_wheel", found[0]),
                                           ("right", right, "right_wheel", found[1])):
        chosen.append(_driven(source, side, param, candidates) if given is None
                      else _given_joint(source, given, param))
    if chosen[0] == chosen[1]:
        raise source.error("one joint {joint} for both wheels; pass {left_wheel}=JOINT and "
                           "{right_wheel}=JOINT", joint=repr(chosen[0]))
    left_chained, right_chained = (tuple(n for n, _ in side if n not in chosen)
                                   for side in found)
    return Drive(chosen[0], chosen[1], left_chained, right_chained)


def _disc(rest: Rest, geom: int, anchor: np.ndarray,
          axis: np.ndarray) -> tuple[float, np.ndarray] | None:
    """The radius about the axle and the centre of a geom that can be a tyre, or None."""
    m = rest.model
    kind = int(m.geom_type[geom])
    size = m.geom_size[geom]
    pos, rot = rest.geom_frame(geom)
    along = lambda p: anchor + axis * float(np.dot(p - anchor, axis))  # noqa: E731
    if kind == _G.mjGEOM_SPHERE:
        return float(size[0]), along(pos)
    if kind in (_G.mjGEOM_CYLINDER, _G.mjGEOM_CAPSULE):
        if abs(float(np.dot(rot[:, 2], axis))) > math.cos(_AXLE_TOLERANCE_RAD):
            return float(size[0]), along(pos)
        return None
    if kind == _G.mjGEOM_ELLIPSOID:
        thin = int(np.argmax(np.abs(rot.T @ axis)))
        return float(max(s for i, s in enumerate(size[:3]) if i != thin)), along(pos)
    if kind == _G.mjGEOM_MESH:
        points = rest.mesh_points(geom)
        offsets = points - anchor
        t = offsets @ axis
        radial = np.linalg.norm(offsets - np.outer(t, axis), axis=1)
        return float(radial.max()), anchor + axis * 0.5 * float(t.min() + t.max())
    return None


def measure_wheel(source: UrdfSource, rest: Rest, joint: str) -> Wheel:
    """The wheel of ``joint``: its radius and mid-plane (see the module)."""
    m = rest.model
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint)
    body = int(m.jnt_bodyid[j])
    anchor = rest.point(rest.data.xanchor[j])
    axis = rest.vector(rest.data.xaxis[j])
    axis = axis / np.linalg.norm(axis)
    best: tuple[float, np.ndarray] | None = None
    for g in rest.collision_geoms():
        if rest.rigid_to(int(m.geom_bodyid[g]), body):
            disc = _disc(rest, g, anchor, axis)
            if disc is not None and (best is None or disc[0] > best[0]):
                best = disc
    name = rest.body_name(body)
    if best is None:
        root = rest.body_name(rest.root)
        if "footprint" in root and anchor[2] > 0:
            best = (float(anchor[2]), anchor)
        else:
            raise source.error("wheel joint {joint}: no collision geometry of link {link} "
                         "gives its radius (a cylinder or sphere about the axle, or a mesh "
                         "found through {mesh_dir})", joint=repr(joint), link=repr(name))
    radius, centre = best
    return Wheel(joint, name, radius, tuple(float(c) for c in centre),
                 1.0 if axis[1] > 0 else -1.0)


def lowest_z_m(rest: Rest, geom: int) -> float:
    """The lowest point of a geom in the root frame (z, m)."""
    m = rest.model
    kind = int(m.geom_type[geom])
    size = m.geom_size[geom]
    pos, rot = rest.geom_frame(geom)
    if kind == _G.mjGEOM_SPHERE:
        return float(pos[2] - size[0])
    if kind in (_G.mjGEOM_CAPSULE, _G.mjGEOM_CYLINDER):
        axis_z = float(rot[2, 2])
        ends = pos[2] - abs(axis_z) * size[1]
        if kind == _G.mjGEOM_CAPSULE:
            return float(ends - size[0])
        return float(ends - size[0] * math.sqrt(max(0.0, 1.0 - axis_z * axis_z)))
    if kind == _G.mjGEOM_ELLIPSOID:
        return float(pos[2] - math.sqrt(float(np.sum((rot[2, :] * size[:3]) ** 2))))
    if kind == _G.mjGEOM_BOX:
        return float(pos[2] - float(np.sum(np.abs(rot[2, :]) * size[:3])))
    if kind == _G.mjGEOM_MESH:
        return float(rest.mesh_points(geom)[:, 2].min())
    return float(pos[2] - m.geom_rbound[geom])


def free_joints(rest: Rest, driven: tuple[str, ...], casters: set[str]) -> list[str]:
    """The joints that neither drive a wheel nor carry a caster (a swivel, a caster's wheel):
    nothing moves them but the robot's own motion (an arm, a passive wheel)."""
    m = rest.model
    carrying: set[int] = set()
    for name in casters:
        body = int(m.geom_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)])
        while body > 0:
            carrying.add(body)
            body = int(m.body_parentid[body])
    out = []
    for j in range(m.njnt):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
        if (name not in driven and int(m.jnt_type[j]) != mujoco.mjtJoint.mjJNT_FREE
                and int(m.jnt_bodyid[j]) not in carrying):
            out.append(name)
    return out


def find_link(source: UrdfSource, rest: Rest, given: str | None, preferred: tuple[str, ...],
              words: tuple[str, ...], param: str) -> str | None:
    """The link given (checked), else the first of ``preferred`` the URDF has, else the one
    link whose name holds one of ``words``; None where there is none; a
    :class:`~apf_mj.errors.UsageError` where several could be it."""
    bodies = {rest.body_name(b) for b in range(1, rest.model.nbody)}
    if given is not None:
        if given not in bodies:
            raise source.error("{flag}: expected a link, got {given}{near}",
                         flag=Argument(param), given=repr(given),
                         near=did_you_mean(given, bodies))
        return given
    for name in preferred:
        if name in bodies:
            return name
    matches = sorted(b for b in bodies if any(w in b.lower() for w in words))
    if len(matches) > 1:
        raise source.error(f"{len(matches)} links could be the {words[0]} link "
                     "({links}); pass {flag}=LINK", flag=Argument(param),
                     links=source.joint_list(tuple(matches)))
    return matches[0] if matches else None
