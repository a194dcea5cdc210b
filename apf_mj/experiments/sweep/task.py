"""One run of a sweep as a worker (a local process or a Ray actor) receives and executes it.

A worker keeps one :class:`~apf_mj.sim.scene.WorldCache` and runs its tasks one at a time with
:func:`apf_mj.experiments.runner.run_scenario`; each task gives one result dict. A run that raises
gives the exception's text and where it was raised; a worker that dies gives :func:`crash_row`.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apf_mj.experiments.scenario import Scenario
from apf_mj.io import json_ready
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.watchdog import Heartbeat, hung_summary

__all__ = ["CANCELLED_TEXT", "CRASH_ERROR", "CancelCell", "Task", "crash_row", "error_text",
           "execute", "hung_row"]

#: Error text of a run whose worker process died.
CRASH_ERROR = "worker crashed"

#: The failure text of a run ended because its batch was cancelled (:class:`CancelCell`).
CANCELLED_TEXT = "the run was cancelled (its batch was stopped)"


@dataclass(frozen=True)
class Task:
    """One run as a worker receives it."""

    index: int
    scenario: Scenario
    fault: str | None = None
    """Test hook: ``"raise"`` makes the run raise, ``"crash"`` ends the worker process with
    ``os._exit``, ``"segfault"`` kills it with SIGSEGV."""
    extract: Callable[[Any], dict[str, Any]] | None = None
    """Called in the worker with the run's :class:`~apf_mj.experiments.runner.RunResult`; what
    it returns is the row's ``extra`` (a picklable module-level function or a
    ``functools.partial`` of one: the studio's fan paths, a run's files written on request)."""
    serial: int = 0
    """The task's number in its pool (set by the pool), which :class:`CancelCell` names."""


class CancelCell:
    """Shared memory through which a pool ends a worker's run early: the pool writes the serial
    of the task to stop, the run's monitor (checked after every tick) sees it and ends the run
    as ``interrupted``. Made before the worker is forked."""

    def __init__(self) -> None:
        self._cell = multiprocessing.RawValue(ctypes.c_longlong, -1)

    def cancel(self, serial: int) -> None:
        """Stop the task ``serial`` if it is running (in the pool)."""
        self._cell.value = serial

    def monitor(self, serial: int) -> _Cancelled:
        """The stop rule of the task ``serial`` (in the worker)."""
        return _Cancelled(self._cell, serial)


class _Cancelled:
    """A :class:`~apf_mj.sim.monitors.Monitor` that ends the run once its task is cancelled."""

    def __init__(self, cell: Any, serial: int) -> None:
        self._cell = cell
        self._serial = serial

    def check(self, sim: Any) -> dict[str, str] | None:
        if self._cell.value == self._serial:
            return {"code": "interrupted", "text": CANCELLED_TEXT}
        return None


def error_text(exc: BaseException) -> str:
    """The traceback's last line and where the exception was raised."""
    text = traceback.format_exception_only(type(exc), exc)[-1].strip()
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        last = frames[-1]
        text += f" (at {Path(last.filename).name}:{last.lineno} in {last.name})"
    return text


def execute(task: Task, cache: WorldCache, worlds: set[int],
            heartbeat: Heartbeat | None = None, cancel: CancelCell | None = None
            ) -> dict[str, Any]:
    """Run one task with the worker's cache; never raises (errors become the row's text).

    ``worlds`` holds the ids of the worlds this worker has used (its compilations);
    ``heartbeat`` is the shared memory the pool watches for a hung controller; ``cancel``
    the one through which it stops the run early.
    """
    from apf_mj.experiments.runner import run_scenario

    start = time.perf_counter()
    summary: dict[str, Any] | None = None
    extra: dict[str, Any] | None = None
    error: str | None = None
    try:
        if task.fault == "crash":
            os._exit(70)
        if task.fault == "segfault":
            import faulthandler

            faulthandler.disable()  # no Python stack dump on stderr for this intended crash
            os.kill(os.getpid(), signal.SIGSEGV)
        if task.fault == "raise":
            raise RuntimeError("injected failure (test hook)")
        s = task.scenario
        world = cache.get(s.robot_model, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
        worlds.add(id(world))
        monitors = () if cancel is None else (cancel.monitor(task.serial),)
        result = run_scenario(s, cache, heartbeat=heartbeat, monitors=monitors)
        summary = json_ready(result.summary)
        stopped = (summary.get("failure") or {}).get("text") == CANCELLED_TEXT
        if task.extract is not None and not stopped:  # a stopped run's row is dropped
            extra = task.extract(result)
    except Exception as exc:  # a failing run is a row, not the end of the sweep
        error = error_text(exc)
    row = {
        "index": task.index,
        "summary": summary,
        "error": error,
        "wall_time_s": time.perf_counter() - start,
        "worker": {"pid": os.getpid(), "worlds_compiled": len(worlds)},
    }
    if extra is not None:
        row["extra"] = extra
    return row


def hung_row(task: Task, started: float, tick: int | None) -> dict[str, Any]:
    """The result of a task whose worker was killed because its controller hung where the
    watchdog could not stop it (``tick``: where the heartbeat stopped; None: not known)."""
    return {
        "index": task.index,
        "summary": json_ready(hung_summary(task.scenario, tick, time.perf_counter() - started)),
        "error": None,
        "wall_time_s": time.perf_counter() - started,
        "worker": None,
    }


def crash_row(task: Task, started: float, detail: str) -> dict[str, Any]:
    """The result of a task whose worker died while running it (``started``: perf_counter)."""
    return {
        "index": task.index,
        "summary": None,
        "error": f"{CRASH_ERROR} ({detail})",
        "wall_time_s": time.perf_counter() - started,
        "worker": None,
    }
