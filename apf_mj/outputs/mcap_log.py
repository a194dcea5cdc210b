"""The MCAP log for Foxglove (``run.mcap``): the file, its channels and the order of its
messages; the messages themselves are built in :mod:`apf_mj.outputs.mcap_topics`,
:mod:`apf_mj.outputs.mcap_robot` and :mod:`apf_mj.outputs.mcap_scan`, which the live stream
(:mod:`apf_mj.outputs.mcap_live`) uses too. See docs/outputs.md.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import foxglove
import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

from apf_mj.io import GuardedStream, atomic_file
from apf_mj.outputs.interrupts import Held, held_interrupts
from apf_mj.outputs.mcap_robot import (
    BASE_FRAME,
    GHOST_ENTITY,
    NS,
    ODOM_FRAME,
    ODOM_RGBA,
    ROBOT_ENTITY,
    TRUE_RGBA,
    WORLD_FRAME,
    PathWriter,
    obstacle_frame,
    path_ticks,
    tf_payloads,
)
from apf_mj.outputs.mcap_scan import SCAN_TOPIC, lidar_transform, scan_payloads
from apf_mj.outputs.mcap_topics import (
    PLOT_FIELDS,
    TELEMETRY_TOPIC,
    TOPIC_SCHEMAS,
    WALL_CLOCK_KEYS,
    Channels,
    end_ns,
    event_payloads,
    scene_payload,
    summary_payload,
    summary_schema,
    telemetry_groups,
    telemetry_payloads,
    telemetry_schema,
)
from apf_mj.outputs.record import RunRecord
from apf_mj.sim.trace import TRACE_COLUMNS

__all__ = [
    "PLOT_FIELDS", "TELEMETRY_TOPIC", "TOPIC_SCHEMAS", "WORLD_FRAME", "BASE_FRAME", "ODOM_FRAME",
    "ROBOT_ENTITY", "GHOST_ENTITY", "WALL_CLOCK_KEYS", "obstacle_frame", "write_mcap"
]

_COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}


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
    end = end_ns(record, tick_ns)
    moving = [i for i, m in enumerate(record.world.obstacle_mocap) if m >= 0]
    # first, so that a summary that is not JSON fails before any work
    summary_value, summary = summary_payload(record.summary)
    # per-tick payloads, one list per topic, written interleaved in time order below; made
    # before the writer, while an interrupt still ends the work at once
    groups = telemetry_groups(record)
    tf_bytes = tf_payloads(record, ns, moving)
    telemetry_bytes = telemetry_payloads(data, groups, trace.modes)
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
    ch = Channels(context)
    per_tick: list[tuple[str, int, list[bytes]]] = [
        ("/tf", ch.protobuf("/tf", FrameTransforms), tf_bytes),
        (TELEMETRY_TOPIC, ch.json(TELEMETRY_TOPIC, TOPIC_SCHEMAS[TELEMETRY_TOPIC],
                                  telemetry_schema(groups, trace.modes)), telemetry_bytes),
    ]

    scene_channel = ch.protobuf("/scene", SceneUpdate)
    true_channel = ch.protobuf("/path/true", SceneUpdate)
    odom_channel = ch.protobuf("/path/odometry", SceneUpdate)
    published = path_ticks(data[:, _COL["t_s"]], path_rate_hz)
    true_path = PathWriter("true", BASE_FRAME, TRUE_RGBA, data[:, _COL["x_m"]],
                           data[:, _COL["y_m"]], published, path_step_m, record)
    odom_path = PathWriter("odometry", ODOM_FRAME, ODOM_RGBA, data[:, _COL["est_x_m"]],
                           data[:, _COL["est_y_m"]], published, path_step_m, record)
    events_channel = ch.protobuf("/events", Log)
    events = event_payloads(record, end)
    summary_channel = ch.json("/summary", "apf_mj.Summary", summary_schema(summary_value))
    counts = ch.counts

    scene_channel.log(scene_payload(record, moving), log_time=0)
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
    summary_channel.log(summary, log_time=end)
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

