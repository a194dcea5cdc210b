"""The simulated world of a scenario, composed with dm_control's PyMJCF.

The robot's MJCF file is the root; this module adds the arena (floor, lights, sky, cameras), a
goal marker and the obstacles (a geom of the world body each, a mocap body for a moving one)
through the ``dm_control.mjcf`` object model, never by formatting XML text. The compiled
:class:`World` depends only on the robot and the obstacles' geometry: floor friction, the
physics time step and the start pose are set on the compiled model and data per run
(:func:`configure`), so a sweep over anything else reuses one compilation (:class:`WorldCache`).
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import mujoco
import numpy as np
from dm_control import mjcf

from apf_mj.control.interface import MapObstacle
from apf_mj.experiments.scenario.geometry import Footprint, footprint
from apf_mj.sim import names
from apf_mj.sim.robot import RobotHandles, robot_handles
from apf_mj.sim.robot_contract import check_robot_model, compile_robot_file, read_robot_mjcf
from apf_mj.sim.robots import RobotModel, resolve_robot

__all__ = [
    "OBSTACLE_CIRCLE", "OBSTACLE_BOX", "ObstacleLike", "World", "WorldCache", "build_world",
    "configure", "map_obstacles", "set_start_pose", "obstacle_effective_radius_m"
]

#: ``World.obstacle_kind`` of a circle (a post) and of a box (a scenario's box or wall).
OBSTACLE_CIRCLE: int = 0
OBSTACLE_BOX: int = 1
_OBSTACLE_RGBA = [0.8, 0.25, 0.2, 1.0]
_MOVING_RGBA = [0.2, 0.35, 0.85, 1.0]

# Arena appearance (as in apf_mj/models/<robot>/scene.xml: the same arena around the robot).
_FLOOR_RGB1 = (0.55, 0.45, 0.4)
_FLOOR_RGB2 = (0.5, 0.4, 0.35)


class ObstacleLike(Protocol):
    """What the world needs to know of an obstacle (see
    :class:`apf_mj.experiments.scenario.Obstacle`).

    ``shape`` (absent: ``"circle"``) and the keys of a box (``size_x_m``, ``size_y_m``,
    ``yaw_rad``) or a wall (``x2_m``, ``y2_m``, ``thickness_m``) are read where present;
    ``path`` (absent: static) makes a circle move.
    """

    x_m: float
    y_m: float
    radius_m: float
    height_m: float


def _is_moving(obstacle: ObstacleLike) -> bool:
    return bool(getattr(obstacle, "path", ()))


def obstacle_effective_radius_m(radius_m: float) -> float:
    """Radius of the geom built for an obstacle: point obstacles become thin posts."""
    return max(float(radius_m), names.POINT_OBSTACLE_RADIUS_M)


#: The geom group of obstacles (visible by default): what a lidar's rays see, not the floor
#: (group 0) nor the robot (0 and 2).
OBSTACLE_GEOM_GROUP = 1


@dataclass
class World:
    """A compiled world: its MJCF, MuJoCo model, robot handles and obstacle geometry."""

    robot: str
    """The robot's name (:attr:`~apf_mj.sim.robots.RobotModel.name`: a registered name, or
    the absolute path of its file)."""
    mjcf_root: mjcf.RootElement
    model: mujoco.MjModel
    handles: RobotHandles
    obstacle_geoms: tuple[int, ...]
    obstacle_xy: np.ndarray
    """Obstacle centres, shape (N, 2), m (a wall's: its segment's midpoint)."""
    obstacle_radius_m: np.ndarray
    """Effective (geom) radii, shape (N,), m: a circle's as built (a point obstacle is a thin
    post), a box's half-diagonal (the radius of the circle round it)."""
    floor_geom: int
    goal_site: int
    obstacle_mocap: tuple[int, ...] = ()
    """Per obstacle, its mocap index in ``MjData.mocap_pos`` (moving obstacles), or -1 (static)."""
    obstacle_kind: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    """Per obstacle, :data:`OBSTACLE_CIRCLE` (0) or :data:`OBSTACLE_BOX` (1, a box or a wall),
    shape (N,), int32."""
    obstacle_half_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """Per obstacle, a box's half sizes along its own axes, (r, r) for a circle; shape (N, 2)."""
    obstacle_yaw_rad: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Per obstacle, a box's rotation about z (0 for a circle), shape (N,)."""
    xml: str = field(repr=False, default="")
    assets: dict[str, bytes] = field(repr=False, default_factory=dict)
    """The files ``xml`` names (a robot's meshes and textures), by their names in ``xml``."""
    asset_files: dict[str, str] = field(repr=False, default_factory=dict)
    """Of those, the ones read from a file: their name in ``xml`` to the file's absolute path."""

    def obstacle_footprint(self, index: int) -> Footprint:
        """Obstacle ``index``'s outline at the start (centre, half sizes, yaw, radius)."""
        kind = "box" if int(self.obstacle_kind[index]) == OBSTACLE_BOX else "circle"
        (x, y), (hx, hy) = self.obstacle_xy[index].tolist(), self.obstacle_half_m[index].tolist()
        return Footprint(kind, x, y, hx, hy, float(self.obstacle_yaw_rad[index]),
                         float(self.obstacle_radius_m[index]))

    def to_xml(self) -> str:
        """The compiled world as one MJCF text, with the model's current friction and time step
        (as :func:`configure` set them), which opens in ``python -m mujoco.viewer``; a robot's
        mesh and texture files are named by their absolute paths (self-contained otherwise).
        """
        spec = mujoco.MjSpec.from_string(self.xml, assets=self.assets)
        for element in (*spec.meshes, *spec.textures, *spec.hfields, *spec.skins):
            if element.file in self.asset_files:
                element.file = self.asset_files[element.file]
        spec.option.timestep = float(self.model.opt.timestep)
        for geom in spec.geoms:
            gid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, geom.name)
            if gid >= 0:
                geom.friction = self.model.geom_friction[gid].copy()
        return spec.to_xml()


