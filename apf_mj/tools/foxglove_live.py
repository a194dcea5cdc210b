"""A run streamed live to the Foxglove app (``apf-mj view --foxglove``): :class:`FoxgloveLive`.

foxglove-sdk's WebSocket server (``foxglove.start_server``) serves the topics of ``run.mcap``,
built by the file's own code (:class:`~apf_mj.outputs.mcap_live.LiveTopics`), while a
:class:`~apf_mj.sim.simulation.Simulation` is stepped by the driver every run goes through
(:func:`~apf_mj.sim.driver.run_simulation`), paced to the wall clock times ``speed``. The rows
since the last publication are published after a tick (each row its own ``/tf`` and
``/telemetry`` message at its simulated time) whenever waiting for the next chance would hold
them back longer than :data:`PUBLISH_PERIOD_S`: every tick where ticks are that far apart in
wall time, a few ticks at once where they come faster (at 50 ticks a second, two at a time:
encoding a publication costs about 2 ms however few its rows). The server's time
(``Capability.Time``) is the simulated time.

The controller's numeric gains are Foxglove parameters named by their scenario key
(:class:`~apf_mj.tools.foxglove_params.LiveGains`): a value set from the Parameters panel is
validated as ``--set`` is; refused, it stays as it was and the client is told (a status message
and a line in ``/events``); accepted, the law is rebuilt with it and swapped in between two
ticks, so the next tick steps with it (at the latest the one after, when the value comes while a
tick is being stepped); the run goes on (:class:`~apf_mj.tools.live_loop.SwitchableController`:
the new law is reset to the run's task, so a law's memory starts afresh) and ``/events`` says
so. The run's ``summary`` keeps the scenario it started with; the next run starts with the
gains as they are.

The first run starts when the first client subscribes (so that it sees the run from its start);
when a run ends its verdict and ``/summary`` are published and, unless ``once``, a new run
starts after ``restart_pause_s``, as a new session (``clear_session``: the clients drop the old
run's messages). A stop (:meth:`FoxgloveLive.request_stop`, or SIGINT / SIGTERM through
:func:`~apf_mj.tools.viewer_shutdown.signals_as_stop`) ends the run between ticks as
``interrupted``; :meth:`FoxgloveLive.close` stops the server and frees its port.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from typing import Any

import foxglove
import numpy as np
from foxglove import Parameter, ParameterType
from foxglove.websocket import Capability, ChannelView, Client, ServerListener

from apf_mj.errors import UsageError
from apf_mj.experiments.runner import RunResult
from apf_mj.experiments.scenario import Scenario
from apf_mj.outputs.mcap_live import LiveTopics, TraceCursor
from apf_mj.outputs.record import RunRecord, record_from_run
from apf_mj.sim.driver import run_simulation
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.simulation import Simulation, robot_info
from apf_mj.sim.trace import MODE_CODES, TRACE_COLUMNS, Trace
from apf_mj.sim.watchdog import wall_budget_s
from apf_mj.tools.foxglove_params import GainChange, LiveGains
from apf_mj.tools.live_loop import Pacer, SwitchableController
from apf_mj.tools.viewer_shutdown import StopRequest

__all__ = ["DEFAULT_PORT", "LOOPBACK_HOSTS", "PUBLISH_PERIOD_S", "FoxgloveLive"]

#: The port ``apf-mj view --foxglove`` serves on unless told otherwise (the studio's is 8765).
DEFAULT_PORT = 8766
#: The hosts that serve this machine only; any other exposes the server (a warning).
LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})
#: Longest wall time a row waits to be published, s (about the Foxglove panels' refresh).
PUBLISH_PERIOD_S = 1.0 / 30.0
#: Longest sleep between two looks at a stop request or a client's request, s.
_POLL_S = 0.05
#: The id of the status message about the parameters.
_STATUS_ID = "apf_mj.parameters"


class _Listener(ServerListener):
    """The server's callbacks (on its own thread): subscriptions and parameters."""

    def __init__(self, live: FoxgloveLive) -> None:
        self.live = live

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        self.live._subscribed(channel.topic)

    def on_get_parameters(self, client: Client, param_names: list[str],
                          request_id: str | None = None) -> list[Parameter]:
        return [_parameter(k, v) for k, v in self.live.gains.values(param_names)]

    def on_set_parameters(self, client: Client, parameters: list[Parameter],
                          request_id: str | None = None) -> list[Parameter]:
        return [self.live._set(p.name, p.get_value()) for p in parameters]


def _parameter(key: str, value: float | int | None) -> Parameter:
    if isinstance(value, float):
        return Parameter(key, value=value, type=ParameterType.Float64)
    return Parameter(key, value=value)


