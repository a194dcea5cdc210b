"""Running a scenario: world, controller, closed loop and the summary.json contract.

:func:`run_scenario` is the Python API behind ``apf-mj run`` (the command itself is
:func:`apf_mj.cli.run.run_command`).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.scenario.plausibility import plausibility_warnings
from apf_mj.io import json_ready
from apf_mj.sim.driver import run_simulation
from apf_mj.sim.robot import RobotHandles
from apf_mj.sim.scene import World, WorldCache
from apf_mj.sim.simulation import Simulation
from apf_mj.sim.trace import TRACE_COLUMNS, Trace
from apf_mj.sim.watchdog import Heartbeat, hung_summary

__all__ = ["RunResult", "run_into", "run_scenarios", "unit_warnings", "run_scenario",
           "run_watched"]

#: How often :func:`run_watched` looks at its worker, s.
_WATCH_S = 0.25


@dataclass
class RunResult:
    """Everything one scenario run produced; ``summary`` is ``summary.json``'s content
    (:meth:`apf_mj.sim.summary.Summary.to_dict`)."""

    scenario: Scenario
    world: World
    trace: Trace
    summary: dict
    complete: bool = True
    """False for a run whose worker was killed (:func:`run_watched`): no trace, no figures."""
    controller_traceback: str | None = None
    """The whole traceback of the controller's exception, when one ended the run."""

    @property
    def passed(self) -> bool:
        """Goal reached, no collision, no failure: exit status 0."""
        return bool(self.summary["passed"])


def unit_warnings(scenario: Scenario, handles: RobotHandles) -> list[str]:
    """Values of ``scenario`` that are valid but almost surely a unit mistake, for the robot of
    ``handles`` (:func:`apf_mj.experiments.scenario.plausibility.plausibility_warnings`)."""
    speed = handles.top_wheel_radps * handles.wheel_radius_m
    out = plausibility_warnings(scenario, speed, speed / handles.effective_half_track_m)
    if scenario.sensors.lidar.enabled:
        low = [i for i, o in enumerate(scenario.obstacles)
               if o.height_m <= handles.lidar_height_m]
        if low:
            out.append(f"{scenario.source}: obstacles[{low[0]}].height_m: "
                       f"{scenario.obstacles[low[0]].height_m:g} m is below the lidar "
                       f"({handles.lidar_height_m:.2f} m up), which cannot see it"
                       + (f" (nor {len(low) - 1} more obstacles)" if len(low) > 1 else ""))
    return out


def run_scenario(scenario: Scenario, cache: WorldCache | None = None,
                 controller: Any = None, heartbeat: Heartbeat | None = None,
                 monitors: Sequence[Any] = ()) -> RunResult:
    """Run ``scenario`` once and measure it against ground truth.

    ``controller`` (an object with ``step(obs)``, or a callable) replaces the scenario's
    ``controller.kind``; it is reset at the start of the run. ``heartbeat`` is the shared
    memory a parent process watches for a hung controller (:mod:`apf_mj.sim.watchdog`).
    ``monitors`` are stop rules of one's own (:class:`~apf_mj.sim.monitors.Monitor`).
    """
    sim = run_simulation(Simulation(scenario, controller, cache, monitors=monitors),
                         heartbeat=heartbeat)
    err = sim.controller_exception
    whole = None if err is None else "".join(traceback.format_exception(err))
    return RunResult(sim.scenario, sim.world, sim.trace, sim.summary().to_dict(),
                     controller_traceback=whole)


