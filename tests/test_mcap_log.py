"""The MCAP log: read back with mcap's reader, protobuf channels decoded, JSON channels parsed."""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import json
import logging
import math
import os
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap.records import Schema
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

from apf_mj.errors import OutputWriteError
from apf_mj.io import json_ready
from apf_mj.outputs import mcap_log
from apf_mj.outputs.mcap_log import (
    PLOT_FIELDS,
    TELEMETRY_TOPIC,
    TOPIC_SCHEMAS,
    WALL_CLOCK_KEYS,
    write_mcap,
)
from apf_mj.outputs.mcap_robot import encoded_points
from apf_mj.outputs.record import RunRecord, record_from_drive, record_from_run
from apf_mj.sim.trace import MODE_CODES, Trace

NS = 1_000_000_000


def _check_foxglove_json_schema(schema: dict, where: str = "schema") -> None:
    """The rules of Foxglove's JSON-schema reader (``parseJsonSchema`` in its mcap-support
    package): an object with ``properties``, each with one plain type; arrays with typed items."""
    assert schema.get("type") == "object", where
    assert isinstance(schema.get("properties"), dict), where
    for name, field in schema["properties"].items():
        kind = field.get("type")
        assert kind in {"boolean", "string", "number", "integer", "object", "array"}, (where, name)
        if kind == "object":
            _check_foxglove_json_schema(field, f"{where}.{name}")
        elif kind == "array":
            item = field["items"]
            assert item.get("type") in {"boolean", "string", "number", "integer", "object"}
            if item["type"] == "object":
                _check_foxglove_json_schema(item, f"{where}.{name}[]")


class _JsonDecoderFactory(McapDecoderFactory):
    """Decodes JSON channels with a JSON schema."""

    def decoder_for(
        self, message_encoding: str, schema: Schema | None
    ) -> Callable[[bytes], Any] | None:
        if message_encoding != MessageEncoding.JSON:
            return None
        assert schema is not None and schema.encoding == SchemaEncoding.JSONSchema
        _check_foxglove_json_schema(json.loads(schema.data), schema.name)
        return json.loads


@dataclasses.dataclass
class _Log:
    """A written file, read back."""

    path: Path
    counts: dict[str, int]
    record: RunRecord
    schemas: dict[str, tuple[str, str, str]]
    """Per topic: schema name, schema encoding, message encoding."""
    messages: dict[str, list[tuple[int, int, Any]]]
    """Per topic: (log time, publish time, decoded message) in file order."""


def _read(path: Path, counts: dict[str, int], record: RunRecord) -> _Log:
    with path.open("rb") as stream:
        reader = make_reader(
            stream, decoder_factories=[ProtobufDecoderFactory(), _JsonDecoderFactory()]
        )
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        schemas = {
            channel.topic: (
                summary.schemas[channel.schema_id].name,
                summary.schemas[channel.schema_id].encoding,
                channel.message_encoding,
            )
            for channel in summary.channels.values()
        }
        messages: dict[str, list[tuple[int, int, Any]]] = defaultdict(list)
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            messages[channel.topic].append((message.log_time, message.publish_time, decoded))
        assert summary.statistics.message_count == sum(len(m) for m in messages.values())
        assert {c.compression for c in summary.chunk_indexes} <= {"zstd", "lz4"}
    return _Log(path, counts, record, schemas, dict(messages))


@pytest.fixture(scope="session")
def run_record() -> RunRecord:
    """paper-b-env1 (one point obstacle on the line; reaches the goal), run once."""
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario

    return record_from_run(run_scenario(load_scenario("scenarios/paper_b_env1.toml")))


@pytest.fixture(scope="session")
def run_log(run_record: RunRecord, tmp_path_factory: pytest.TempPathFactory) -> _Log:
    path = tmp_path_factory.mktemp("mcap") / "run.mcap"
    counts = write_mcap(path, run_record)
    return _read(path, counts, run_record)


@pytest.fixture(scope="session")
def drive_log(tmp_path_factory: pytest.TempPathFactory) -> _Log:
    """An open-loop drive: no goal, no obstacles."""
    from apf_mj.tools.drive import drive

    record = record_from_drive(drive("ddmr_xl430", 20.0, 25.0, 2.0))
    path = tmp_path_factory.mktemp("mcap") / "drive.mcap"
    counts = write_mcap(path, record)
    return _read(path, counts, record)


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _stamp_ns(stamp: Any) -> int:
    return stamp.seconds * NS + stamp.nanos


