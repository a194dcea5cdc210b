# cython: annotation_typing=False
"""The driver of the closed loop: a controller steps a :class:`~apf_mj.sim.simulation.Simulation`.

:func:`run_simulation` is the loop every run goes through (``apf-mj run``, sweeps, benchmarks,
drive tests): ``command = controller.step(obs); obs = sim.step(command).observation`` until the run
is done. A controller that raises ends its run with ``controller_error``; Ctrl-C (or SIGTERM
raised as KeyboardInterrupt) ends it as ``interrupted``. :func:`run_loop` is the same for a
compiled world and a :class:`~apf_mj.sim.config.LoopConfig`. Compiled by Cython where the
extension is built.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cython

from apf_mj.sim.simulation import Simulation
from apf_mj.sim.trace import Trace

__all__ = ["COMPILED", "LoopResult", "run_simulation", "run_loop"]

#: True where the closed loop runs compiled (the extension is built), False where interpreted.
COMPILED: bool = cython.compiled


@dataclass
class LoopResult:
    """The trace and the ground-truth measures of one run (see :func:`run_loop`)."""

    trace: Trace
    measures: dict


def run_simulation(sim: Simulation, controller: Any = None,
                   on_tick: Callable[[Simulation], None] | None = None) -> Simulation:
    """Run ``sim`` from its start to its end with ``controller`` (default: ``sim.controller``),
    anything with ``step(obs) -> Command`` (and optionally ``reset(task)``) or a callable
    ``obs -> Command``. ``on_tick(sim)`` is called after every tick (the viewer's hook)."""
    controller = sim.controller if controller is None else controller
    step = getattr(controller, "step", None)
    if step is None:
        if not callable(controller):
            raise TypeError(f"expected a controller with step(obs) or a callable, got "
                            f"{controller!r}")
        step = controller
    reset = getattr(controller, "reset", None)
    obs = sim.reset()
    try:
        if reset is not None and not sim.done:
            try:
                reset(sim.task)
            except Exception as err:
                sim.controller_failed(f"reset(task) raised {type(err).__name__}: {err}")
        while not sim.done:
            try:
                command = step(obs)
            except Exception as err:
                sim.controller_failed(f"raised {type(err).__name__}: {err}")
                break
            obs = sim.step(command).observation
            if on_tick is not None:
                on_tick(sim)
    except KeyboardInterrupt:
        sim.interrupt()
    return sim


def run_loop(world: Any, config: Any, controller: Any, data: Any = None,
             on_tick: Callable[[Simulation], None] | None = None) -> LoopResult:
    """One run of ``controller`` in ``world`` with the settings ``config``: its trace and its
    measures (:func:`~apf_mj.sim.metrics.run_measures`)."""
    sim = Simulation.from_world(world, config, controller, data)
    run_simulation(sim, controller, on_tick)
    return LoopResult(sim.trace, sim.measures)
