"""One run of a sweep as a worker (a local process or a Ray actor) receives and executes it.

A worker keeps one :class:`~apf_mj.sim.scene.WorldCache` and runs its tasks one at a time with
:func:`apf_mj.experiments.runner.run_scenario`; each task gives one result dict. A run that raises
gives the exception's text and where it was raised; a worker that dies gives :func:`crash_row`.
"""

from __future__ import annotations

import os
import signal
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apf_mj.experiments.scenario import Scenario
from apf_mj.io import json_ready
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.watchdog import Heartbeat, hung_summary

__all__ = ["CRASH_ERROR", "Task", "crash_row", "error_text", "execute", "hung_row"]

#: Error text of a run whose worker process died.
CRASH_ERROR = "worker crashed"


@dataclass(frozen=True)
class Task:
    """One run as a worker receives it."""

    index: int
    scenario: Scenario
    fault: str | None = None
    """Test hook: ``"raise"`` makes the run raise, ``"crash"`` ends the worker process with
    ``os._exit``, ``"segfault"`` kills it with SIGSEGV."""


def error_text(exc: BaseException) -> str:
    """The traceback's last line and where the exception was raised."""
    text = traceback.format_exception_only(type(exc), exc)[-1].strip()
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        last = frames[-1]
        text += f" (at {Path(last.filename).name}:{last.lineno} in {last.name})"
    return text


def execute(task: Task, cache: WorldCache, worlds: set[int],
            heartbeat: Heartbeat | None = None) -> dict[str, Any]:
    """Run one task with the worker's cache; never raises (errors become the row's text).

    ``worlds`` holds the ids of the worlds this worker has used (its compilations);
    ``heartbeat`` is the shared memory the pool watches for a hung controller.
    """
    from apf_mj.experiments.runner import run_scenario

    start = time.perf_counter()
    summary: dict[str, Any] | None = None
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
        summary = json_ready(run_scenario(s, cache, heartbeat=heartbeat).summary)
    except Exception as exc:  # a failing run is a row, not the end of the sweep
        error = error_text(exc)
    return {
        "index": task.index,
        "summary": summary,
        "error": error,
        "wall_time_s": time.perf_counter() - start,
        "worker": {"pid": os.getpid(), "worlds_compiled": len(worlds)},
    }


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
