# cython: annotation_typing=False
"""The driver of the closed loop: a controller steps a :class:`~apf_mj.sim.simulation.Simulation`.

:func:`run_simulation` is the loop every run goes through (``apf-mj run``, sweeps, benchmarks,
drive tests): ``command = controller.step(obs); obs = sim.step(command).observation`` until the run
is done. A controller that raises ends its run with ``controller_error`` (naming the file and
line); one that hangs or overruns the run's wall-clock budget with ``controller_timeout``
(:mod:`apf_mj.sim.watchdog`); Ctrl-C (or SIGTERM raised as KeyboardInterrupt) ends it as
``interrupted``. :func:`run_loop` is the same for a
compiled world and a :class:`~apf_mj.sim.config.LoopConfig`. Compiled by Cython where the
extension is built.
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cython

from apf_mj.sim.simulation import Simulation
from apf_mj.sim.trace import Trace
from apf_mj.sim.watchdog import ControllerTimeout, Heartbeat, Watchdog, wall_budget_s

__all__ = ["COMPILED", "LoopResult", "run_simulation", "run_loop"]

#: How many of a controller exception's last frames its failure keeps.
_FRAMES = 3

#: True where the closed loop runs compiled (the extension is built), False where interpreted.
COMPILED: bool = cython.compiled


@dataclass
class LoopResult:
    """The trace and the ground-truth measures of one run (see :func:`run_loop`)."""

    trace: Trace
    measures: dict


def _where(err: BaseException) -> tuple[str, str]:
    """Where ``err`` was raised (`` (at file.py:12 in step)``) and the last frames of its
    traceback, the driver's own left out."""
    frames = [f for f in traceback.extract_tb(err.__traceback__)
              if not f.filename.replace(os.sep, "/").endswith("apf_mj/sim/driver.py")]
    if not frames:
        return "", ""
    last = frames[-1]
    text = "".join(traceback.format_list(frames[-_FRAMES:]))
    return f" (at {os.path.basename(last.filename)}:{last.lineno} in {last.name})", text


def _raised(sim: Simulation, err: BaseException, during: str) -> None:
    where, frames = _where(err)
    sim.controller_failed(f"{during}raised {type(err).__name__}: {err}{where}",
                          traceback=frames)
    sim.controller_exception = err


def run_simulation(sim: Simulation, controller: Any = None,
                   on_tick: Callable[[Simulation], None] | None = None,
                   heartbeat: Heartbeat | None = None) -> Simulation:
    """Run ``sim`` from its start to its end with ``controller`` (default: ``sim.controller``),
    anything with ``step(obs) -> Command`` (and optionally ``reset(task)``) or a callable
    ``obs -> Command``. ``on_tick(sim)`` is called after every tick (the viewer's hook).

    A :class:`~apf_mj.sim.watchdog.Watchdog` holds the controller to the run's
    ``step_timeout_s`` and ``wall_timeout_s``; ``heartbeat`` is the shared memory a parent
    process watches (a sweep's pool)."""
    controller = sim.controller if controller is None else controller
    step = getattr(controller, "step", None)
    if step is None:
        if not callable(controller):
            raise TypeError(f"expected a controller with step(obs) or a callable, got "
                            f"{controller!r}")
        step = controller
    reset = getattr(controller, "reset", None)
    config = sim.config
    dog = Watchdog(config.step_timeout_s,
                   wall_budget_s(config.duration_s, config.wall_timeout_s), heartbeat,
                   config.wall_timeout_s is None)
    sim.controller_exception = None
    beat = heartbeat
    obs = sim.reset()
    dog.start()
    try:
        if reset is not None and not sim.done:
            dog.calls += 1
            dog.busy = True
            try:
                reset(sim.task)
            except Exception as err:
                _raised(sim, err, "reset(task) ")
            dog.busy = False
        while not sim.done:
            if dog.verdict is not None:
                sim.controller_failed(dog.verdict, code="controller_timeout")
                break
            dog.calls += 1
            dog.busy = True
            if beat is not None:
                beat.tick = sim.row
            try:
                command = step(obs)
            except Exception as err:
                dog.busy = False
                _raised(sim, err, "")
                break
            dog.busy = False
            obs = sim.step(command).observation
            if on_tick is not None:
                on_tick(sim)
        if dog.verdict is not None and not sim.done:
            sim.controller_failed(dog.verdict, code="controller_timeout")
    except ControllerTimeout:
        dog.busy = False
        sim.controller_failed(dog.verdict or "overran its limit", code="controller_timeout")
    except KeyboardInterrupt:
        dog.busy = False
        sim.interrupt()
    finally:
        dog.stop()
    return sim


def run_loop(world: Any, config: Any, controller: Any, data: Any = None,
             on_tick: Callable[[Simulation], None] | None = None) -> LoopResult:
    """One run of ``controller`` in ``world`` with the settings ``config``: its trace and its
    measures (:func:`~apf_mj.sim.metrics.run_measures`)."""
    sim = Simulation.from_world(world, config, controller, data)
    run_simulation(sim, controller, on_tick)
    return LoopResult(sim.trace, sim.measures)
