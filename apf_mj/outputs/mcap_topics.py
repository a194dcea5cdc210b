"""The topics of the MCAP log for Foxglove, one text of each message: the schemas, the
channels and the payloads of ``/telemetry``, ``/scene``, ``/events`` and ``/summary`` (the
robot's ``/tf`` and paths: :mod:`apf_mj.outputs.mcap_robot`; the lidar's:
:mod:`apf_mj.outputs.mcap_scan`).

The file (:func:`apf_mj.outputs.mcap_log.write_mcap`) and the live stream
(:mod:`apf_mj.outputs.mcap_live`) both build their messages here; the per-tick payloads are
made for any slice of a run's rows (a whole trace, or the rows since the last publication).
See docs/outputs.md.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from types import MappingProxyType
from typing import Any

import foxglove
import mujoco
import numpy as np
import orjson
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap_protobuf.schema import build_file_descriptor_set

from apf_mj.io import json_ready
from apf_mj.outputs.mcap_robot import (
    BASE_FRAME,
    FLOOR_Z_M,
    GHOST_ENTITY,
    NS,
    ODOM_FRAME,
    ROBOT_ENTITY,
    WORLD_FRAME,
    add_circle,
    add_robot,
    obstacle_frame,
    robot_parts,
    set_color,
    set_pose,
)
from apf_mj.outputs.record import RunRecord
from apf_mj.sim.trace import TRACE_COLUMNS

__all__ = [
    "PLOT_FIELDS", "TELEMETRY_TOPIC", "TOPIC_SCHEMAS", "WALL_CLOCK_KEYS", "Channels",
    "end_ns", "event_payloads", "log_payloads", "scene_payload", "stamped_events",
    "summary_payload", "summary_schema", "telemetry_groups", "telemetry_payloads",
    "telemetry_schema", "verdict",
]


#: The ``/telemetry`` topic's groups and their fields as (JSON key, trace column, JSON type).
PLOT_FIELDS: MappingProxyType[str, tuple[tuple[str, str, str], ...]] = MappingProxyType(
    {
        "cmd": (
            ("v_mps", "v_cmd_mps", "number"),
            ("omega_radps", "omega_cmd_radps", "number"),
        ),
        "wheels": (
            ("left_cmd_rpm", "left_cmd_rpm", "number"),
            ("right_cmd_rpm", "right_cmd_rpm", "number"),
            ("left_rpm", "left_rpm", "number"),
            ("right_rpm", "right_rpm", "number"),
        ),
        "encoders": (
            ("left_counts", "left_counts", "integer"),
            ("right_counts", "right_counts", "integer"),
        ),
        "gyro": (("yaw_rate_radps", "gyro_radps", "number"),),
        "field": (
            ("force_x", "force_x", "number"),
            ("force_y", "force_y", "number"),
        ),
        "goal": (("distance_m", "goal_distance_m", "number"),),
        "clearance": (("clearance_m", "clearance_m", "number"),),
    }
)

#: The topic of the per-tick numbers.
TELEMETRY_TOPIC = "/telemetry"

#: Every topic the log can hold and the name of its schema.
TOPIC_SCHEMAS: MappingProxyType[str, str] = MappingProxyType(
    {
        "/tf": "foxglove.FrameTransforms",
        "/scene": "foxglove.SceneUpdate",
        "/path/true": "foxglove.SceneUpdate",
        "/path/odometry": "foxglove.SceneUpdate",
        TELEMETRY_TOPIC: "apf_mj.Telemetry",
        "/events": "foxglove.Log",
        "/summary": "apf_mj.Summary",
    }
)

#: Summary keys left out of ``/summary`` (they stay in ``summary.json``): they measure the
#: computer, not the run, and would make two files of the same run differ.
WALL_CLOCK_KEYS: frozenset[str] = frozenset({"wall_time_s", "real_time_factor"})

_COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}

# colours (r, g, b, a)
_INFLUENCE_RGBA = (1.0, 0.55, 0.1, 0.18)
_INFLUENCE_LINE_RGBA = (1.0, 0.55, 0.1, 0.9)
_GOAL_RGBA = (0.1, 0.8, 0.2, 1.0)
_GOAL_DISC_RGBA = (0.1, 0.8, 0.2, 0.3)
_WAYPOINT_RGBA = (0.6, 0.3, 0.9, 1.0)


# --------------------------------------------------------------------------------------------
# channels


class Channels:
    """Channel registration and counting in one logging context (one file, or the live
    server's context): the same schema for a topic either way."""

    def __init__(self, context: foxglove.Context) -> None:
        self.context = context
        self.counts: dict[str, int] = {}
        self._schemas: dict[str, foxglove.Schema] = {}

    def protobuf(self, topic: str, message_class: Any) -> foxglove.Channel:
        """A channel on ``topic`` for serialised messages of a protobuf class."""
        name = message_class.DESCRIPTOR.full_name
        schema = self._schemas.get(name)
        if schema is None:
            data = build_file_descriptor_set(message_class).SerializeToString()
            schema = foxglove.Schema(name=name, encoding=SchemaEncoding.Protobuf, data=data)
            self._schemas[name] = schema
        return self._channel(topic, MessageEncoding.Protobuf, schema)

    def json(self, topic: str, name: str, schema: dict) -> foxglove.Channel:
        """A channel on ``topic`` for JSON messages with a JSON schema."""
        data = json.dumps(schema, separators=(",", ":")).encode()
        return self._channel(
            topic, MessageEncoding.JSON,
            foxglove.Schema(name=name, encoding=SchemaEncoding.JSONSchema, data=data),
        )

    def _channel(
        self, topic: str, encoding: str, schema: foxglove.Schema
    ) -> foxglove.Channel:
        self.counts[topic] = 0
        return foxglove.Channel(
            topic, schema=schema, message_encoding=encoding, context=self.context
        )


def end_ns(record: RunRecord, tick_ns: list[int]) -> int:
    """Time of the verdict and the summary, ns: the end of the simulation (the last of
    ``tick_ns``, the summary's ``sim_time_s`` and the last event)."""
    end = tick_ns[-1] if tick_ns else 0
    sim = record.summary.get("sim_time_s")
    if isinstance(sim, (int, float)) and math.isfinite(sim):
        end = max(end, round(sim * NS))
    if record.trace.events:
        end = max(end, round(max(t for t, _ in record.trace.events) * NS))
    return int(end)


# --------------------------------------------------------------------------------------------
# per-tick topics (the robot's frames in /tf: apf_mj.outputs.mcap_robot)


def telemetry_groups(record: RunRecord) -> list[str]:
    """The groups of :data:`PLOT_FIELDS` that ``/telemetry`` carries for ``record``: all of
    them, ``goal`` only where there is a goal."""
    return [g for g in PLOT_FIELDS if g != "goal" or record.goal_xy is not None]


# JSON schemas. Foxglove derives the message fields from the schema and accepts only a plain
# "type" string per property (no type lists such as ["number", "null"], no "null" type), objects
# with "properties" and arrays with typed "items"; values may still be null.


def telemetry_schema(groups: Sequence[str], modes: Sequence[str]) -> dict:
    """The JSON schema of ``/telemetry`` (a null value stands for a non-finite number)."""
    properties: dict[str, Any] = {
        group: {
            "type": "object",
            "properties": {key: {"type": kind} for key, _, kind in PLOT_FIELDS[group]},
        }
        for group in groups
    }
    properties["mode"] = _mode_schema(modes)
    return {"title": "telemetry", "type": "object", "properties": properties}


def _value_schema(value: Any) -> dict | None:
    """A JSON schema Foxglove accepts for a JSON-ready ``value``; None where none fits (null,
    an empty or mixed list)."""
    if isinstance(value, bool):
        return {"type": "boolean"}
    if isinstance(value, (int, float)):
        return {"type": "number"}
    if isinstance(value, str):
        return {"type": "string"}
    if isinstance(value, dict):
        properties = {}
        for key, item in value.items():
            schema = _value_schema(item)
            if schema is not None:
                properties[key] = schema
        return {"type": "object", "properties": properties}
    if isinstance(value, list) and value:
        items = [_value_schema(item) for item in value]
        first = items[0]
        if first is not None and all(item == first for item in items):
            return {"type": "array", "items": first}
    return None


def summary_schema(summary: dict) -> dict:
    """The JSON schema of ``/summary``, inferred from the (JSON-ready) summary."""
    schema = _value_schema(summary) or {"type": "object", "properties": {}}
    return {"title": "apf_mj run summary", **schema}


def summary_payload(summary: dict) -> tuple[dict, bytes]:
    """The ``/summary`` message of a run's summary (``summary.json``'s content): the JSON-ready
    value, for :func:`summary_schema`, and its bytes. Without the wall-clock figures
    (:data:`WALL_CLOCK_KEYS`), so that a run's file is the same byte for byte every time; a
    summary that is not JSON raises (ValueError)."""
    value = json_ready({k: v for k, v in summary.items() if k not in WALL_CLOCK_KEYS})
    return value, json.dumps(value, separators=(",", ":"), allow_nan=False).encode()


def _mode_schema(modes: Sequence[str]) -> dict:
    return {
        "title": "mode",
        "type": "object",
        "properties": {
            "mode": {"type": "integer", "description": "controller mode code"},
            "name": {"type": "string", "enum": [*modes, "unknown"]},
        },
    }


def telemetry_payloads(data: np.ndarray, groups: Sequence[str],
                        modes: Sequence[str]) -> list[bytes]:
    """One JSON object per tick: a member per group, then the mode.

    The numbers of all ticks are turned into text in two ``orjson`` calls, the real numbers
    (the shortest text that reads back as the same float, ``null`` for a non-finite one) and the
    integers, then each tick's fields fill a template.
    """
    fields = [(key, column, kind) for group in groups for key, column, kind in PLOT_FIELDS[group]]
    template = ("{" + "".join(
        f'"{group}":{{' + ",".join(f'"{key}":%s' for key, _, _ in PLOT_FIELDS[group]) + "},"
        for group in groups
    ) + '"mode":%s}').encode()
    n = len(data)
    if n == 0:
        return []
    reals = [_COL[column] for _, column, kind in fields if kind != "integer"]
    integers = [k for k, (_, _, kind) in enumerate(fields) if kind == "integer"]
    first = integers[0] if integers else len(fields)
    if integers != list(range(first, first + len(integers))):
        raise AssertionError("the integer fields of PLOT_FIELDS must be consecutive")
    options = orjson.OPT_SERIALIZE_NUMPY
    real_rows = orjson.dumps(np.ascontiguousarray(data[:, reals]), option=options)[2:-2].split(
        b"],[")
    modes = _mode_texts(data[:, _COL["mode"]], modes)
    if not integers:
        return [template % (*row.split(b","), mode)
                for row, mode in zip(real_rows, modes, strict=True)]
    values = data[:, [_COL[fields[k][1]] for k in integers]]
    finite = np.isfinite(values)
    whole = np.ascontiguousarray(np.where(finite, values, 0.0).astype(np.int64))
    integer_rows = orjson.dumps(whole, option=options)[2:-2].split(b"],[")
    out: list[bytes] = []
    append = out.append
    for row, ints, mode in zip(real_rows, integer_rows, modes, strict=True):
        parts = row.split(b",")
        parts[first:first] = ints.split(b",")
        parts.append(mode)
        append(template % tuple(parts))
    if not finite.all():
        for r, k in np.argwhere(~finite).tolist():
            out[r] = _null_integer(out[r], fields[integers[k]][0])
    return out


def _null_integer(payload: bytes, key: str) -> bytes:
    """``payload`` with the integer member ``key`` set to null."""
    value = json.loads(payload)
    for group in value.values():
        if isinstance(group, dict) and key in group:
            group[key] = None
    return json.dumps(value, separators=(",", ":")).encode()


def _mode_texts(codes: np.ndarray, modes: Sequence[str]) -> list[bytes]:
    """The JSON of each tick's mode: its code (-1 for a non-finite one) and name."""
    names = dict(enumerate(modes))
    whole = np.where(np.isfinite(codes), codes, -1.0).astype(np.int64)
    unique, inverse = np.unique(whole, return_inverse=True)
    texts = [json.dumps({"mode": code, "name": names.get(code, "unknown")}).encode()
             for code in unique.tolist()]
    return [texts[k] for k in inverse.reshape(-1).tolist()]


# --------------------------------------------------------------------------------------------
# scene


def _add_cylinder(
    entity: SceneEntity,
    x: float,
    y: float,
    z: float,
    diameter: float,
    height: float,
    rgba: Sequence[float],
) -> Any:
    cylinder = entity.cylinders.add()
    set_pose(cylinder.pose, x, y, z)
    cylinder.size.x = cylinder.size.y = float(diameter)
    cylinder.size.z = float(height)
    cylinder.bottom_scale = cylinder.top_scale = 1.0
    set_color(cylinder.color, rgba)
    return cylinder


def scene_payload(record: RunRecord, moving: Sequence[int]) -> bytes:
    """The serialized ``/scene`` message of ``record``'s world: obstacles (the ``moving`` ones
    drawn in their own frames, :func:`~apf_mj.outputs.mcap_robot.obstacle_frame`), influence
    circles, goal, waypoints and the robot's body and ghost."""
    return _SceneWriter(record, moving).payload()


class _SceneWriter:
    """The ``/scene`` message: obstacles, influence circles, goal, waypoints and the robot."""

    def __init__(self, record: RunRecord, moving: Sequence[int]) -> None:
        world = record.world
        model = world.model
        self._message = SceneUpdate()
        influence = np.asarray(record.influence_radius_m, dtype=float)
        for i, (ox, oy) in enumerate(np.asarray(world.obstacle_xy, dtype=float).tolist()):
            geom = world.obstacle_geoms[i]
            radius = float(world.obstacle_radius_m[i])
            box = model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX
            height = 2.0 * float(model.geom_size[geom][2 if box else 1])
            rgba = model.geom_rgba[geom].tolist()
            if i in moving:
                # drawn about its own frame, which /tf moves every tick
                entity = self._message.entities.add(
                    frame_id=obstacle_frame(i), id=f"obstacle_{i}", frame_locked=True)
                ox = oy = 0.0
            else:
                entity = self._message.entities.add(frame_id=WORLD_FRAME, id=f"obstacle_{i}")
            if box:  # a box or a wall, turned by its yaw
                hx, hy = (float(v) for v in world.obstacle_half_m[i])
                yaw = float(world.obstacle_yaw_rad[i])
                entity.metadata.add(key="size_m", value=f"{2 * hx:g} x {2 * hy:g}")
                cube = entity.cubes.add()
                set_pose(cube.pose, ox, oy, height / 2.0)
                cube.pose.orientation.w = math.cos(yaw / 2.0)
                cube.pose.orientation.z = math.sin(yaw / 2.0)
                cube.size.x, cube.size.y, cube.size.z = 2.0 * hx, 2.0 * hy, height
                set_color(cube.color, rgba)
                continue
            entity.metadata.add(key="radius_m", value=f"{radius:g}")
            _add_cylinder(entity, ox, oy, height / 2.0, 2.0 * radius, height, rgba)
            if i < len(influence) and influence[i] > 0:
                r_inf = float(influence[i])
                entity.metadata.add(key="influence_radius_m", value=f"{r_inf:g}")
                _add_cylinder(
                    entity, ox, oy, FLOOR_Z_M / 2.0, 2.0 * r_inf, FLOOR_Z_M, _INFLUENCE_RGBA
                )
                add_circle(entity, ox, oy, FLOOR_Z_M, r_inf, _INFLUENCE_LINE_RGBA)
        if record.goal_xy is not None:
            gx, gy = (float(v) for v in record.goal_xy)
            entity = self._message.entities.add(frame_id=WORLD_FRAME, id="goal")
            _add_cylinder(entity, gx, gy, 0.1, 0.02, 0.2, _GOAL_RGBA)
            tolerance = record.goal_tolerance_m
            if tolerance is not None and tolerance > 0:
                entity.metadata.add(key="tolerance_m", value=f"{tolerance:g}")
                _add_cylinder(
                    entity, gx, gy, FLOOR_Z_M / 2.0, 2.0 * tolerance, FLOOR_Z_M, _GOAL_DISC_RGBA
                )
                add_circle(entity, gx, gy, FLOOR_Z_M, tolerance, _GOAL_RGBA)
            text = entity.texts.add(
                billboard=True, font_size=14.0, scale_invariant=True, text="goal"
            )
            set_pose(text.pose, gx, gy, 0.25)
            set_color(text.color, (1.0, 1.0, 1.0, 1.0))
        if record.waypoints_xy is not None and len(record.waypoints_xy):
            entity = self._message.entities.add(frame_id=WORLD_FRAME, id="waypoints")
            line = entity.lines.add(type=LinePrimitive.LINE_STRIP, thickness=0.004)
            set_pose(line.pose, 0.0, 0.0, FLOOR_Z_M)
            set_color(line.color, _WAYPOINT_RGBA)
            for wx, wy in np.asarray(record.waypoints_xy, dtype=float).reshape(-1, 2).tolist():
                line.points.add(x=wx, y=wy, z=0.0)
                _add_cylinder(entity, wx, wy, 0.03, 0.03, 0.06, _WAYPOINT_RGBA)
        parts = robot_parts(model, world.handles.base_body)
        if parts:
            robot = str(world.robot)
            add_robot(self._message, parts, BASE_FRAME, ROBOT_ENTITY, robot)
            add_robot(self._message, parts, ODOM_FRAME, GHOST_ENTITY, robot, ghost=True)

    def payload(self) -> bytes:
        """The serialized scene."""
        return self._message.SerializeToString()


# --------------------------------------------------------------------------------------------
# events


def _event_level(text: str) -> int:
    lowered = text.lower()
    if "collision" in lowered or "fail" in lowered:
        return Log.ERROR
    if "stall" in lowered or "escape engaged" in lowered:
        return Log.WARNING
    return Log.INFO


def verdict(record: RunRecord) -> tuple[int, str]:
    """The level and text of the final ``/events`` message."""
    s = record.summary
    failure = s.get("failure")
    if s.get("reached"):
        error = s.get("final_goal_error_m")
        ttg = s.get("time_to_goal_s")
        text = "reached"
        if isinstance(error, (int, float)):
            text += f": goal error {error:.3f} m"
        if isinstance(ttg, (int, float)):
            text += f" after {ttg:.2f} s"
        if isinstance(failure, dict):
            text += f" ({failure.get('code')}: {failure.get('text')})"
        return (Log.INFO if failure is None else Log.WARNING), text
    if isinstance(failure, dict):
        return Log.ERROR, f"failure: {failure.get('code')}: {failure.get('text')}"
    if "reached" in s:
        return Log.ERROR, "failure: goal not reached"
    sim = s.get("sim_time_s")
    tail = f" after {sim:.2f} s" if isinstance(sim, (int, float)) else ""
    return Log.INFO, f"finished{tail}"


def stamped_events(events: Sequence[tuple[float, str]]) -> list[tuple[int, int, str]]:
    """``(time ns, Log level, text)`` of each of a trace's ``(t_s, text)`` events, in time
    order."""
    return [
        (max(0, round(t * NS)), _event_level(str(e)), str(e))
        for t, e in sorted(events, key=lambda event: event[0])
    ]


def event_payloads(record: RunRecord, end_ns: int) -> list[tuple[int, bytes]]:
    """``(time, serialized Log)`` for each event, in time order, then the verdict at ``end_ns``."""
    return log_payloads(str(record.name), [*stamped_events(record.trace.events),
                                           (end_ns, *verdict(record))])


def log_payloads(name: str, stamped: Sequence[tuple[int, int, str]]) -> list[tuple[int, bytes]]:
    """``(time, serialized Log)`` of each ``(time ns, level, text)``, in the given order, the
    log's ``name`` the run's."""
    message = Log(name=name)
    out: list[tuple[int, bytes]] = []
    for t_ns, level, text in stamped:
        message.timestamp.seconds, message.timestamp.nanos = divmod(t_ns, NS)
        message.level = level
        message.message = text
        out.append((t_ns, message.SerializeToString()))
    return out
