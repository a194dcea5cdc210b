"""The robot in the MCAP log: its frames in ``/tf``, its body in ``/scene`` and the paths; see
docs/outputs.md.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

from apf_mj.outputs.mcap_encode import encode_rows, field_header
from apf_mj.outputs.record import RunRecord
from apf_mj.sim.trace import TRACE_COLUMNS

__all__ = [
    "WORLD_FRAME", "BASE_FRAME", "ODOM_FRAME", "ROBOT_ENTITY", "GHOST_ENTITY", "PathPoints",
    "PathWriter", "RobotPart", "add_robot", "obstacle_frame", "path_points", "path_ticks",
    "period_starts", "robot_parts", "start_height_m", "tf_payloads"
]

WORLD_FRAME = "world"
BASE_FRAME = "base_link"
"""The true pose of the robot's base body in ``/tf``."""
ODOM_FRAME = "base_link_odom"
"""The odometry estimate of the base pose in ``/tf``."""
ROBOT_ENTITY = "robot"
"""Id of the robot's body in ``/scene`` (frame :data:`BASE_FRAME`)."""
GHOST_ENTITY = "robot_odometry"
"""Id of the robot's translucent ghost in ``/scene`` (frame :data:`ODOM_FRAME`)."""

NS = 1_000_000_000
FLOOR_Z_M = 0.002
"""Height at which flat things (circles, paths) are drawn, just above the floor."""
_COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}
_CIRCLE_POINTS = 48

TRUE_RGBA = (0.15, 0.45, 1.0, 1.0)
ODOM_RGBA = (1.0, 0.6, 0.0, 1.0)
_GHOST_ALPHA = 0.35
"""The ghost's opacity (times the geom's); its colour is the geom's, half-way to ODOM_RGBA."""

#: Geom groups that MuJoCo draws by default (``mjv_defaultOption``): 0, 1 and 2.
_VISIBLE_GROUPS = frozenset(np.flatnonzero(mujoco.MjvOption().geomgroup).tolist())
_DEFAULT_RGBA = [0.5, 0.5, 0.5, 1.0]
"""A geom's rgba when the model does not set it: then its material's colour shows."""


# --------------------------------------------------------------------------------------------
# drawing helpers


def set_color(color: Any, rgba: Sequence[float]) -> None:
    color.r, color.g, color.b, color.a = (float(c) for c in rgba)


def set_pose(pose: Any, x: float, y: float, z: float) -> None:
    pose.position.x, pose.position.y, pose.position.z = float(x), float(y), float(z)
    pose.orientation.w = 1.0


def add_circle(
    entity: SceneEntity,
    x: float,
    y: float,
    z: float,
    radius: float,
    rgba: Sequence[float],
    thickness: float = 0.004,
) -> Any:
    """A circle outline (LINE_LOOP) of ``radius`` about the primitive's pose ``(x, y, z)``."""
    line = entity.lines.add(type=LinePrimitive.LINE_LOOP, thickness=thickness)
    set_pose(line.pose, x, y, z)
    set_color(line.color, rgba)
    angles = np.linspace(0.0, 2.0 * math.pi, _CIRCLE_POINTS, endpoint=False)
    for px, py in zip(
        (radius * np.cos(angles)).tolist(), (radius * np.sin(angles)).tolist(), strict=True
    ):
        line.points.add(x=px, y=py, z=0.0)
    return line


# --------------------------------------------------------------------------------------------
# the body


@dataclass(frozen=True)
class RobotPart:
    """One primitive of the robot's body, posed in the base body's frame."""

    geom: int
    """The MuJoCo geom it draws (a capsule gives three parts)."""
    shape: str
    """``"cube"``, ``"cylinder"`` (axis along its z) or ``"sphere"`` (scaled: an ellipsoid)."""
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    """Quaternion (w, x, y, z)."""
    size: tuple[float, float, float]
    """Full extents along the part's axes, as Foxglove sizes them (diameters, not radii)."""
    rgba: tuple[float, float, float, float]


