"""The live stream's topics (``apf_mj.outputs.mcap_live``) against ``run.mcap``: a run published
a slice of rows at a time, recorded by an MCAP writer on the same context, has the file's
messages topic by topic, byte for byte."""

from __future__ import annotations

import random
from collections import defaultdict
from pathlib import Path

import foxglove
import numpy as np
import pytest
from mcap.reader import make_reader

from apf_mj.experiments.runner import RunResult
from apf_mj.experiments.scenario import load_scenario
from apf_mj.outputs.mcap_live import LiveTopics, TraceCursor
from apf_mj.outputs.mcap_log import write_mcap
from apf_mj.outputs.mcap_robot import PathPoints, path_points
from apf_mj.outputs.record import record_from_run
from apf_mj.sim.driver import run_simulation
from apf_mj.sim.simulation import Simulation
from apf_mj.sim.trace import MODE_CODES, TRACE_COLUMNS, Trace


def _messages(path: Path) -> tuple[dict[str, list[tuple[int, bytes]]], dict[str, bytes]]:
    """Each topic's (log time, data) in the file's order, and each topic's schema data."""
    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    schemas: dict[str, bytes] = {}
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            out[channel.topic].append((message.log_time, message.data))
            schemas[channel.topic] = schema.data
    return dict(out), schemas


def _stream(scenario, tmp_path: Path, seed: int) -> tuple[Path, Path, LiveTopics]:
    """Run ``scenario`` publishing slices of 1 to 40 rows (at random), recorded in
    ``live.mcap``; and write its ``run.mcap``."""
    sim = Simulation(scenario)
    context = foxglove.Context()
    live = tmp_path / "live.mcap"
    writer = foxglove.open_mcap(str(live), context=context)
    empty = Trace(np.zeros((0, len(TRACE_COLUMNS))))
    geometry = record_from_run(RunResult(scenario, sim.world, empty, {}))
    topics = LiveTopics(context, geometry, tuple(MODE_CODES), scenario.sensors.lidar.enabled)
    topics.begin()
    cursor = TraceCursor()
    rng = random.Random(seed)
    due = [rng.randint(1, 40)]

    def on_tick(sim: Simulation) -> None:
        due[0] -= 1
        if due[0] <= 0 or sim.done:
            topics.publish(cursor.take(sim), last=sim.done)
            due[0] = rng.randint(1, 40)

    run_simulation(sim, on_tick=on_tick)
    record = record_from_run(RunResult(sim.scenario, sim.world, sim.trace,
                                       sim.summary().to_dict()))
    topics.finish(record)
    writer.close()
    whole = tmp_path / "run.mcap"
    write_mcap(whole, record)
    return live, whole, topics


@pytest.mark.parametrize("name, sets", [
    ("paper_b_env4", ["duration_s=3"]),
    ("paper_a_person", ["duration_s=3", "sensors.lidar.enabled=true"]),  # a walker, the lidar
])
def test_the_live_stream_has_the_files_messages(name, sets, tmp_path: Path) -> None:
    scenario = load_scenario(name, sets)
    live, whole, topics = _stream(scenario, tmp_path, seed=len(name))
    streamed, streamed_schemas = _messages(live)
    written, written_schemas = _messages(whole)
    assert set(streamed) == set(written)
    for topic in written:
        assert streamed_schemas[topic] == written_schemas[topic], topic
        expected, got = written[topic], streamed[topic]
        if topic == "/tf" and scenario.sensors.lidar.enabled:
            # the lidar's fixed frame: the file logs it at time 0 after the ticks, the stream
            # when the run begins
            assert got[0] == expected[-1] and got[0][0] == 0
            got, expected = got[1:], expected[:-1]
        if topic == "/events":  # the file interleaves them by time, the stream by slices
            got, expected = sorted(got), sorted(expected)
        assert got == expected, topic
    assert topics.counts["/tf"] == len(written["/tf"])
    assert len(written["/tf"]) > 100


def test_path_points_given_a_slice_at_a_time_are_those_given_all_at_once() -> None:
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(0, 0.004, 700))
    y = np.cumsum(rng.normal(0, 0.004, 700))
    x[[5, 300]] = np.nan
    publish = [0, 50, 100, 350, 699]
    for step_m in (0.01, 0.0):
        whole = path_points(x, y, publish, step_m)
        points = PathPoints(step_m)
        sliced: list[int] = []
        cuts = [0, 1, 2, 6, 7, 90, 301, 302, 500, 700]
        for a, b in zip(cuts, cuts[1:], strict=False):
            sliced += points.add(x[a:b], y[a:b], [r for r in publish if a <= r < b])
        assert sliced == whole
        assert len(whole) > len(publish)


def test_a_note_and_a_republished_scene(tmp_path: Path) -> None:
    scenario = load_scenario("paper_b_env4", ["duration_s=1"])
    sim = Simulation(scenario)
    context = foxglove.Context()
    path = tmp_path / "live.mcap"
    writer = foxglove.open_mcap(str(path), context=context)
    empty = Trace(np.zeros((0, len(TRACE_COLUMNS))))
    topics = LiveTopics(context, record_from_run(RunResult(scenario, sim.world, empty, {})),
                        tuple(MODE_CODES), lidar=False)
    topics.begin()
    topics.note("controller.k_att = 2", t_ns=5)
    topics.republish()
    writer.close()
    messages, _ = _messages(path)
    assert [t for t, _ in messages["/scene"]] == [0, 0]
    assert messages["/scene"][0][1] == messages["/scene"][1][1]
    from foxglove_schemas_protobuf.Log_pb2 import Log

    ((t, data),) = messages["/events"]
    log = Log.FromString(data)
    assert (t, log.message, log.level) == (5, "controller.k_att = 2", Log.INFO)