def _watched_main(conn: Any, scenario: Scenario, cache: WorldCache | None,
                  heartbeat: Heartbeat) -> None:
    """The forked worker of :func:`run_watched`: the run, then its trace and summary."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent passes Ctrl-C on as SIGTERM
    try:
        result = run_scenario(scenario, cache, heartbeat=heartbeat)
        conn.send((result.trace, result.summary, result.controller_traceback))
    except BaseException as err:  # noqa: BLE001 - whatever it is, the parent raises it
        try:
            conn.send(err)
        except Exception:  # an exception that does not pickle: its text
            conn.send(RuntimeError(f"{type(err).__name__}: {err}"))
    finally:
        conn.close()


def run_watched(scenario: Scenario, cache: WorldCache | None = None) -> RunResult:
    """:func:`run_scenario` in a forked worker process that this one watches: a controller that
    hangs in native code holding the GIL, where the run's own watchdog cannot stop it, has its
    worker killed once its heartbeat has been silent for ``sim.step_timeout_s`` plus
    :data:`~apf_mj.sim.watchdog.HARD_GRACE_S`, and the result is the failure
    ``controller_timeout`` with no trace (:func:`~apf_mj.sim.watchdog.hung_summary`). Ctrl-C
    or SIGTERM here is passed on to the worker, whose run ends as ``interrupted``. Where
    ``fork`` is not available this is :func:`run_scenario`."""
    if "fork" not in multiprocessing.get_all_start_methods():
        return run_scenario(scenario, cache)
    cache = cache if cache is not None else WorldCache()
    s = scenario
    world = cache.get(s.robot_model, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
    ctx = multiprocessing.get_context("fork")
    heartbeat = Heartbeat()
    mine, theirs = ctx.Pipe(duplex=False)
    worker = ctx.Process(target=_watched_main, args=(theirs, scenario, cache, heartbeat),
                         daemon=True, name="apf-mj-run")
    started = time.perf_counter()
    worker.start()
    theirs.close()
    passed_on = False
    try:
        while True:
            try:
                if mine.poll(_WATCH_S):
                    payload = mine.recv()
                    break
                if heartbeat.stalled_s() > 0:
                    worker.kill()
                    summary = json_ready(hung_summary(scenario, heartbeat.tick,
                                                      time.perf_counter() - started))
                    empty = Trace(np.zeros((0, len(TRACE_COLUMNS))))
                    return RunResult(scenario, world, empty, summary, complete=False)
                if not worker.is_alive() and not mine.poll():
                    raise RuntimeError(f"the run's worker process died (exit code "
                                       f"{worker.exitcode})")
            except KeyboardInterrupt:
                if not passed_on and worker.is_alive():
                    passed_on = True
                    os.kill(worker.pid, signal.SIGTERM)  # its run ends as interrupted
    finally:
        worker.join(timeout=5)
        if worker.is_alive():
            worker.kill()
            worker.join()
        mine.close()
    if isinstance(payload, BaseException):
        raise payload
    trace, summary, whole = payload
    return RunResult(scenario, world, trace, summary, controller_traceback=whole)


def run_into(out: str | os.PathLike[str], scenario: Scenario,
             cache: WorldCache | None = None, *, locked: bool = False, watched: bool = False
             ) -> tuple[Path, RunResult]:
    """Run ``scenario`` into the folder ``out``: the folder is checked (and made) and locked
    first (:func:`apf_mj.lock.output_lock`: a folder another command is writing raises
    :class:`~apf_mj.errors.FolderInUseError`), then the run writes ``summary.json`` and
    ``model.xml``, each atomically (:class:`~apf_mj.errors.OutputWriteError` if the system
    cannot). Returns the folder and the result. The artefacts are the caller's
    (:func:`apf_mj.outputs.artefacts.write_artefacts`): to keep the folder for them too, hold it
    with ``output_lock`` around both and pass ``locked=True`` (the folder is then neither checked
    nor locked again). ``watched``: the run is :func:`run_watched`'s.
    """
    from apf_mj.io import write_json_atomic, write_text_atomic
    from apf_mj.lock import output_lock

    with contextlib.nullcontext(Path(out)) if locked else output_lock(out) as out_dir:
        result = (run_watched if watched else run_scenario)(scenario, cache)
        write_json_atomic(out_dir / "summary.json", result.summary)  # first: the verdict
        write_text_atomic(out_dir / "model.xml", result.world.to_xml())
    return out_dir, result


def run_scenarios(scenarios: list[Scenario], cache: WorldCache | None = None) -> list[RunResult]:
    """Run each scenario in turn with one world cache (sweeps run them in parallel)."""
    cache = cache if cache is not None else WorldCache()
    return [run_scenario(s, cache) for s in scenarios]