def robot_parts(model: mujoco.MjModel, base_body: int) -> tuple[RobotPart, ...]:
    """The primitives that draw every visible geom of ``base_body``'s subtree, in geom order.

    Poses are those of the model's initial configuration (``qpos0``, through
    :func:`mujoco.mj_kinematics` on a fresh ``MjData``) relative to ``base_body``: a wheel or a
    caster is drawn as it sits there, fixed to the base. A geom is left out when MuJoCo does not
    draw it by default (its group is hidden in ``mjv_defaultOption``, or its alpha is 0) and
    when it has no extent to draw (a plane or a height field).
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[base_body].reshape(3, 3).copy()
    origin = data.xpos[base_body].copy()
    bodies = {base_body}
    for body in range(base_body + 1, model.nbody):  # a parent always comes before its children
        if int(model.body_parentid[body]) in bodies:
            bodies.add(body)
    parts: list[RobotPart] = []
    for geom in range(model.ngeom):
        if int(model.geom_bodyid[geom]) not in bodies:
            continue
        if int(model.geom_group[geom]) not in _VISIBLE_GROUPS:
            continue
        rgba = _geom_rgba(model, geom)
        if not rgba[3] > 0:
            continue
        position = rot.T @ (data.geom_xpos[geom] - origin)
        mat = rot.T @ data.geom_xmat[geom].reshape(3, 3)
        parts.extend(_geom_parts(model, geom, position, mat, rgba))
    return tuple(parts)


def _geom_rgba(model: mujoco.MjModel, geom: int) -> tuple[float, float, float, float]:
    """The colour MuJoCo draws a geom in: its material's unless the geom sets its own."""
    rgba = model.geom_rgba[geom].tolist()
    material = int(model.geom_matid[geom])
    if material >= 0 and rgba == _DEFAULT_RGBA:
        rgba = model.mat_rgba[material].tolist()
    r, g, b, a = (float(c) for c in rgba)
    return r, g, b, a


def _geom_parts(model: mujoco.MjModel, geom: int, position: np.ndarray, mat: np.ndarray,
                rgba: tuple[float, float, float, float]) -> list[RobotPart]:
    """The parts of one geom posed at ``position``, ``mat`` (in the base frame)."""
    kind = int(model.geom_type[geom])
    size = model.geom_size[geom].astype(float)
    quat = _quat(mat)

    def part(shape: str, at: np.ndarray, extents: Sequence[float]) -> RobotPart:
        x, y, z = (float(v) for v in at)
        sx, sy, sz = (float(v) for v in extents)
        return RobotPart(geom, shape, (x, y, z), quat, (sx, sy, sz), rgba)

    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return [part("cube", position, 2.0 * size)]
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return [part("cylinder", position, (2.0 * size[0], 2.0 * size[0], 2.0 * size[1]))]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        radius, half = size[0], size[1]
        ball = (2.0 * radius,) * 3
        return [
            part("cylinder", position, (2.0 * radius, 2.0 * radius, 2.0 * half)),
            part("sphere", position - half * mat[:, 2], ball),
            part("sphere", position + half * mat[:, 2], ball),
        ]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return [part("sphere", position, (2.0 * size[0],) * 3)]
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return [part("sphere", position, 2.0 * size)]
    if kind in (mujoco.mjtGeom.mjGEOM_MESH, mujoco.mjtGeom.mjGEOM_SDF):
        # the bounding box, which MuJoCo keeps in the geom's frame: centre, then half sizes
        aabb = model.geom_aabb[geom].astype(float)
        return [part("cube", position + mat @ aabb[:3], 2.0 * aabb[3:])]
    return []


def _quat(mat: np.ndarray) -> tuple[float, float, float, float]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(mat, dtype=float).reshape(9))
    w, x, y, z = (float(v) for v in quat)
    return w, x, y, z


def add_robot(scene: SceneUpdate, parts: Sequence[RobotPart], frame_id: str, entity_id: str,
              robot: str, ghost: bool = False) -> SceneEntity:
    """Add the robot's body to ``scene`` as one entity frame-locked to ``frame_id``.

    A ``ghost`` is the same body, translucent and tinted with :data:`ODOM_RGBA`.
    """
    entity = scene.entities.add(frame_id=frame_id, id=entity_id, frame_locked=True)
    entity.metadata.add(key="robot", value=robot)
    entity.metadata.add(key="wheels", value="fixed to the base, at the initial configuration")
    for p in parts:
        if p.shape == "cube":
            primitive = entity.cubes.add()
        elif p.shape == "cylinder":
            primitive = entity.cylinders.add(bottom_scale=1.0, top_scale=1.0)
        elif p.shape == "sphere":
            primitive = entity.spheres.add()
        else:
            raise ValueError(f"unknown robot part shape {p.shape!r}")
        pose = primitive.pose
        pose.position.x, pose.position.y, pose.position.z = p.position
        o = pose.orientation
        o.w, o.x, o.y, o.z = p.orientation
        primitive.size.x, primitive.size.y, primitive.size.z = p.size
        rgba = p.rgba
        if ghost:
            rgba = (*(0.5 * (c + t) for c, t in zip(rgba[:3], ODOM_RGBA[:3], strict=True)),
                    _GHOST_ALPHA * rgba[3])
        set_color(primitive.color, rgba)
    return entity