class FoxgloveLive:
    """Runs of ``scenario`` (its world compiled already is ``world``, or through ``cache``)
    streamed live to Foxglove clients (see the module).

    :meth:`start` binds the server on ``host``:``port`` (0: any free port, :attr:`port` says
    which) and raises :class:`~apf_mj.errors.UsageError` where it cannot (a port in use);
    :meth:`run` serves runs until a stop or, with ``once``, the end of the first run; then
    :meth:`close`. ``wait_for_client``: the first run starts only once a client subscribes.
    ``clock`` and ``sleep`` are injectable for tests.
    """

    def __init__(self, scenario: Scenario, *, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 speed: float = 1.0, once: bool = False, restart_pause_s: float = 3.0,
                 wait_for_client: bool = True, cache: WorldCache | None = None,
                 world: Any = None, stop: StopRequest | None = None,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.host = host
        self.port = int(port)
        self.once = once
        self.restart_pause_s = float(restart_pause_s)
        self.wait_for_client = wait_for_client
        self.stop = StopRequest() if stop is None else stop
        self.cache = WorldCache() if cache is None else cache
        self.world = world if world is not None else self.cache.get(
            scenario.robot_model, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
            scenario.goal.tolerance_m)
        self.gains = LiveGains(scenario, robot_info(self.world))
        self._pacer = Pacer(speed, clock, sleep)
        self._clock = clock
        self._sleep = sleep
        self.server: Any = None
        self.context = foxglove.Context()
        self.topics: LiveTopics | None = None
        self.controller: SwitchableController | None = None
        """The controller the current run steps (its ``inner`` the law with the gains)."""
        self.runs = 0
        self.tick = 0
        """The next tick of the current run to be stepped."""
        self.applied: list[tuple[GainChange, int]] = []
        """Each accepted change and the tick from which the controller steps with it."""
        self.summaries: list[dict] = []
        """The summary of each finished run, in order."""
        self._client = threading.Event()
        self._republish = threading.Event()
        self._notes: queue.SimpleQueue[tuple[str, str | None]] = queue.SimpleQueue()
        self._server_lock = threading.Lock()  # one call into the server at a time
        self._version = 0
        self._seen_changes = 0
        self._cursor = TraceCursor()  # the rows of the current run not yet published
        self._pending_since: float | None = None  # when the oldest of them was made

    # --- the server -------------------------------------------------------------------------

    @property
    def url(self) -> str:
        """Where a client connects: ``ws://host:port``."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    def start(self) -> None:
        """Bind the server and make the topics; a port in use or a host that cannot be bound
        is a :class:`~apf_mj.errors.UsageError` naming it."""
        scenario = self.gains.scenario
        try:
            self.server = foxglove.start_server(
                name=f"apf-mj: {scenario.name}", host=self.host, port=self.port,
                capabilities=[Capability.Parameters, Capability.Time],
                server_listener=_Listener(self), context=self.context)
        except RuntimeError as err:
            text = str(err).split("FoxgloveError: ", 1)[-1]
            if "in use" in text.lower():
                raise UsageError.about("port", "cannot serve on {where}: the port is in use",
                                       value=self.port, where=f"{self.host}:{self.port}"
                                       ) from None
            raise UsageError.about("host", "cannot serve on {where}: {why}", value=self.host,
                                   where=f"{self.host}:{self.port}", why=text) from None
        self.port = int(self.server.port)
        self.topics = LiveTopics(self.context, self._geometry(scenario), tuple(MODE_CODES),
                                 scenario.sensors.lidar.enabled)

    def close(self) -> None:
        """Stop the server (its port is free on return); idempotent, from any thread."""
        with self._server_lock:
            server, self.server = self.server, None
            if server is not None:
                server.stop()

    def _call(self, name: str, *args: Any) -> None:
        """The server's method ``name`` (nothing once it is closed)."""
        with self._server_lock:
            if self.server is not None:
                getattr(self.server, name)(*args)

    def request_stop(self) -> None:
        """End the run between two ticks (``interrupted``) and :meth:`run` with it."""
        self.stop()

    # --- the runs ---------------------------------------------------------------------------

    def run(self) -> str:
        """Serve runs until a stop (``"interrupted"``) or, with ``once``, the end of the first
        (``"passed"`` or ``"failed"``, its summary's verdict)."""
        if self.server is None:
            self.start()
        if self.wait_for_client and not self._idle(until=self._client.is_set):
            return "interrupted"
        while True:
            summary = self._run_once()
            if self.stop.requested:
                return "interrupted"
            if self.once:
                return "passed" if summary.get("passed") else "failed"
            deadline = self._clock() + self.restart_pause_s
            if not self._idle(until=lambda end=deadline: self._clock() >= end):
                return "interrupted"
            self._call("clear_session")

    def _run_once(self) -> dict:
        """One run, from its start to its end; its summary."""
        topics = self.topics
        assert topics is not None, "start() first"
        self._version, scenario, _ = self.gains.current()  # with the changes so far
        sim = Simulation(self._paced(scenario), cache=self.cache)
        self.controller = SwitchableController(sim.controller)
        self.runs += 1
        self.tick = 0
        topics.begin(self._geometry(scenario))
        self._applied(self._version, 0, 0.0)  # those set between runs: from this one's start
        self._notes_out()
        self._cursor = TraceCursor()
        self._pending_since = None
        self._pacer.start()
        run_simulation(sim, self.controller, on_tick=self._on_tick)
        topics.publish(self._cursor.take(sim), last=True)
        summary = sim.summary().to_dict()
        topics.finish(record_from_run(RunResult(sim.scenario, sim.world, sim.trace, summary)))
        self._call("broadcast_time", topics.last_ns)
        self.summaries.append(summary)
        return summary

    def _on_tick(self, sim: Simulation) -> None:
        """After each tick: publish what is due, keep to the wall clock, and swap in a new law
        last, so that the next tick steps with it."""
        topics = self.topics
        assert topics is not None
        self.tick = sim.row
        self._notes_out()
        if not sim.done:
            now = self._clock()
            if self._pending_since is None:
                self._pending_since = now  # the oldest row not published was made now
            # publish now unless the next chance, after this tick's wait, is soon enough
            wait_s = max(0.0, self._pacer.ahead_s(sim.t_s))
            if now + wait_s - self._pending_since >= PUBLISH_PERIOD_S:
                self._publish(sim)
            while not self._pacer.wait(sim.t_s, _POLL_S):
                if self.stop.requested:
                    break
                self._notes_out()
        if self.stop.requested:
            raise KeyboardInterrupt  # the driver ends the run as interrupted
        self._swap(sim)

    def _publish(self, sim: Simulation) -> None:
        topics = self.topics
        assert topics is not None
        if self._republish.is_set():
            self._republish.clear()
            topics.republish()
        if topics.publish(self._cursor.take(sim)):
            self._call("broadcast_time", topics.last_ns)
        self._pending_since = None

    def _swap(self, sim: Simulation) -> None:
        """The law rebuilt with the gains a client set, from the next tick on (a change that
        comes after the last tick is the next run's)."""
        version, scenario, built = self.gains.current()
        if version == self._version or self.controller is None or sim.done:
            return
        self._version = version
        try:
            self.controller.swap(built)
        except Exception as err:  # the new law's reset(task): its run's fault
            sim.controller_failed(f"reset(task) raised {type(err).__name__}: {err}")
            return
        self._applied(version, sim.row, sim.t_s)
        topics = self.topics
        assert topics is not None
        topics.republish(scene=self._geometry(scenario))  # the influence circles may change

    def _applied(self, version: int, row: int, t_s: float) -> None:
        """Note the changes up to ``version`` not noted yet: the controller steps with them
        from ``row`` (at ``t_s``)."""
        changes = self.gains.changes
        topics = self.topics
        assert topics is not None
        while self._seen_changes < len(changes) and changes[self._seen_changes].version <= version:
            change = changes[self._seen_changes]
            self._seen_changes += 1
            if change.refused is None:
                self.applied.append((change, row))
                topics.note(f"{change.key} = {change.value!r} from the tick at {t_s:.2f} s "
                            f"(was {change.old!r})")

    def _idle(self, until: Callable[[], bool]) -> bool:
        """Wait, publishing notes, until ``until()``; False on a stop."""
        while not until():
            if self.stop.requested:
                return False
            self._notes_out()
            if self._republish.is_set() and self.topics is not None:
                self._republish.clear()
                self.topics.republish()
            self._sleep(_POLL_S)
        return not self.stop.requested

    def _notes_out(self) -> None:
        """What the server's thread left: a refusal for ``/events`` and the clients' status
        line (None: the status line cleared)."""
        while True:
            try:
                level, text = self._notes.get_nowait()
            except queue.Empty:
                return
            if text is None:
                self._call("remove_status", [_STATUS_ID])
                continue
            if self.topics is not None:
                self.topics.note(text, level)
            self._call("publish_status", text, foxglove.StatusLevel.Error, _STATUS_ID)

    # --- the server's thread ----------------------------------------------------------------

    def _subscribed(self, topic: str) -> None:
        self._client.set()
        if topic in ("/scene", "/tf"):
            self._republish.set()

    def _set(self, key: str, value: Any) -> Parameter:
        """A value a client set: validated, and the parameter as it now is."""
        change = self.gains.set(key, value, self.tick)
        if change.refused is not None:
            text = f"refused {key} = {value!r}: {change.refused}; it stays {change.old!r}"
            self._notes.put(("error", text))  # told by the loop's thread, the server's user
        else:
            self._notes.put(("info", None))
        values = dict(self.gains.values([key]))
        return _parameter(key, values.get(key, change.old))

    # --- helpers ----------------------------------------------------------------------------

    def _geometry(self, scenario: Scenario) -> RunRecord:
        """The record a run's scene is drawn from (no trace yet)."""
        empty = Trace(np.zeros((0, len(TRACE_COLUMNS))))
        return record_from_run(RunResult(scenario, self.world, empty, {}))

    def _paced(self, scenario: Scenario) -> Scenario:
        """``scenario`` with a wall-clock budget that the pacing cannot exceed: below real
        time, the default budget (:func:`~apf_mj.sim.watchdog.wall_budget_s`) stretched by
        1 / speed where the scenario leaves ``sim.wall_timeout_s`` unset."""
        speed = self._pacer.speed
        if speed >= 1 or scenario.sim.wall_timeout_s is not None:
            return scenario
        budget = wall_budget_s(scenario.duration_s, None) / speed
        return scenario.replace([f"sim.wall_timeout_s={budget!r}"])
