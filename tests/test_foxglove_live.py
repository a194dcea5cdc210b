"""``apf-mj view --foxglove`` (``apf_mj.tools.foxglove_live``) through a WebSocket client of its
own (the ``websockets`` package, Foxglove's subprotocol): the advertised topics, ``/tf`` tick by
tick, the gains as parameters (a valid value steps the controller within one tick, a bad one is
refused and the old value stays), restarts as new sessions, a port in use, Ctrl-C."""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import pytest
import websockets
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Log_pb2 import Log

from apf_mj.cli import main
from apf_mj.errors import UsageError
from apf_mj.experiments.scenario import load_scenario
from apf_mj.tools.foxglove_live import FoxgloveLive

SUBPROTOCOL = "foxglove.sdk.v1"  # the sdk refuses a client without it (foxglove.websocket.v1)
NS = 1_000_000_000
ROOT = Path(__file__).resolve().parents[1]
TOPICS = {"/tf", "/scene", "/path/true", "/path/odometry", "/telemetry", "/events"}


class _Client:
    """A Foxglove WebSocket client: the JSON ops by name, the messages by topic."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.channels: dict[str, int] = {}
        self.ops: dict[str, list[dict]] = defaultdict(list)
        self.messages: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
        self.order: list[tuple[str, int]] = []  # (topic, log time) as received
        self._topic_of: dict[int, str] = {}
        self._next = 1

    async def read(self, timeout: float = 5.0) -> None:
        """One frame from the server."""
        frame = await asyncio.wait_for(self.ws.recv(), timeout)
        if isinstance(frame, str):
            op = json.loads(frame)
            self.ops[op["op"]].append(op)
            if op["op"] == "advertise":
                self.channels.update({c["topic"]: c["id"] for c in op["channels"]})
            elif op["op"] == "serverInfo":
                self.order.append(("serverInfo", 0))
        elif frame[0] == 1:  # message data: subscription id, log time, payload
            sub, t = struct.unpack_from("<IQ", frame, 1)
            topic = self._topic_of[sub]
            self.messages[topic].append((t, bytes(frame[13:])))
            self.order.append((topic, t))

    async def until(self, done: Any, timeout: float = 10.0) -> None:
        """Read until ``done()``."""
        end = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < end, "timed out"
            await self.read(max(0.01, end - time.monotonic()))

    async def subscribe(self, *topics: str) -> None:
        await self.until(lambda: all(t in self.channels for t in topics))
        subs = []
        for topic in topics:
            self._topic_of[self._next] = topic
            subs.append({"id": self._next, "channelId": self.channels[topic]})
            self._next += 1
        await self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    async def request(self, op: dict, reply: str) -> dict:
        """Send ``op`` with an id and read until the ``reply`` op with that id."""
        ident = f"r{self._next}"
        self._next += 1
        await self.ws.send(json.dumps({**op, "id": ident}))
        await self.until(lambda: any(o.get("id") == ident for o in self.ops[reply]))
        return next(o for o in self.ops[reply] if o.get("id") == ident)

    async def drain(self) -> None:
        """Read until the server closes the connection."""
        with contextlib.suppress(websockets.ConnectionClosed):
            while True:
                await self.read(10.0)


@contextlib.contextmanager
def _serving(scenario, **kwargs: Any):
    """A started :class:`FoxgloveLive` on a free port, its :meth:`run` on a thread; closed
    (and the thread joined) on the way out."""
    live = FoxgloveLive(scenario, port=0, **kwargs)
    live.start()
    outcome: list[str] = []
    thread = threading.Thread(target=lambda: outcome.append(live.run()), daemon=True)
    thread.start()
    try:
        yield live, thread, outcome
    finally:
        live.request_stop()
        thread.join(10)
        live.close()
    assert not thread.is_alive()


async def _connect(live: FoxgloveLive) -> Any:
    return await websockets.connect(live.url, subprotocols=[SUBPROTOCOL], max_size=None)


def _closes_when_done(live: FoxgloveLive, thread: threading.Thread) -> None:
    """Close the server (and so the client's connection) once ``run`` has returned."""
    def close() -> None:
        thread.join(20)
        live.close()
    threading.Thread(target=close, daemon=True).start()


def _free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def test_tf_comes_tick_by_tick_on_the_advertised_topics() -> None:
    scenario = load_scenario("paper_b_env4", ["duration_s=1.0"])
    dt_ns = round(scenario.sim.ctrl_dt_s * NS)

    async def client(live: FoxgloveLive, thread: threading.Thread) -> _Client:
        async with await _connect(live) as ws:
            assert ws.subprotocol == SUBPROTOCOL
            c = _Client(ws)
            await c.until(lambda: "advertise" in c.ops)
            assert set(c.channels) == TOPICS  # no lidar; /summary comes when the run ends
            await c.subscribe("/tf", "/events")  # the run starts with the first subscription
            _closes_when_done(live, thread)
            await c.drain()
            return c

    with _serving(scenario, speed=10.0, once=True) as (live, thread, outcome):
        c = asyncio.run(client(live, thread))
    assert outcome == ["passed"] or outcome == ["failed"]
    ticks = round(live.summaries[0]["sim_time_s"] / scenario.sim.ctrl_dt_s) + 1
    tf = c.messages["/tf"]
    assert len(tf) == ticks == live.topics.counts["/tf"] > 40  # one message a tick, all of them
    times = [t for t, _ in tf]
    assert times[0] == 0
    assert all(abs(b - a - dt_ns) <= 1 for a, b in zip(times, times[1:], strict=False))
    for t, data in tf[::10]:
        frames = FrameTransforms.FromString(data)
        stamp = frames.transforms[0].timestamp
        assert stamp.seconds * NS + stamp.nanos == t
        assert [f.child_frame_id for f in frames.transforms] == ["base_link", "base_link_odom"]
    verdict = Log.FromString(c.messages["/events"][-1][1])
    assert verdict.message.startswith(("reached", "failure"))
    assert "/summary" in c.channels  # advertised at the run's end
    assert _free(live.port) or live.server is None


def test_a_gain_set_from_the_client_steps_the_controller_within_one_tick() -> None:
    scenario = load_scenario("paper_b_env4", ["duration_s=6"])

    async def client(live: FoxgloveLive, thread: threading.Thread) -> _Client:
        async with await _connect(live) as ws:
            c = _Client(ws)
            await c.subscribe("/tf", "/events")
            await c.until(lambda: len(c.messages["/tf"]) >= 5)
            got = await c.request({"op": "getParameters", "parameterNames": []},
                                  "parameterValues")
            values = {p["name"]: p["value"] for p in got["parameters"]}
            assert values["controller.k_att"] == 1.0
            assert values["controller.safe_distance_m"] == pytest.approx(0.2)
            assert "controller.speed_gain_mps" in values  # unset: its value for the robot
            set_ = await c.request({"op": "setParameters", "parameters": [
                {"name": "controller.k_att", "value": 2.5}]}, "parameterValues")
            assert set_["parameters"] == [
                {"name": "controller.k_att", "type": "float64", "value": 2.5}]
            deadline = time.monotonic() + 2
            while not live.applied and time.monotonic() < deadline:
                await c.read(2)
            bad = await c.request({"op": "setParameters", "parameters": [
                {"name": "controller.k_att", "value": -1}]}, "parameterValues")
            assert bad["parameters"][0]["value"] == 2.5  # refused: the old value stays
            await c.until(lambda: "status" in c.ops)
            await c.until(lambda: any(b"refused" in d for _, d in c.messages["/events"]))
            _closes_when_done(live, thread)
            live.request_stop()
            await c.drain()
            return c

    with _serving(scenario, speed=4.0) as (live, thread, outcome):
        c = asyncio.run(client(live, thread))
        thread.join(10)
        assert outcome == ["interrupted"]
        assert live.summaries[0]["failure"]["code"] == "interrupted"
    ((change, row),) = live.applied
    assert (change.key, change.value) == ("controller.k_att", 2.5)
    assert 0 <= row - change.received_tick <= 1  # the next tick, or the one after
    assert live.controller.inner.params.k_att == 2.5  # the law that steps has it
    assert live.gains.scenario.controller.params.k_att == 2.5
    refused = live.gains.changes[-1]
    assert refused.refused == "controller.k_att: expected a finite number > 0, got -1"
    (status,) = c.ops["status"]
    assert status["level"] == 2 and "expected a finite number > 0" in status["message"]
    notes = [Log.FromString(d) for _, d in c.messages["/events"]]
    assert any(n.message.startswith("controller.k_att = 2.5 from the tick at") for n in notes)
    assert any(n.message.startswith("refused controller.k_att = -1") and n.level == Log.ERROR
               for n in notes)
    assert _free(live.port)  # stopped: the port is free


def _scene_again(c: _Client) -> bool:
    """Whether the second session's /scene has come (a loaded machine may take a while)."""
    try:
        new = c.order.index(("serverInfo", 0), 1)
    except ValueError:
        return False
    return any(topic == "/scene" for topic, _ in c.order[new:])


def test_a_run_restarts_as_a_new_session_with_the_lidar() -> None:
    scenario = load_scenario("paper_b_env4", ["duration_s=0.4", "sensors.lidar.enabled=true"])

    async def client(live: FoxgloveLive, thread: threading.Thread) -> _Client:
        async with await _connect(live) as ws:
            c = _Client(ws)
            await c.subscribe("/tf", "/scan", "/scene")
            await c.until(lambda: len(c.ops["serverInfo"]) >= 2 and
                          len(c.messages["/scan"]) >= 4 and _scene_again(c), timeout=30)
            _closes_when_done(live, thread)
            live.request_stop()
            await c.drain()
            return c

    with _serving(scenario, speed=5.0, restart_pause_s=0.05) as (live, thread, _):
        c = asyncio.run(client(live, thread))
    assert "/scan" in c.channels
    sessions = [o["sessionId"] for o in c.ops["serverInfo"]]
    assert len(set(sessions)) == len(sessions) >= 2  # each run a new session
    new = c.order.index(("serverInfo", 0), 1)
    first, second = c.order[:new], c.order[new:]
    assert max(t for topic, t in first if topic == "/tf") > 0.3 * NS
    assert [t for topic, t in second if topic == "/tf"][:1] == [0]  # time starts again
    assert any(topic == "/scene" for topic, _ in second)  # the scene again for the new run
    assert live.runs >= 2


def test_a_port_in_use_is_one_clear_error(capsys) -> None:
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        port = holder.getsockname()[1]
        live = FoxgloveLive(load_scenario("paper_b_env4"), port=port)
        with pytest.raises(UsageError, match=f"port: {port}: cannot serve on 127.0.0.1:{port}: "
                           "the port is in use") as err:
            live.start()
        assert err.value.param == "port"
        code = main(["view", "paper_b_env4", "--foxglove", "--port", str(port)])
    out, errors = capsys.readouterr()
    assert code == 2
    assert errors == (f"error: apf-mj view: --port {port}: cannot serve on 127.0.0.1:{port}: "
                      "the port is in use\n")
    assert out == ""
    assert main(["view", "paper_b_env4", "--foxglove", "--port", "70000"]) == 2
    assert "--port: expected a port number in [0, 65535], got '70000'" in capsys.readouterr().err


def test_ctrl_c_ends_the_command_with_130_and_frees_the_port() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "apf_mj.cli", "view", "paper_b_env4", "--foxglove", "--port", "0",
         "--host", "localhost"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env, cwd=ROOT)
    try:
        line = proc.stdout.readline()
        assert "Foxglove WebSocket" in line, line + proc.stderr.read()
        port = int(line.split("ws://localhost:", 1)[1].split(":")[0])

        async def subscribe() -> None:
            async with websockets.connect(f"ws://127.0.0.1:{port}",
                                          subprotocols=[SUBPROTOCOL]) as ws:
                c = _Client(ws)
                await c.subscribe("/tf")
                await c.until(lambda: len(c.messages["/tf"]) >= 3)
                proc.send_signal(signal.SIGINT)
                await c.drain()

        asyncio.run(subscribe())
        assert proc.wait(10) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "Traceback" not in proc.stderr.read()
    assert _free(port)