def test_topics_have_their_schemas(run_log: _Log) -> None:
    assert set(run_log.schemas) == set(TOPIC_SCHEMAS)
    for topic, (name, schema_encoding, message_encoding) in run_log.schemas.items():
        assert name == TOPIC_SCHEMAS[topic], topic
        if name.startswith("foxglove."):
            assert (schema_encoding, message_encoding) == ("protobuf", "protobuf"), topic
        else:
            assert (schema_encoding, message_encoding) == ("jsonschema", "json"), topic


def test_message_counts(run_log: _Log) -> None:
    ticks = len(run_log.record.trace)
    assert run_log.counts == {topic: len(m) for topic, m in run_log.messages.items()}
    for topic in ("/tf", TELEMETRY_TOPIC):
        assert run_log.counts[topic] == ticks, topic
    assert run_log.counts["/scene"] == 1  # static obstacles only
    assert run_log.counts["/events"] == len(run_log.record.trace.events) + 1
    assert run_log.counts["/summary"] == 1
    duration = run_log.record.trace["t_s"][-1]
    assert run_log.counts["/path/true"] == run_log.counts["/path/odometry"]
    assert duration <= run_log.counts["/path/true"] <= duration + 2  # 1 Hz, and the end


def test_log_times_are_sim_time(run_log: _Log) -> None:
    end = round(run_log.record.summary["sim_time_s"] * NS)
    first, last = math.inf, -math.inf
    for topic, messages in run_log.messages.items():
        times = [log for log, _, _ in messages]
        assert times == sorted(times), topic
        assert all(log == publish for log, publish, _ in messages), topic
        first, last = min(first, times[0]), max(last, times[-1])
    assert first == 0 and last == end
    tf_times = np.array([log for log, _, _ in run_log.messages["/tf"]])
    np.testing.assert_array_equal(tf_times, np.rint(run_log.record.trace["t_s"] * NS))
    assert run_log.messages["/summary"][0][0] == end
    assert run_log.messages["/events"][-1][0] == end