def build_world(
    robot: str | os.PathLike[str] | RobotModel, obstacles: Sequence[ObstacleLike] = (),
    goal_xy: tuple[float, float] | None = None, goal_tolerance_m: float = 0.1,
) -> World:
    """Compose and compile the world of ``robot`` with ``obstacles``.

    ``robot`` is a robot's name (a built-in or registered one), an MJCF file (relative to the
    current folder) or a resolved :class:`~apf_mj.sim.robots.RobotModel`; a file other than
    a built-in's is held to the robot contract first (:mod:`apf_mj.sim.robot_contract`: a
    :class:`~apf_mj.errors.RobotModelError` naming what is missing). Its assets (meshes,
    textures) are read relative to it.

    Static obstacles are geoms of the world body (a body each would cost every physics step:
    a forest of 360 posts ran four times slower); moving ones (a non-empty ``path``) are mocap
    bodies, which the loop moves and whose contacts with the robot are real. A circle is a
    cylinder geom; a box is a ``box`` geom (its half sizes, turned by its yaw about z) and a
    wall a box along its segment (centred at the midpoint, half as long as the segment, half
    its thickness across, turned by the segment's angle), coloured and colliding as the posts.
    ``goal_xy`` adds a visual (non-colliding) disc of radius ``goal_tolerance_m`` at the goal.

    Sleeping is enabled: the robot's actuated tree never sleeps (its trajectory is bitwise the
    same), while MuJoCo skips the static geoms it need not revisit, so that 360 posts cost
    about 1.2x four posts' stepping instead of 1.4x (``docs/architecture.md``).
    """
    model_of = resolve_robot(robot)
    if model_of.builtin:
        root = mjcf.from_path(model_of.path)
    else:
        check_robot_model(compile_robot_file(model_of.path, model_of.shown), model_of.shown)
        root = read_robot_mjcf(model_of.path, model_of.shown)
    root.model = f"{model_of.label}_world"
    root.option.flag.sleep = "enable"
    _add_arena(root)
    shapes = [footprint(o) for o in obstacles]
    for index, (obstacle, fp) in enumerate(zip(obstacles, shapes, strict=True)):
        height = float(obstacle.height_m)
        moving = _is_moving(obstacle)
        if moving and fp.kind != "circle":
            raise ValueError(f"obstacle {index}: a {obstacle.shape} cannot move")  # type: ignore
        pose = {"pos": [fp.x_m, fp.y_m, height / 2.0],
                "quat": _yaw_quat(fp.yaw_rad) if fp.kind == "box" else None}
        if moving:  # a mocap body the loop moves, its geom at the body's origin
            parent = root.worldbody.add("body", name=f"{names.OBSTACLE_PREFIX}{index}",
                                        mocap=True, **pose)
            pose = {}
        else:  # a geom of the world body: no body of its own, which costs every step
            parent = root.worldbody
        if fp.kind == "box":
            kind, size = "box", [fp.half_x_m, fp.half_y_m, height / 2.0]
        else:
            kind, size = "cylinder", [fp.radius_m, height / 2.0]
        parent.add(
            "geom", name=f"{names.OBSTACLE_PREFIX}{index}", type=kind, size=size,
            rgba=_MOVING_RGBA if moving else _OBSTACLE_RGBA, condim=3,
            friction=[0.6, 0.005, 0.0001], group=OBSTACLE_GEOM_GROUP, **pose,
        )
    gx, gy = goal_xy if goal_xy is not None else (0.0, 0.0)
    root.worldbody.add(
        "site", name=names.GOAL_SITE, type="cylinder", pos=[gx, gy, 0.0005],
        size=[float(goal_tolerance_m), 0.0005], rgba=[0.1, 0.8, 0.2, 0.35 if goal_xy else 0.0],
    )
    xml = root.to_xml_string()
    assets = root.get_assets()
    model = mujoco.MjModel.from_xml_string(xml, assets)
    handles = robot_handles(model, source=model_of.shown)
    obstacle_geoms = tuple(
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{names.OBSTACLE_PREFIX}{i}")
        for i in range(len(obstacles))
    )
    return World(
        robot=model_of.name,
        mjcf_root=root,
        model=model,
        handles=handles,
        obstacle_geoms=obstacle_geoms,
        obstacle_xy=np.array([[fp.x_m, fp.y_m] for fp in shapes], dtype=float).reshape(-1, 2),
        obstacle_radius_m=np.array([fp.radius_m for fp in shapes], dtype=float),
        obstacle_mocap=tuple(_mocap_index(model, i) for i in range(len(obstacles))),
        obstacle_kind=np.array(
            [OBSTACLE_BOX if fp.kind == "box" else OBSTACLE_CIRCLE for fp in shapes],
            dtype=np.int32,
        ),
        obstacle_half_m=np.array([[fp.half_x_m, fp.half_y_m] for fp in shapes],
                                 dtype=float).reshape(-1, 2),
        obstacle_yaw_rad=np.array([fp.yaw_rad for fp in shapes], dtype=float),
        floor_geom=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, names.FLOOR_GEOM),
        goal_site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, names.GOAL_SITE),
        xml=xml,
        assets=dict(assets),
        asset_files=_asset_files(model_of.path, assets),
    )