# --------------------------------------------------------------------------------------------
# the frames


def obstacle_frame(index: int) -> str:
    """The frame of moving obstacle ``index`` in ``/tf``."""
    return f"obstacle_{index}"


def _base_pose(record: RunRecord) -> np.ndarray:
    """The base body's pose per row of ``record``'s trace: x, y, z and the quaternion w, x, y,
    z, shape (rows, 7)."""
    trace = record.trace
    data = trace.data
    n = len(trace)
    qa = record.world.handles.qpos_adr
    if trace.qpos is not None:
        pose = trace.qpos[:, qa : qa + 7]
    else:
        z0 = float(record.world.model.body_pos[record.world.handles.base_body][2])
        half = 0.5 * data[:, _COL["heading_rad"]]
        pose = np.column_stack(
            [
                data[:, _COL["x_m"]],
                data[:, _COL["y_m"]],
                np.full(n, z0),
                np.cos(half),
                np.zeros(n),
                np.zeros(n),
                np.sin(half),
            ]
        )
    return pose


def start_height_m(record: RunRecord) -> float:
    """The base body's height at the first row of ``record``'s trace (the axle height at the
    start, at which the odometry frame is drawn); NaN for an empty trace."""
    if len(record.trace) == 0:
        return math.nan
    return float(_base_pose(record)[0, 2])