def test_tf_matches_the_trace(run_log: _Log) -> None:
    trace = run_log.record.trace
    qa = run_log.record.world.handles.qpos_adr
    for row in (0, len(trace) // 2, len(trace) - 1):
        log_time, _, message = run_log.messages["/tf"][row]
        true_tf, odom_tf = message.transforms
        assert (true_tf.parent_frame_id, true_tf.child_frame_id) == ("world", "base_link")
        assert (odom_tf.parent_frame_id, odom_tf.child_frame_id) == ("world", "base_link_odom")
        assert _stamp_ns(true_tf.timestamp) == _stamp_ns(odom_tf.timestamp) == log_time
        t = true_tf.translation
        assert (t.x, t.y, t.z) == (trace["x_m"][row], trace["y_m"][row], trace.qpos[row, qa + 2])
        assert t.z == pytest.approx(0.034, abs=0.005)  # the wheel axle
        assert _yaw(true_tf.rotation) == pytest.approx(trace["heading_rad"][row], abs=1e-9)
        o = odom_tf.translation
        assert (o.x, o.y) == (trace["est_x_m"][row], trace["est_y_m"][row])
        assert math.cos(_yaw(odom_tf.rotation) - trace["est_heading_rad"][row]) == pytest.approx(1)


def test_plot_topics_match_the_trace(run_log: _Log) -> None:
    trace = run_log.record.trace
    names = {code: name for name, code in MODE_CODES.items()}
    for row in (0, len(trace) // 3, len(trace) - 1):
        telemetry = run_log.messages[TELEMETRY_TOPIC][row][2]
        assert list(telemetry) == [*PLOT_FIELDS, "mode"]
        for group, fields in PLOT_FIELDS.items():
            message = telemetry[group]
            assert set(message) == {key for key, _, _ in fields}, group
            for key, column, kind in fields:
                value = trace[column][row]
                if not math.isfinite(value):
                    assert message[key] is None
                elif kind == "integer":
                    assert message[key] == int(value) and isinstance(message[key], int)
                else:
                    assert message[key] == value, (group, key)
        mode = telemetry["mode"]
        assert mode == {"mode": int(trace["mode"][row]), "name": names[int(trace["mode"][row])]}
    modes = {m["mode"]["name"] for _, _, m in run_log.messages[TELEMETRY_TOPIC]}
    assert "drive" in modes


def test_summary_message(run_log: _Log) -> None:
    ((log_time, _, summary),) = run_log.messages["/summary"]
    kept = {k: v for k, v in run_log.record.summary.items() if k not in WALL_CLOCK_KEYS}
    assert summary == json_ready(kept)
    assert WALL_CLOCK_KEYS <= set(run_log.record.summary)  # they stay in summary.json
    assert not WALL_CLOCK_KEYS & set(summary)
    assert summary["reached"] is True
    assert summary["final_goal_error_m"] == run_log.record.summary["final_goal_error_m"]


def test_events_and_verdict(run_log: _Log) -> None:
    logs = [(t, m) for t, _, m in run_log.messages["/events"]]
    texts = [m.message for _, m in logs]
    assert texts[:-1] == [text for _, text in run_log.record.trace.events]
    assert "goal reached" in texts
    for (t, message), (t_s, _) in zip(logs[:-1], run_log.record.trace.events, strict=True):
        assert t == _stamp_ns(message.timestamp) == round(t_s * NS)
    for _, message in logs:
        if message.message == "stall detected":  # env1 stalls on the obstacle
            assert message.level == message.WARNING
    assert texts[-1].startswith("reached") and logs[-1][1].level == logs[-1][1].INFO


def test_scene_has_obstacles_influence_and_goal(run_log: _Log) -> None:
    record = run_log.record
    ((log_time, _, scene),) = run_log.messages["/scene"]
    assert log_time == 0
    entities = {e.id: e for e in scene.entities}
    assert set(entities) == {"obstacle_0", "goal", "robot", "robot_odometry"}
    assert entities["robot"].frame_id == "base_link"
    assert entities["robot_odometry"].frame_id == "base_link_odom"
    assert all(entities[i].frame_id == "world" for i in ("obstacle_0", "goal"))
    obstacle = entities["obstacle_0"]
    body, disc = obstacle.cylinders
    geom = record.world.obstacle_geoms[0]
    assert body.size.z == pytest.approx(2 * record.world.model.geom_size[geom][1])
    assert body.size.x == pytest.approx(2 * record.world.obstacle_radius_m[0])
    assert (body.pose.position.x, body.pose.position.y) == tuple(record.world.obstacle_xy[0])
    assert body.pose.position.z == pytest.approx(body.size.z / 2)
    assert body.bottom_scale == body.top_scale == 1.0 and body.pose.orientation.w == 1.0
    assert disc.size.x == pytest.approx(2 * record.influence_radius_m[0]) and disc.color.a < 1
    (loop,) = obstacle.lines
    assert loop.type == loop.LINE_LOOP
    radii = [math.hypot(p.x, p.y) for p in loop.points]
    assert radii == pytest.approx([record.influence_radius_m[0]] * len(radii))
    goal = entities["goal"]
    (circle,) = goal.lines
    assert (circle.pose.position.x, circle.pose.position.y) == record.goal_xy
    assert math.hypot(circle.points[0].x, circle.points[0].y) == pytest.approx(
        record.goal_tolerance_m
    )


def test_paths_grow_and_end_at_the_final_pose(run_log: _Log) -> None:
    trace = run_log.record.trace
    for topic, child, (x, y) in (
        ("/path/true", "base_link", ("x_m", "y_m")),
        ("/path/odometry", "base_link_odom", ("est_x_m", "est_y_m")),
    ):
        sizes = []
        for _, _, update in run_log.messages[topic]:
            path, footprint = update.entities
            assert path.frame_id == "world" and path.lines[0].type == path.lines[0].LINE_STRIP
            assert footprint.frame_id == child and footprint.frame_locked
            sizes.append(len(path.lines[0].points))
        assert sizes == sorted(sizes) and sizes[0] == 1
        last = run_log.messages[topic][-1][2].entities[0].lines[0].points
        assert (last[0].x, last[0].y) == (trace[x][0], trace[y][0])
        assert (last[-1].x, last[-1].y) == (trace[x][-1], trace[y][-1])
        assert len(last) < len(trace)  # decimated
        # every point of every message is a row of the trace, at z = 0, in the path's order
        rows = {(a, b): k for k, (a, b) in enumerate(
            zip(trace[x].tolist(), trace[y].tolist(), strict=True))}
        for _, _, update in run_log.messages[topic]:
            points = update.entities[0].lines[0].points
            assert all(p.z == 0.0 for p in points)
            order = [rows[(p.x, p.y)] for p in points]
            assert order == sorted(order)
        footprint = run_log.messages[topic][0][2].entities[1]
        handles = run_log.record.world.handles
        radius = handles.footprint_radius_m
        circle = footprint.lines[0]
        assert circle.pose.position.x == pytest.approx(handles.footprint_offset_m)
        assert math.hypot(circle.points[0].x, circle.points[0].y) == pytest.approx(radius)
        # the rectangle: its four corners at the half sizes
        corners = {(round(p.x, 9), round(p.y, 9)) for p in footprint.lines[2].points}
        hl, hw = handles.footprint_half_length_m, handles.footprint_half_width_m
        assert corners == {(round(a * hl, 9), round(b * hw, 9)) for a in (1, -1) for b in (1, -1)}


def test_encoded_points_parse_as_points_added_one_by_one() -> None:
    """A line's points appended from their encodings equal points added one by one, zeros,
    negative zeros and extremes too."""
    from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive

    x = np.array([0.0, -0.0, 1.5, -2.25e-300, 1e300, 3.0, math.pi])
    y = np.array([0.0, 2.0, -0.0, 7.0, -1e-310, 0.1, -math.e])
    merged = LinePrimitive()
    merged.MergeFromString(encoded_points(x[:3], y[:3]).tobytes())
    merged.MergeFromString(encoded_points(x[3:], y[3:]).tobytes())
    added = LinePrimitive()
    for a, b in zip(x.tolist(), y.tolist(), strict=True):
        added.points.add(x=a, y=b, z=0.0)
    assert merged == added
    assert merged.SerializeToString() == added.SerializeToString()


def test_drive_record_writes_a_valid_file(drive_log: _Log) -> None:
    ticks = len(drive_log.record.trace)
    assert set(drive_log.schemas) == set(TOPIC_SCHEMAS)
    assert drive_log.counts["/tf"] == drive_log.counts[TELEMETRY_TOPIC] == ticks
    telemetry = [m for _, _, m in drive_log.messages[TELEMETRY_TOPIC]]
    assert "goal" not in telemetry[0]  # no goal: no goal distance
    ((_, _, scene),) = drive_log.messages["/scene"]
    assert [e.id for e in scene.entities] == ["robot", "robot_odometry"]  # only the robot
    assert telemetry[ticks // 2]["field"] == {"force_x": None, "force_y": None}  # no field
    assert telemetry[0]["clearance"] == {"clearance_m": None}  # no obstacle
    assert drive_log.messages["/events"][-1][2].message.startswith("finished")
    kept = {k: v for k, v in drive_log.record.summary.items() if k not in WALL_CLOCK_KEYS}
    assert drive_log.messages["/summary"][0][2] == json_ready(kept)


def _first_rows(record: RunRecord, rows: int, mocap: np.ndarray | None = None) -> RunRecord:
    """The first ``rows`` ticks of ``record`` (small files for the tests that need their own)."""
    trace = record.trace
    t_end = trace["t_s"][rows - 1]
    short = Trace(
        trace.data[:rows].copy(),
        [(t, e) for t, e in trace.events if t <= t_end],
        trace.qpos[:rows].copy(),
        trace.mocap_pos[:rows].copy() if mocap is None else mocap,
    )
    summary = {**record.summary, "sim_time_s": float(t_end)}
    return dataclasses.replace(record, trace=short, summary=summary)


def test_moving_obstacles_move_with_their_frames(run_record: RunRecord, tmp_path: Path) -> None:
    """A moving obstacle is drawn about its own frame, frame-locked; /tf moves that frame to
    the recorded centre every tick; /scene is written once."""
    n = 400
    mocap = np.zeros((n, 1, 3))
    mocap[:, 0, 0] = np.linspace(0.5, 1.0, n)
    mocap[:, 0, 1] = 0.3
    record = _first_rows(run_record, n, mocap)
    record.world = dataclasses.replace(run_record.world, obstacle_mocap=(0,))
    path = tmp_path / "moving.mcap"
    counts = write_mcap(path, record)
    log = _read(path, counts, record)
    assert counts["/scene"] == 1
    ((log_time, _, scene),) = log.messages["/scene"]
    assert log_time == 0
    entities = {e.id: e for e in scene.entities}
    assert set(entities) == {"obstacle_0", "goal", "robot", "robot_odometry"}
    obstacle = entities["obstacle_0"]
    assert obstacle.frame_id == mcap_log.obstacle_frame(0) == "obstacle_0"
    assert obstacle.frame_locked and not entities["goal"].frame_locked
    for pose in [c.pose for c in obstacle.cylinders] + [line.pose for line in obstacle.lines]:
        assert (pose.position.x, pose.position.y) == (0.0, 0.0)
    for row in (0, n // 2, n - 1):
        log_time, _, tf = log.messages["/tf"][row]
        frames = {t.child_frame_id: t for t in tf.transforms}
        assert set(frames) == {"base_link", "base_link_odom", "obstacle_0"}
        moved = frames["obstacle_0"]
        assert moved.parent_frame_id == "world" and _stamp_ns(moved.timestamp) == log_time
        assert (moved.translation.x, moved.translation.y, moved.translation.z) == (
            *mocap[row, 0, :2], 0.0)
        assert moved.rotation.w == 1.0
        # the base frames are those of a run without movers
        base = frames["base_link"]
        qa = record.world.handles.qpos_adr
        assert (base.translation.x, base.translation.y) == tuple(record.trace.qpos[row, qa:qa + 2])


def test_a_failed_write_leaves_the_old_file(
    run_record: RunRecord, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    record = _first_rows(run_record, 200)
    target = tmp_path / "run.mcap"
    target.write_bytes(b"old")

    real_open = mcap_log._open_writer

    class _FailingClose:
        """The real writer, whose close fails once the chunks are written."""

        def __init__(self, *args: Any) -> None:
            self._writer = real_open(*args)

        def __getattr__(self, name: str) -> Any:
            return getattr(self._writer, name)

        def close(self) -> None:
            self._writer.close()
            raise OSError("disk full")

    monkeypatch.setattr(mcap_log, "_open_writer", _FailingClose)
    with pytest.raises(OutputWriteError, match=f"^cannot write {target}: disk full$"):
        write_mcap(target, record)
    monkeypatch.undo()
    bad = dataclasses.replace(record, summary={**record.summary, "bad": object()})
    with pytest.raises(TypeError):
        write_mcap(target, bad)
    with pytest.raises(ValueError, match="path_rate_hz"):
        write_mcap(target, record, path_rate_hz=0.0)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["run.mcap"]
    assert write_mcap(target, record)["/tf"] == 200
    assert target.read_bytes()[:5] == b"\x89MCAP"


def test_a_full_disk_is_one_error_naming_the_file_and_no_line_per_message(
    run_record: RunRecord, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    caplog: pytest.LogCaptureFixture,
) -> None:
    """The SDK logged a line for every message after a failed write (hundreds for a short run)
    and then raised a RuntimeError; now the disk's own error is raised once, naming the file."""
    target = tmp_path / "run.mcap"
    real_atomic = mcap_log.atomic_file

    class _Disk:
        """A file on a disk that is full after ``room`` bytes."""

        def __init__(self, handle: Any, room: int) -> None:
            self._handle, self._room = handle, room

        def __getattr__(self, name: str) -> Any:
            return getattr(self._handle, name)

        def write(self, data: bytes) -> int:
            if len(data) > self._room:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            self._room -= len(data)
            return self._handle.write(data)

    @contextlib.contextmanager
    def nearly_full(path, mode="wb"):
        with real_atomic(path, mode) as handle:
            yield _Disk(handle, 2000)

    monkeypatch.setattr(mcap_log, "atomic_file", nearly_full)
    with caplog.at_level(logging.DEBUG), pytest.raises(OutputWriteError) as caught:
        write_mcap(target, run_record)
    assert str(caught.value) == f"cannot write {target}: No space left on device"
    assert caught.value.errno == errno.ENOSPC
    assert [r.getMessage() for r in caplog.records if r.name.startswith("foxglove")] == []
    assert list(tmp_path.iterdir()) == []  # no part of a file left


def test_the_same_record_gives_the_same_bytes(run_record: RunRecord, tmp_path: Path) -> None:
    """Log times are simulated time and compression runs on the calling thread."""
    record = _first_rows(run_record, 300)
    first, second = tmp_path / "a.mcap", tmp_path / "b.mcap"
    write_mcap(first, record)
    write_mcap(second, record)
    assert first.read_bytes() == second.read_bytes()
    assert first.stat().st_size > 1000


def test_two_runs_with_the_same_seed_give_the_same_bytes(tmp_path: Path) -> None:
    """Nothing of the wall clock reaches the file: not the summary's wall-clock figures (which
    differ between the runs and stay in the summary), not the header, not the log times."""
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario

    files, summaries = [], []
    for name in ("first", "second"):
        result = run_scenario(load_scenario("scenarios/paper_b_env1.toml", ["duration_s=5"]))
        path = tmp_path / name / "run.mcap"
        path.parent.mkdir()
        write_mcap(path, record_from_run(result))
        files.append(path.read_bytes())
        summaries.append(result.summary)
    assert summaries[0]["wall_time_s"] != summaries[1]["wall_time_s"]
    assert files[0] == files[1]
    assert len(files[0]) > 1000
    with (tmp_path / "first" / "run.mcap").open("rb") as stream:
        header = make_reader(stream).get_header()
    assert header.library.startswith("foxglove-sdk")
