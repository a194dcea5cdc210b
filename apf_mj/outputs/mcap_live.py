"""The topics of ``run.mcap`` published while a run goes on: :class:`LiveTopics`.

The live stream carries the file's topics with the file's schemas, and its messages are built by
the file's own code (:mod:`apf_mj.outputs.mcap_topics`, :mod:`apf_mj.outputs.mcap_robot`,
:mod:`apf_mj.outputs.mcap_scan`), given the rows of the trace a slice at a time: the rows since
the last publication. So a run streamed live has, topic by topic, the messages of its
``run.mcap`` (``tests/test_mcap_live.py`` holds the two to the same bytes), plus what only a
live stream has: the scene and the lidar's frame again for a client that joins late
(:meth:`LiveTopics.republish`) and the lines of :meth:`LiveTopics.note` in ``/events``.

The messages go to the channels of a ``foxglove.Context``: a WebSocket server's
(``apf-mj view --foxglove``, :mod:`apf_mj.tools.foxglove_live`), an MCAP writer's, or both.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import foxglove
import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

from apf_mj.outputs.mcap_robot import (
    BASE_FRAME,
    NS,
    ODOM_FRAME,
    ODOM_RGBA,
    TRUE_RGBA,
    PathWriter,
    period_starts,
    start_height_m,
    tf_payloads,
)
from apf_mj.outputs.mcap_scan import SCAN_TOPIC, lidar_transform, scan_payloads
from apf_mj.outputs.mcap_topics import (
    TELEMETRY_TOPIC,
    TOPIC_SCHEMAS,
    Channels,
    end_ns,
    log_payloads,
    scene_payload,
    stamped_events,
    summary_payload,
    summary_schema,
    telemetry_groups,
    telemetry_payloads,
    telemetry_schema,
    verdict,
)
from apf_mj.outputs.record import RunRecord
from apf_mj.sim.trace import COLUMN, Trace

__all__ = ["LiveTopics", "TraceCursor"]

#: Level of a :meth:`LiveTopics.note` by its name.
_LEVELS = {"info": Log.INFO, "warning": Log.WARNING, "error": Log.ERROR}


class LiveTopics:
    """The topics of ``run.mcap`` in ``context``, published a slice of rows at a time.

    ``record`` is the run's geometry (world, goal, influence circles, waypoints; its trace and
    summary are not read); ``modes`` names the mode codes, for ``/telemetry``'s schema;
    ``lidar``: whether there is a ``/scan`` topic (and a lidar frame in ``/tf``).
    ``path_rate_hz`` and ``path_step_m`` are :func:`~apf_mj.outputs.mcap_log.write_mcap`'s.
    The channels are made here, once; ``/summary``'s, whose schema is inferred from a run's
    summary, is made when the run ends and closed when the next begins.

    A run is :meth:`begin`, :meth:`publish` for each slice of new rows, then :meth:`finish`;
    log times are the simulated times, ns, as in the file.
    """

    def __init__(self, context: foxglove.Context, record: RunRecord, modes: Sequence[str],
                 lidar: bool, path_rate_hz: float = 1.0, path_step_m: float = 0.01) -> None:
        if not path_rate_hz > 0:
            raise ValueError(f"path_rate_hz must be > 0, got {path_rate_hz!r}")
        self._channels = Channels(context)
        ch = self._channels
        self._groups = telemetry_groups(record)
        self._tf = ch.protobuf("/tf", FrameTransforms)
        self._telemetry = ch.json(TELEMETRY_TOPIC, TOPIC_SCHEMAS[TELEMETRY_TOPIC],
                                  telemetry_schema(self._groups, modes))
        self._scene = ch.protobuf("/scene", SceneUpdate)
        self._true_channel = ch.protobuf("/path/true", SceneUpdate)
        self._odom_channel = ch.protobuf("/path/odometry", SceneUpdate)
        self._events = ch.protobuf("/events", Log)
        self._scan = ch.protobuf(SCAN_TOPIC, LaserScan) if lidar else None
        self._summary: foxglove.Channel | None = None
        self._rate_hz = float(path_rate_hz)
        self._step_m = float(path_step_m)
        self._record = record
        self._moving = [i for i, m in enumerate(record.world.obstacle_mocap) if m >= 0]
        self._rows = 0
        self._last_ns = 0

    @property
    def counts(self) -> dict[str, int]:
        """Messages published so far per topic, over all runs."""
        return dict(self._channels.counts)

    @property
    def last_ns(self) -> int:
        """The log time of the last row published (0 before the first)."""
        return self._last_ns

    # --- a run ------------------------------------------------------------------------------

    def begin(self, record: RunRecord | None = None) -> None:
        """A run starts (``record``: its geometry, where it changed): the paths start afresh,
        and the scene and the lidar's frame are published at time 0."""
        if record is not None:
            self._record = record
        if self._summary is not None:
            self._summary.close()
            self._summary = None
        self._rows = 0
        self._last_ns = 0
        self._last_t_s: float | None = None
        self._odom_z_m = math.nan
        self._pending: list[np.ndarray] = []  # rows since the paths were last published
        self._path_row = -1  # the last row the paths were published at
        self._paths = tuple(
            (channel, PathWriter(name, frame, rgba, np.zeros(0), np.zeros(0), (),
                                 self._step_m, self._record), COLUMN[x], COLUMN[y])
            for channel, name, frame, rgba, x, y in (
                (self._true_channel, "true", BASE_FRAME, TRUE_RGBA, "x_m", "y_m"),
                (self._odom_channel, "odometry", ODOM_FRAME, ODOM_RGBA, "est_x_m", "est_y_m")))
        self.republish(0)

    def republish(self, t_ns: int | None = None, scene: RunRecord | None = None) -> None:
        """The scene (of ``scene``, a record whose geometry changed, e.g. an influence radius)
        and the lidar's frame again, at ``t_ns`` (default: the last row's time): for a client
        that subscribed after they were published."""
        if scene is not None:
            self._record = scene
        t = self._last_ns if t_ns is None else int(t_ns)
        self._log(self._scene, scene_payload(self._record, self._moving), t)
        if self._scan is not None:
            self._log(self._tf, lidar_transform(self._record), t)

    def publish(self, rows: Trace, last: bool = False) -> int:
        """Publish the rows that follow those published so far (``rows``: their trace, its
        events and scans those that are new since the last call): ``/tf`` and ``/telemetry``
        one message per row, the events and scans, and the paths at each row that is the first
        of a period (``last``: the run's last rows, whose last row is published too, if it was
        not already). Returns how many rows it published."""
        n = len(rows)
        data = rows.data
        published: list[int] = []
        if n:
            t_s = data[:, COLUMN["t_s"]]
            ns = np.rint(t_s * NS).astype(np.int64)
            record = dataclasses.replace(self._record, trace=rows)
            if self._rows == 0:
                self._odom_z_m = start_height_m(record)
            tf = tf_payloads(record, ns, self._moving, odom_z_m=self._odom_z_m)
            telemetry = telemetry_payloads(data, self._groups, rows.modes)
            log_tf, log_telemetry = self._tf.base.log, self._telemetry.base.log
            for t, frames, numbers in zip(ns.tolist(), tf, telemetry, strict=True):
                log_tf(frames, t, None)
                log_telemetry(numbers, t, None)
            counts = self._channels.counts
            counts["/tf"] += n
            counts[TELEMETRY_TOPIC] += n
            self._last_ns = int(ns[-1])
            self._pending.append(data)
            starts = period_starts(t_s, self._rate_hz, self._last_t_s)
            self._last_t_s = float(t_s[-1])
            published = [self._rows + i for i in starts]
            self._rows += n
        if last and self._rows and self._path_row < self._rows - 1:
            published.append(self._rows - 1)
        if published:
            self._publish_paths(sorted(set(published)))
        for t, payload in log_payloads(str(self._record.name), stamped_events(rows.events)):
            self._log(self._events, payload, t)
        if self._scan is not None:
            for t, payload in scan_payloads(rows.scans):
                self._log(self._scan, payload, t)
        return n

    def _publish_paths(self, published: list[int]) -> None:
        """The paths at each of the rows ``published`` (among the rows since the paths were
        last published, :attr:`_pending`)."""
        data = np.concatenate(self._pending)
        self._pending = []
        first = self._rows - len(data)
        ns = np.rint(data[:, COLUMN["t_s"]] * NS).astype(np.int64)
        for channel, writer, x, y in self._paths:
            writer.add(data[:, x], data[:, y], published)
            for row in published:
                t = int(ns[row - first])
                self._log(channel, writer.payload(row, t), t)
        self._path_row = published[-1]

    def finish(self, record: RunRecord) -> None:
        """The run is over (``record``: its whole trace and its summary): the verdict in
        ``/events`` and ``/summary``, at the end of the simulation, as in the file."""
        tick_ns = [self._last_ns] if self._rows else []
        end = end_ns(record, tick_ns)
        for t, payload in log_payloads(str(record.name), [(end, *verdict(record))]):
            self._log(self._events, payload, t)
        value, summary = summary_payload(record.summary)
        self._summary = self._channels.json("/summary", TOPIC_SCHEMAS["/summary"],
                                            summary_schema(value))
        self._log(self._summary, summary, end)
        self._last_ns = max(self._last_ns, end)

    def note(self, text: str, level: str = "info", t_ns: int | None = None) -> None:
        """A line of the live stream's own in ``/events`` (``level``: ``"info"``,
        ``"warning"`` or ``"error"``), at ``t_ns`` (default: the last row's time)."""
        t = self._last_ns if t_ns is None else int(t_ns)
        ((_, payload),) = log_payloads(str(self._record.name), [(t, _LEVELS[level], text)])
        self._log(self._events, payload, t)

    def _log(self, channel: foxglove.Channel, payload: bytes, t_ns: int) -> None:
        channel.base.log(payload, t_ns, None)
        topic = channel.topic()
        self._channels.counts[topic] = self._channels.counts.get(topic, 0) + 1


class TraceCursor:
    """The rows of a running :class:`~apf_mj.sim.simulation.Simulation`'s trace not yet taken,
    read from its recorder without copying the rows taken before (``Simulation.trace`` copies
    them all)."""

    def __init__(self) -> None:
        self.rows = 0
        """Rows taken so far."""
        self._events = 0
        self._scans = 0

    def take(self, sim: Any) -> Trace:
        """The rows, events and scans recorded since the last call, as a :class:`Trace`."""
        recorder = sim.recorder
        n = recorder.count
        a = self.rows
        events = recorder.events[self._events:]
        scans = recorder.scans[self._scans:]
        self.rows, self._events, self._scans = n, self._events + len(events), \
            self._scans + len(scans)
        return Trace(recorder.table[a:n].copy(), events, recorder.qpos_table[a:n].copy(),
                     recorder.mocap_table[a:n].copy(), sim.adapter.mode_names(), scans)
