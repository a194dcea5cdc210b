"""The local backend: forked worker processes, each fed one run at a time over a pipe.

One run in flight per worker, so a crash is attributed to exactly the run that caused it, and
the overhead per run is one round trip (well under 1 % of a run). A worker that dies (``os._exit``,
a segfault) gives a crash row for its run and a fresh worker takes its place; so does one whose
run's heartbeat (:class:`~apf_mj.sim.watchdog.Heartbeat`) stops for longer than the run's
``sim.step_timeout_s`` plus :data:`~apf_mj.sim.watchdog.HARD_GRACE_S` (a controller hung in
native code), whose row is the failure ``controller_timeout``. Each worker keeps
one :class:`~apf_mj.sim.scene.WorldCache`.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import multiprocessing.connection
import os
import signal
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from apf_mj.experiments.sweep.task import CancelCell, Task, crash_row, execute, hung_row
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.watchdog import Heartbeat

__all__ = ["LocalPool"]

#: How often an idle local worker checks that the sweep's process is still there, s.
_PARENT_CHECK_S = 1.0

#: How often the pool looks at its busy workers' heartbeats, s.
_HEARTBEAT_CHECK_S = 0.5

#: How often a pool with a stop rule asks it, s.
_STOP_CHECK_S = 0.02


def _worker_main(conn: multiprocessing.connection.Connection, heartbeat: Heartbeat,
                 cancel: CancelCell) -> None:
    """A local worker: one WorldCache, tasks in and rows out over ``conn`` until ``None``;
    its runs' watchdog beats in ``heartbeat``, and ``cancel`` stops a run early."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = os.getppid()
    cache = WorldCache()
    worlds: set[int] = set()
    while True:
        try:
            # a forked sibling may hold a copy of the parent's end of the pipe, so EOF alone
            # does not tell that the parent is gone: look at the parent process too
            if not conn.poll(_PARENT_CHECK_S):
                if os.getppid() != parent:
                    return
                continue
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        conn.send(execute(task, cache, worlds, heartbeat, cancel))


def _worker_context(method: str | None) -> multiprocessing.context.BaseContext:
    """The multiprocessing context local workers start from.

    Default ``fork`` (where the platform has it): a worker starts in milliseconds with this
    module already imported, and a script or notebook calling
    :func:`apf_mj.experiments.sweep.sweep` needs no
    ``if __name__ == "__main__"`` guard. ``forkserver`` starts as fast once its server has
    imported the project (about 0.7 s, once per process) but re-imports the caller's main
    module, as ``spawn`` does (about a second per worker); both are accepted for measurements.
    A worker touches nothing of the parent but the scenario it is sent, so threads the parent
    runs (tqdm, Ray's client) do not matter to it.
    """
    if method is None:
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload(["apf_mj.experiments.sweep", "apf_mj.experiments.runner"])
    return ctx


@dataclass
class _Lane:
    """One worker process, its end of the pipe and the task it runs (None: idle)."""

    process: multiprocessing.process.BaseProcess
    conn: multiprocessing.connection.Connection
    heartbeat: Heartbeat
    cancel: CancelCell
    task: Task | None = None
    started: float = 0.0
    dropping: bool = False
    """The task in flight was stopped: its row is read and dropped."""