_SHA1 = re.compile(r"-([0-9a-f]{40})(?:\.[^.]*)?$")


def _asset_files(robot_file: str, assets: dict[str, bytes]) -> dict[str, str]:
    """Each asset of ``assets`` (PyMJCF's names: ``<stem>-<sha1 of contents><ext>``) that is
    one of the robot file's mesh, height-field, skin or texture files, to that file's absolute
    path."""
    if not assets:
        return {}
    spec = mujoco.MjSpec.from_file(robot_file)
    folder = Path(spec.modelfiledir or Path(robot_file).parent)
    by_hash: dict[str, str] = {}
    for directory, elements in ((spec.meshdir, (*spec.meshes, *spec.hfields, *spec.skins)),
                                (spec.texturedir, spec.textures)):
        for element in elements:
            if not element.file:
                continue
            path = folder / (directory or "") / element.file
            try:
                by_hash[hashlib.sha1(path.read_bytes()).hexdigest()] = os.path.abspath(path)
            except OSError:
                continue
    out = {}
    for name in assets:
        match = _SHA1.search(name)
        if match and match.group(1) in by_hash:
            out[name] = by_hash[match.group(1)]
    return out


def _mocap_index(model: mujoco.MjModel, index: int) -> int:
    """Obstacle ``index``'s mocap index, or -1 for a static one (a geom of the world body)."""
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{names.OBSTACLE_PREFIX}{index}")
    return int(model.body_mocapid[body]) if body >= 0 else -1


def _yaw_quat(yaw_rad: float) -> list[float]:
    """The quaternion (w, x, y, z) of a rotation by ``yaw_rad`` about z."""
    return [math.cos(yaw_rad / 2.0), 0.0, 0.0, math.sin(yaw_rad / 2.0)]


def map_obstacles(world: World, radii: Sequence[float] | None = None) -> tuple[MapObstacle, ...]:
    """The a-priori map of ``world`` at time 0: one :class:`~apf_mj.control.interface.MapObstacle`
    per
    obstacle, ``index`` its position in the list.

    A circle gets ``radii[i]`` (the scenario's radius: 0 for paper B's points, whose posts are
    built 1 cm thick; None: the built radii); a box (a scenario's box or wall) gets shape
    ``"box"``, its half sizes and yaw, radius 0. A moving obstacle is at its start position,
    ``moving=True``, with no velocity (the loop gives it its walker's).
    """
    out = []
    for i in range(len(world.obstacle_xy)):
        fp = world.obstacle_footprint(i)
        obstacle = fp.map_obstacle(i, None if radii is None else radii[i])
        if world.obstacle_mocap and world.obstacle_mocap[i] >= 0:
            obstacle = obstacle._replace(moving=True)
        out.append(obstacle)
    return tuple(out)


