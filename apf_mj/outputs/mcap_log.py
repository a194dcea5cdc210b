"""The MCAP log for Foxglove (``run.mcap``): topics, frames and the scene; see docs/outputs.md.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Sequence
from types import MappingProxyType
from typing import Any

import foxglove
import mujoco
import numpy as np
import orjson
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap_protobuf.schema import build_file_descriptor_set

from apf_mj.io import GuardedStream, atomic_file, json_ready
from apf_mj.outputs.interrupts import Held, held_interrupts
from apf_mj.outputs.mcap_robot import (
    BASE_FRAME,
    FLOOR_Z_M,
    GHOST_ENTITY,
    NS,
    ODOM_FRAME,
    ODOM_RGBA,
    ROBOT_ENTITY,
    TRUE_RGBA,
    WORLD_FRAME,
    PathWriter,
    add_circle,
    add_robot,
    obstacle_frame,
    path_ticks,
    robot_parts,
    set_color,
    set_pose,
    tf_payloads,
)
from apf_mj.outputs.mcap_scan import SCAN_TOPIC, lidar_transform, scan_payloads
from apf_mj.outputs.record import RunRecord
from apf_mj.sim.trace import TRACE_COLUMNS

__all__ = [
    "PLOT_FIELDS", "TELEMETRY_TOPIC", "TOPIC_SCHEMAS", "WORLD_FRAME", "BASE_FRAME", "ODOM_FRAME",
    "ROBOT_ENTITY", "GHOST_ENTITY", "WALL_CLOCK_KEYS", "obstacle_frame", "write_mcap"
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


def write_mcap(
    path: str | os.PathLike[str],
    record: RunRecord,
    *,
    path_rate_hz: float = 1.0,
    path_step_m: float = 0.01,
) -> dict[str, int]:
    """Write ``record`` as an MCAP file at ``path``; return the message count per topic.

    The file is written to a temporary file in the same folder and renamed onto ``path`` when it
    is complete (a full disk: an OutputWriteError). ``path_rate_hz`` is how often the path
    topics are published (plus once at the last tick); ``path_step_m`` is the smallest distance
    between two points of a drawn path (published positions are always points).
    """
    if not path_rate_hz > 0:
        raise ValueError(f"path_rate_hz must be > 0, got {path_rate_hz!r}")
    with atomic_file(path) as f, GuardedStream(f) as guarded, held_interrupts() as held:
        return _write(guarded, record, path_rate_hz, path_step_m, held)  # one error; signals held


# --------------------------------------------------------------------------------------------
# the file


class _Channels:
    """Channel registration and counting in one logging context (one file)."""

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


def _open_writer(stream: Any, context: foxglove.Context) -> foxglove.mcap.MCAPWriter:
    """A chunked, zstd-compressed writer (foxglove-sdk's, written in Rust: about a microsecond
    a message) on ``stream``, compressing on this thread so a file is the same every time.

    Chunks of 4 MiB (the SDK's default is 1 MiB) at zstd's level 1 (its default is 3): each
    ``/path/*`` message repeats the path so far, which compresses against the previous one
    when both are in one chunk, and level 1 takes about half the time of level 3; a 600 s
    run's file is still about a fifth smaller than with the defaults.
    """
    options = foxglove.mcap.MCAPWriteOptions(compression_threads=0, compression_level=1,
                                             chunk_size=4 << 20)
    return foxglove.open_mcap(stream, context=context, writer_options=options)


def _write(stream: Any, record: RunRecord, path_rate_hz: float, path_step_m: float,
           held: Held) -> dict[str, int]:
    trace = record.trace
    n = len(trace)
    data = trace.data
    ns = np.rint(data[:, _COL["t_s"]] * NS).astype(np.int64) if n else np.zeros(0, np.int64)
    tick_ns: list[int] = ns.tolist()
    end_ns = _end_ns(record, tick_ns)
    moving = [i for i, m in enumerate(record.world.obstacle_mocap) if m >= 0]
    # first, so that a summary that is not JSON fails before any work; without the wall-clock
    # figures, so that a run's file is the same byte for byte every time
    summary_value = json_ready(
        {k: v for k, v in record.summary.items() if k not in WALL_CLOCK_KEYS})
    summary = json.dumps(summary_value, separators=(",", ":"), allow_nan=False).encode()
    # per-tick payloads, one list per topic, written interleaved in time order below; made
    # before the writer, while an interrupt still ends the work at once
    groups = [g for g in PLOT_FIELDS if g != "goal" or record.goal_xy is not None]
    tf_bytes = tf_payloads(record, ns, moving)
    telemetry_bytes = _telemetry_payloads(data, groups, trace.modes)
    held.hold()  # from here the Rust writer calls Python's write: interrupts wait for check()

    context = foxglove.Context()
    writer = _open_writer(stream, context)
    writer.write_metadata(
        "apf_mj",
        {
            "name": str(record.name),
            "robot": str(record.world.robot),
            "ticks": str(n),
        },
    )
    ch = _Channels(context)
    per_tick: list[tuple[str, int, list[bytes]]] = [
        ("/tf", ch.protobuf("/tf", FrameTransforms), tf_bytes),
        (TELEMETRY_TOPIC, ch.json(TELEMETRY_TOPIC, TOPIC_SCHEMAS[TELEMETRY_TOPIC],
                                  _telemetry_schema(groups, trace.modes)), telemetry_bytes),
    ]

    scene_channel = ch.protobuf("/scene", SceneUpdate)
    scene = _SceneWriter(record, moving)
    true_channel = ch.protobuf("/path/true", SceneUpdate)
    odom_channel = ch.protobuf("/path/odometry", SceneUpdate)
    published = path_ticks(data[:, _COL["t_s"]], path_rate_hz)
    true_path = PathWriter("true", BASE_FRAME, TRUE_RGBA, data[:, _COL["x_m"]],
                           data[:, _COL["y_m"]], published, path_step_m, record)
    odom_path = PathWriter("odometry", ODOM_FRAME, ODOM_RGBA, data[:, _COL["est_x_m"]],
                           data[:, _COL["est_y_m"]], published, path_step_m, record)
    events_channel = ch.protobuf("/events", Log)
    events = _event_payloads(record, end_ns)
    summary_channel = ch.json("/summary", "apf_mj.Summary", _summary_schema(summary_value))
    counts = ch.counts

    scene_channel.log(scene.payload(), log_time=0)
    counts["/scene"] += 1
    ((_, tf_channel, _), (_, telemetry_channel, _)) = per_tick
    try:
        logged = _log_ticks(tick_ns, (tf_channel, tf_bytes), (telemetry_channel, telemetry_bytes),
                            (events_channel, events), published,
                            ((true_channel, true_path), (odom_channel, odom_path)), held.check)
    except BaseException:  # an interrupt: the file is removed, closed first all the same
        writer.close()
        raise
    for topic, _, payloads in per_tick:
        counts[topic] = len(payloads)
    counts["/path/true"] = counts["/path/odometry"] = len(published)
    for e_ns, e_data in events[logged:]:
        events_channel.log(e_data, log_time=e_ns)
    counts["/events"] = len(events)
    if trace.scans:
        tf_channel.log(lidar_transform(record), log_time=0)
        counts["/tf"] += 1
        scan_channel = ch.protobuf(SCAN_TOPIC, LaserScan)
        for ns_scan, payload in scan_payloads(trace.scans):
            scan_channel.log(payload, log_time=ns_scan)
        counts[SCAN_TOPIC] = len(trace.scans)
    summary_channel.log(summary, log_time=end_ns)
    counts["/summary"] = 1
    writer.close()
    return dict(counts)


def _log_ticks(
    tick_ns: list[int],
    tf: tuple[foxglove.Channel, list[bytes]],
    telemetry: tuple[foxglove.Channel, list[bytes]],
    events: tuple[foxglove.Channel, list[tuple[int, bytes]]],
    published: Sequence[int],
    paths: Sequence[tuple[foxglove.Channel, PathWriter]], check: Callable[[], None],
) -> int:
    """Log the per-tick topics in time order: at each tick the events due by then, its frames
    and telemetry, then the paths where it is a published tick; returns how many events were
    logged (the rest come after the last tick); ``check()`` between stretches delivers a held
    interrupt.

    The ticks run in stretches between the ticks where an event or a path comes, each a plain
    loop of two writes a tick, and every payload is bytes already: straight to the channels'
    Rust side (``Channel.log`` only checks the type first, which costs more than the write).
    """
    log_tf, log_telemetry = tf[0].base.log, telemetry[0].base.log
    log_event = events[0].base.log
    tf_bytes, telemetry_bytes = tf[1], telemetry[1]
    if len(tf_bytes) != len(tick_ns) or len(telemetry_bytes) != len(tick_ns):
        raise ValueError("a per-tick topic has a payload count other than the ticks'")
    due = np.searchsorted(np.asarray(tick_ns, dtype=np.int64),
                          [t for t, _ in events[1]]).tolist()  # first tick at or after each
    path_set = set(published)
    start = logged = 0
    for stop in sorted({*due, *(i + 1 for i in published), len(tick_ns)}):
        check()
        while logged < len(due) and due[logged] <= start:
            log_event(events[1][logged][1], events[1][logged][0], None)
            logged += 1
        for t, frames, numbers in zip(tick_ns[start:stop], tf_bytes[start:stop],
                                      telemetry_bytes[start:stop], strict=True):
            log_tf(frames, t, None)
            log_telemetry(numbers, t, None)
        if stop - 1 in path_set:
            t = tick_ns[stop - 1]
            for channel, writer in paths:
                channel.base.log(writer.payload(stop - 1, t), t, None)
        start = stop
    return logged


def _end_ns(record: RunRecord, tick_ns: list[int]) -> int:
    """Time of the verdict and the summary: the end of the simulation."""
    end = tick_ns[-1] if tick_ns else 0
    sim = record.summary.get("sim_time_s")
    if isinstance(sim, (int, float)) and math.isfinite(sim):
        end = max(end, round(sim * NS))
    if record.trace.events:
        end = max(end, round(max(t for t, _ in record.trace.events) * NS))
    return int(end)


# --------------------------------------------------------------------------------------------
# per-tick topics (the robot's frames in /tf: apf_mj.outputs.mcap_robot)


# JSON schemas. Foxglove derives the message fields from the schema and accepts only a plain
# "type" string per property (no type lists such as ["number", "null"], no "null" type), objects
# with "properties" and arrays with typed "items"; values may still be null.


def _telemetry_schema(groups: Sequence[str], modes: Sequence[str]) -> dict:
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


def _summary_schema(summary: dict) -> dict:
    """The JSON schema of ``/summary``, inferred from the (JSON-ready) summary."""
    schema = _value_schema(summary) or {"type": "object", "properties": {}}
    return {"title": "apf_mj run summary", **schema}


def _mode_schema(modes: Sequence[str]) -> dict:
    return {
        "title": "mode",
        "type": "object",
        "properties": {
            "mode": {"type": "integer", "description": "controller mode code"},
            "name": {"type": "string", "enum": [*modes, "unknown"]},
        },
    }


def _telemetry_payloads(data: np.ndarray, groups: Sequence[str],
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


def _verdict(record: RunRecord) -> tuple[int, str]:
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


def _event_payloads(record: RunRecord, end_ns: int) -> list[tuple[int, bytes]]:
    """``(time, serialized Log)`` for each event, in time order, then the verdict at ``end_ns``."""
    message = Log(name=str(record.name))
    stamped = [
        (max(0, round(t * NS)), _event_level(str(e)), str(e))
        for t, e in sorted(record.trace.events, key=lambda event: event[0])
    ]
    stamped.append((end_ns, *_verdict(record)))
    out: list[tuple[int, bytes]] = []
    for t_ns, level, text in stamped:
        message.timestamp.seconds, message.timestamp.nanos = divmod(t_ns, NS)
        message.level = level
        message.message = text
        out.append((t_ns, message.SerializeToString()))
    return out