def tf_payloads(record: RunRecord, ns: np.ndarray, moving: Sequence[int] = (),
                odom_z_m: float | None = None) -> list[bytes]:
    """One serialized ``FrameTransforms`` per row of ``record``'s trace (true and estimated base
    frames, and the moving obstacles' frames), all rows encoded at once
    (:mod:`apf_mj.outputs.mcap_encode`); ``ns`` are the rows' times.

    ``odom_z_m`` is the height of the odometry frame (planar): None for the first row's base
    height, the axle height at the start (:func:`start_height_m`) when the trace is a whole
    run; a stream that gives the rows a slice at a time passes the start's height."""
    trace = record.trace
    data = trace.data
    n = len(trace)
    if n == 0:
        return []
    pose = _base_pose(record)
    odom_z = float(pose[0, 2]) if odom_z_m is None else float(odom_z_m)
    half_est = 0.5 * data[:, _COL["est_heading_rad"]]
    stamp = {"seconds": ns // NS, "nanos": ns % NS}
    true_tf = {
        "timestamp": stamp, "parent_frame_id": WORLD_FRAME, "child_frame_id": BASE_FRAME,
        "translation": {"x": pose[:, 0], "y": pose[:, 1], "z": pose[:, 2]},
        "rotation": {"w": pose[:, 3], "x": pose[:, 4], "y": pose[:, 5], "z": pose[:, 6]},
    }
    odom_tf = {
        "timestamp": stamp, "parent_frame_id": WORLD_FRAME, "child_frame_id": ODOM_FRAME,
        # odometry is planar: the axle height at start
        "translation": {"x": data[:, _COL["est_x_m"]], "y": data[:, _COL["est_y_m"]],
                        "z": odom_z},
        "rotation": {"w": np.cos(half_est), "z": np.sin(half_est)},
    }
    transforms = [true_tf, odom_tf]
    if moving:
        xy = record.obstacle_xy
        transforms += [
            {"timestamp": stamp, "parent_frame_id": WORLD_FRAME,
             "child_frame_id": obstacle_frame(i),
             "translation": {"x": xy[:, i, 0], "y": xy[:, i, 1]}, "rotation": {"w": 1.0}}
            for i in moving
        ]
    return encode_rows(FrameTransforms.DESCRIPTOR, {"transforms": transforms}, n)


# --------------------------------------------------------------------------------------------
# the paths


def path_ticks(t_s: np.ndarray, rate_hz: float) -> list[int]:
    """Trace rows at which the paths are published: the first row of each 1/rate period, and
    the last row."""
    if len(t_s) == 0:
        return []
    return sorted({*period_starts(t_s, rate_hz), len(t_s) - 1})


def period_starts(t_s: np.ndarray, rate_hz: float, before_s: float | None = None) -> list[int]:
    """The rows of ``t_s`` (indices into it) that are the first of a 1/rate period: the first
    row where ``before_s`` (the time of the row before them, for rows given a slice at a time)
    is None, else each row whose period is not that of the row before it."""
    if len(t_s) == 0:
        return []
    period = np.floor(t_s * rate_hz + 1e-9).astype(np.int64)
    first = period[0] - 1 if before_s is None else int(np.floor(before_s * rate_hz + 1e-9))
    return np.flatnonzero(np.diff(period, prepend=first)).tolist()


class PathWriter:
    """A ``/path/*`` message: the line strip of the path so far and the robot footprint.

    The message is put together from its serialised parts rather than serialised whole each
    time (the path grows to thousands of points): the line's fields before and after its
    points, the points so far (each new one serialised once) and the two entities' own fields
    with the publication's timestamp; the bytes are those of the whole message's
    ``SerializeToString``.

    ``x``, ``y`` are the positions of the trace's rows from the first, ``publish`` the rows
    at which the path is published; :meth:`add` gives the rows that follow (a live stream's),
    and the messages are the same as those of the rows given all at once.
    """

    def __init__(
        self,
        name: str,
        frame: str,
        rgba: Sequence[float],
        x: np.ndarray,
        y: np.ndarray,
        publish: Sequence[int],
        step_m: float,
        record: RunRecord,
    ) -> None:
        self._rows = PathPoints(step_m)
        self._points: list[int] = []  # the rows drawn, in order
        self._encoded = encoded_points(np.zeros(0), np.zeros(0))
        self.add(x, y, publish)
        self._next = 0  # index into self._points of the next point to append
        self._drawn = bytearray()  # the serialised points so far
        self._entity = SceneEntity(frame_id=WORLD_FRAME, id=f"path_{name}")
        line = LinePrimitive(type=LinePrimitive.LINE_STRIP, thickness=0.006)
        set_pose(line.pose, 0.0, 0.0, FLOOR_Z_M)
        set_color(line.color, rgba)
        self._line_head, self._line_tail = _around(line, "points")
        footprint = SceneEntity(frame_id=frame, id=f"footprint_{name}", frame_locked=True)
        h = record.world.handles
        radius = float(h.footprint_radius_m)
        off = float(h.footprint_offset_m)
        # the base frame sits on the wheel axle: draw the footprint on the floor below it, the
        # circle and the rectangle centred footprint_offset_m ahead
        z = FLOOR_Z_M - float(record.world.model.body_pos[h.base_body][2])
        add_circle(footprint, off, 0.0, z, radius, rgba, thickness=0.005)
        tick = footprint.lines.add(type=LinePrimitive.LINE_LIST, thickness=0.005)
        set_pose(tick.pose, off, 0.0, z)
        set_color(tick.color, rgba)
        tick.points.add(x=0.0, y=0.0, z=0.0)
        tick.points.add(x=radius, y=0.0, z=0.0)
        box = footprint.lines.add(type=LinePrimitive.LINE_LOOP, thickness=0.004)
        set_pose(box.pose, off, 0.0, z)
        set_color(box.color, rgba)
        hl, hw = float(h.footprint_half_length_m), float(h.footprint_half_width_m)
        for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
            box.points.add(x=sx * hl, y=sy * hw, z=0.0)
        self._footprint = footprint

    def add(self, x: np.ndarray, y: np.ndarray, publish: Sequence[int]) -> None:
        """The positions of the rows that follow those given so far; ``publish``: which of
        them (row indices from the run's first) are published."""
        start = self._rows.rows
        rows = self._rows.add(x, y, publish)
        if rows:
            picked = np.asarray(rows) - start
            self._points += rows
            self._encoded = np.concatenate([self._encoded, encoded_points(x[picked],
                                                                          y[picked])])

    def payload(self, tick: int, t_ns: int) -> bytes:
        """The serialized path up to trace row ``tick`` (a published row)."""
        end = bisect.bisect_right(self._points, tick)
        if end > self._next:
            # the new points, appended in one parse of their encoding, serialised as upb does
            new = LinePrimitive()
            new.MergeFromString(self._encoded[self._next:end].tobytes())
            self._drawn += new.SerializeToString()
            self._next = end
        sec, nsec = divmod(t_ns, NS)
        for entity in (self._entity, self._footprint):
            entity.timestamp.seconds = sec
            entity.timestamp.nanos = nsec
        path = self._entity.SerializeToString()  # its fields all come before its lines
        footprint = self._footprint.SerializeToString()
        line_length = len(self._line_head) + len(self._drawn) + len(self._line_tail)
        line_key = field_header(_LINES, line_length)
        return b"".join((
            field_header(_ENTITIES, len(path) + len(line_key) + line_length), path, line_key,
            self._line_head, self._drawn, self._line_tail,
            field_header(_ENTITIES, len(footprint)), footprint,
        ))


_ENTITIES = SceneUpdate.DESCRIPTOR.fields_by_name["entities"].number
_LINES = SceneEntity.DESCRIPTOR.fields_by_name["lines"].number
if max(SceneEntity.DESCRIPTOR.fields_by_name[f].number
       for f in ("timestamp", "frame_id", "id")) > _LINES:
    raise AssertionError("a path entity's own fields no longer come before its lines")


def _around(message: Any, name: str) -> tuple[bytes, bytes]:
    """``message`` serialised without its field ``name``: the fields numbered below it, and
    those above it."""
    number = message.DESCRIPTOR.fields_by_name[name].number
    head, tail = type(message)(), type(message)()
    head.CopyFrom(message)
    tail.CopyFrom(message)
    head.ClearField(name)
    tail.ClearField(name)
    for field, _ in message.ListFields():
        (tail if field.number < number else head).ClearField(field.name)
    return head.SerializeToString(), tail.SerializeToString()


def _point_encoding() -> tuple[np.dtype, int, int, int]:
    """The protobuf encoding of a ``LinePrimitive.points`` entry with ``z = 0`` as a numpy
    record: the field's key, the entry's length, then ``x`` and ``y`` (fixed 64-bit, each after
    its key); the field numbers are read from the schemas' descriptors."""
    points = LinePrimitive.DESCRIPTOR.fields_by_name["points"]
    point = points.message_type.fields_by_name
    keys = ((points.number << 3) | 2, (point["x"].number << 3) | 1, (point["y"].number << 3) | 1)
    if max(keys) > 127:
        raise AssertionError("a LinePrimitive point's keys no longer fit one byte")
    dtype = np.dtype([("key", "u1"), ("length", "u1"), ("x_key", "u1"), ("x", "<f8"),
                      ("y_key", "u1"), ("y", "<f8")])
    return dtype, *keys


def encoded_points(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The encodings of the points ``(x, y, 0)``, one record each (see :func:`_point_encoding`):
    appending ``k`` of them to a line is one ``MergeFromString`` instead of ``k`` ``add`` calls."""
    dtype, key, x_key, y_key = _point_encoding()
    out = np.zeros(len(x), dtype=dtype)
    out["key"] = key
    out["length"] = dtype.itemsize - 2
    out["x_key"] = x_key
    out["x"] = x
    out["y_key"] = y_key
    out["y"] = y
    return out


def path_points(x: np.ndarray, y: np.ndarray, publish: Sequence[int], step_m: float) -> list[int]:
    """Rows drawn on a path: one per ``step_m`` of travel, every published row, no non-finite
    positions."""
    return PathPoints(step_m).add(x, y, publish)


class PathPoints:
    """The rows drawn on a path (:func:`path_points`) for rows given a slice at a time: the
    same rows, bit for bit, as for all of them at once (the distance travelled is summed on
    from the last row given, in the same order)."""

    def __init__(self, step_m: float) -> None:
        self.step_m = step_m
        self.rows = 0
        """Rows given so far."""
        self._last: tuple[float, float, float, float] | None = None  # x, y, travelled, bin

    def add(self, x: np.ndarray, y: np.ndarray, publish: Sequence[int]) -> list[int]:
        """The rows drawn among those that follow the rows given so far, positions ``x``,
        ``y``; ``publish`` are the published rows among them (row indices from the first)."""
        n = len(x)
        if n == 0:
            return []
        start = self.rows
        if self._last is None:
            step = np.hypot(np.diff(x), np.diff(y))
            travelled = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(step), step,
                                                                  0.0))])
        else:
            last_x, last_y, last_travelled, _ = self._last
            step = np.hypot(np.diff(x, prepend=last_x), np.diff(y, prepend=last_y))
            travelled = np.cumsum(np.concatenate(
                [[last_travelled], np.where(np.isfinite(step), step, 0.0)]))[1:]
        bins = (np.floor(travelled / self.step_m) if self.step_m > 0
                else np.arange(start, start + n, dtype=float))
        if self._last is None:
            rows = {0, *(np.flatnonzero(np.diff(bins) > 0) + 1).tolist()}
        else:
            rows = set(np.flatnonzero(np.diff(bins, prepend=self._last[3]) > 0).tolist())
        rows.update(r - start for r in publish)
        finite = np.isfinite(x) & np.isfinite(y)
        self.rows = start + n
        self._last = (float(x[-1]), float(y[-1]), float(travelled[-1]), float(bins[-1]))
        return sorted(start + r for r in rows if finite[r])