def _add_arena(root: mjcf.RootElement) -> None:
    """Floor, lights, sky and a headlight, as in apf_mj/models/<robot>/scene.xml."""
    root.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    root.visual.headlight.ambient = [0.3, 0.3, 0.3]
    root.visual.headlight.specular = [0.0, 0.0, 0.0]
    root.visual.get_children("global").offwidth = 1920
    root.visual.get_children("global").offheight = 1080
    root.asset.add(
        "texture", name="skybox", type="skybox", builtin="gradient", rgb1=[0.3, 0.5, 0.7],
        rgb2=[0.0, 0.0, 0.0], width=512, height=3072,
    )
    texture = root.asset.add(
        "texture", name="floor_texture", type="2d", builtin="checker", mark="edge",
        rgb1=list(_FLOOR_RGB1), rgb2=list(_FLOOR_RGB2), markrgb=[0.8, 0.8, 0.8],
        width=300, height=300,
    )
    material = root.asset.add(
        "material", name="floor_material", texture=texture, texuniform=True,
        texrepeat=[4, 4], reflectance=0.05,
    )
    root.worldbody.add("light", name="sun", pos=[0, 0, 3], dir=[0, 0, -1], directional=True)
    root.worldbody.add(
        "geom", name=names.FLOOR_GEOM, type="plane", size=[0, 0, 0.05], material=material,
        friction=[1.0, 0.005, 0.0001],
    )


def configure(world: World, friction: float, physics_dt_s: float) -> None:
    """Set the per-run physical parameters on the compiled model (no recompilation).

    ``friction`` is the sliding friction between the wheels and the floor: the tyre geoms
    (``RobotHandles.tyre_geoms``) have contact priority, so their coefficient is the one MuJoCo
    uses; the floor gets the same value for anything else that touches it.
    """
    model = world.model
    for geom in world.handles.tyre_geoms:  # every tyre: a skid-steer's chained wheels' too
        model.geom_friction[geom, 0] = friction
    model.geom_friction[world.floor_geom, 0] = friction
    model.opt.timestep = physics_dt_s


def set_start_pose(world: World, data: mujoco.MjData, x_m: float, y_m: float,
                   heading_rad: float) -> None:
    """Reset ``data`` and place the robot at rest at the start pose, settled on the floor."""
    model = world.model
    mujoco.mj_resetData(model, data)
    adr = world.handles.qpos_adr
    data.qpos[adr] = x_m
    data.qpos[adr + 1] = y_m
    data.qpos[adr + 3] = math.cos(heading_rad / 2.0)
    data.qpos[adr + 4] = 0.0
    data.qpos[adr + 5] = 0.0
    data.qpos[adr + 6] = math.sin(heading_rad / 2.0)
    mujoco.mj_forward(model, data)


class WorldCache:
    """Compiled worlds keyed by what needs a recompilation (robot, obstacle geometry: shape,
    centre, sizes, yaw, height, whether it moves).

    Owned by the caller (a sweep worker keeps one), so there is no module-level state.
    """

    def __init__(self, max_size: int = 8) -> None:
        self._worlds: dict[tuple, World] = {}
        self._max_size = max_size

    def get(self, robot: str | os.PathLike[str] | RobotModel, obstacles: Sequence[ObstacleLike],
            goal_xy: tuple[float, float], goal_tolerance_m: float) -> World:
        """The world for these inputs, compiled once; ``robot`` as :func:`build_world` takes
        it (a scenario's :attr:`~apf_mj.experiments.scenario.Scenario.robot_model`)."""
        robot = resolve_robot(robot)
        key = (
            robot,
            tuple((footprint(o), o.radius_m, o.height_m, _is_moving(o)) for o in obstacles),
            tuple(goal_xy),
            goal_tolerance_m,
        )
        world = self._worlds.get(key)
        if world is None:
            if len(self._worlds) >= self._max_size:
                self._worlds.pop(next(iter(self._worlds)))
            world = build_world(robot, obstacles, goal_xy, goal_tolerance_m)
            self._worlds[key] = world
        return world

    def __len__(self) -> int:
        return len(self._worlds)