class LocalPool:
    """Worker processes, one run in flight each, replaced when one dies.

    By default the workers live for one :meth:`run`. With ``keep=True`` they stay (with their
    world caches) from one :meth:`run` to the next until :meth:`close` (the studio's pool: a
    batch of runs after every change, with no start-up or compilation for each); such a pool
    is a context manager.
    """

    def __init__(self, workers: int, start_method: str | None = None, keep: bool = False
                 ) -> None:
        self.workers = workers
        self.keep = keep
        self._ctx = _worker_context(start_method)
        self._lanes: list[_Lane] = []
        self._serial = 0
        self._closed = False

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Start the workers now (a kept pool; else they start with the first run)."""
        while len(self._lanes) < self.workers:
            self._lanes.append(self._spawn())

    def close(self) -> None:
        """End the kept workers; a kept pool closed runs nothing more."""
        if self.keep:
            self._closed = True
        lanes, self._lanes = self._lanes, []
        for lane in lanes:
            if not lane.conn.closed:
                self._close(lane, kill=lane.task is not None)

    def _spawn(self) -> _Lane:
        parent, child = self._ctx.Pipe(duplex=True)
        heartbeat = Heartbeat()
        cancel = CancelCell()
        process = self._ctx.Process(
            target=_worker_main, args=(child, heartbeat, cancel), daemon=True,
            name="apf-mj-sweep-worker"
        )
        process.start()
        child.close()
        return _Lane(process, parent, heartbeat, cancel)

    @staticmethod
    def _close(lane: _Lane, kill: bool = False) -> None:
        if kill and lane.process.is_alive():
            lane.process.kill()
        else:
            try:
                lane.conn.send(None)
            except (OSError, ValueError):
                pass
        lane.process.join(timeout=5)
        if lane.process.is_alive():
            lane.process.kill()
            lane.process.join()
        lane.conn.close()

    def run(
        self, tasks: Iterable[Task], on_row: Callable[[dict[str, Any]], None],
        stop: Callable[[], bool] | None = None, drain: bool = False,
    ) -> bool:
        """Run ``tasks``, calling ``on_row`` with each finished row in completion order.

        ``stop()``, asked about 50 times a second while runs are in flight, ends the batch
        early: no further task starts and this returns False (True: every task ran). The runs
        in flight end at their next tick and their rows are dropped, or with ``drain`` they
        finish and their rows are handed over (a sweep keeps every run it began).
        """
        if self._closed:
            raise RuntimeError("the pool is closed")
        pending = deque(tasks)
        if self.keep:
            self.start()
            lanes = self._lanes
        else:
            lanes = [self._spawn() for _ in range(min(self.workers, len(pending)))]
        wait_s = _HEARTBEAT_CHECK_S if stop is None else _STOP_CHECK_S
        stopped = False
        try:
            for lane in lanes:
                self._assign(lane, pending)
            while any(lane.task is not None for lane in lanes):
                if not stopped and stop is not None and stop():
                    stopped = True
                    pending.clear()
                    for lane in lanes:
                        if lane.task is not None and not drain:
                            lane.dropping = True
                            lane.cancel.cancel(lane.task.serial)
                busy = [lane for lane in lanes if lane.task is not None]
                waitables: list[Any] = [lane.conn for lane in busy]
                waitables += [lane.process.sentinel for lane in busy]
                ready = multiprocessing.connection.wait(waitables, wait_s)
                for i, lane in enumerate(lanes):
                    if lane.task is None:
                        continue
                    if lane.conn in ready or lane.process.sentinel in ready:
                        row = self._collect(lane)
                        if row is None:  # the worker died with this task
                            lane.process.join(timeout=5)
                            code = lane.process.exitcode
                            row = crash_row(lane.task, lane.started, f"exit code {code}")
                    elif lane.heartbeat.stalled_s() > 0:  # hung where its watchdog cannot act
                        row = hung_row(lane.task, lane.started, lane.heartbeat.tick)
                    else:
                        continue
                    dropped, lane.dropping = lane.dropping, False
                    if row["worker"] is None:  # the worker is dead or hung: a fresh one
                        lane.task = None
                        self._close(lane, kill=True)
                        if not dropped:
                            on_row(row)
                        if (not pending and not self.keep) or self._closed:
                            continue
                        lane = lanes[i] = self._spawn()
                    else:
                        lane.task = None
                        if not dropped:
                            on_row(row)
                    self._assign(lane, pending)
        finally:
            if not self.keep:
                for lane in lanes:
                    if not lane.conn.closed:
                        self._close(lane, kill=lane.task is not None)
            else:  # a run left by an exception (Ctrl-C): its worker goes, a fresh one later
                for k, lane in enumerate(lanes):
                    if lane.task is not None and not lane.conn.closed:
                        self._close(lane, kill=True)
                        if not self._closed:
                            lanes[k] = self._spawn()
        return not stopped

    @staticmethod
    def _collect(lane: _Lane) -> dict[str, Any] | None:
        """The row a ready lane sent, or None if its worker died before sending it."""
        try:
            if lane.conn.poll() or lane.process.is_alive():
                return lane.conn.recv()
        except (EOFError, OSError):
            pass
        return None

    def _assign(self, lane: _Lane, pending: deque[Task]) -> None:
        if pending and lane.task is None:
            self._serial += 1
            task = dataclasses.replace(pending.popleft(), serial=self._serial)
            lane.task = task
            lane.started = time.perf_counter()
            try:
                lane.conn.send(task)
            except OSError:
                pass  # the worker is already gone: its sentinel reports the task as crashed
