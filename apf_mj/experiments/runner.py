"""Running a scenario: world, controller, closed loop and the summary.json contract.

:func:`run_scenario` is the Python API behind ``apf-mj run`` (the command itself is
:func:`apf_mj.cli.run.run_command`).
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.scenario.plausibility import plausibility_warnings
from apf_mj.sim.driver import run_simulation
from apf_mj.sim.robot import RobotHandles
from apf_mj.sim.scene import World, WorldCache
from apf_mj.sim.simulation import Simulation
from apf_mj.sim.trace import Trace
from apf_mj.sim.watchdog import Heartbeat

__all__ = ["RunResult", "run_into", "run_scenarios", "unit_warnings", "run_scenario"]


@dataclass
class RunResult:
    """Everything one scenario run produced; ``summary`` is ``summary.json``'s content
    (:meth:`apf_mj.sim.summary.Summary.to_dict`)."""

    scenario: Scenario
    world: World
    trace: Trace
    summary: dict

    @property
    def passed(self) -> bool:
        """Goal reached, no collision, no failure: exit status 0."""
        return bool(self.summary["passed"])


def unit_warnings(scenario: Scenario, handles: RobotHandles) -> list[str]:
    """Values of ``scenario`` that are valid but almost surely a unit mistake, for the robot of
    ``handles`` (:func:`apf_mj.experiments.scenario.plausibility.plausibility_warnings`)."""
    speed = handles.top_wheel_radps * handles.wheel_radius_m
    out = plausibility_warnings(scenario, speed, speed / handles.half_track_m)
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
                 controller: Any = None, heartbeat: Heartbeat | None = None) -> RunResult:
    """Run ``scenario`` once and measure it against ground truth.

    ``controller`` (an object with ``step(obs)``, or a callable) replaces the scenario's
    ``controller.kind``; it is reset at the start of the run. ``heartbeat`` is the shared
    memory a parent process watches for a hung controller (:mod:`apf_mj.sim.watchdog`).
    """
    sim = run_simulation(Simulation(scenario, controller, cache), heartbeat=heartbeat)
    return RunResult(sim.scenario, sim.world, sim.trace, sim.summary().to_dict())


def run_into(out: str | os.PathLike[str], scenario: Scenario,
             cache: WorldCache | None = None, *, locked: bool = False
             ) -> tuple[Path, RunResult]:
    """Run ``scenario`` into the folder ``out``: the folder is checked (and made) and locked
    first (:func:`apf_mj.lock.output_lock`: a folder another command is writing raises
    :class:`~apf_mj.errors.FolderInUseError`), then the run writes ``summary.json`` and
    ``model.xml``, each atomically (:class:`~apf_mj.errors.OutputWriteError` if the system
    cannot). Returns the folder and the result. The artefacts are the caller's
    (:func:`apf_mj.outputs.artefacts.write_artefacts`): to keep the folder for them too, hold it
    with ``output_lock`` around both and pass ``locked=True`` (the folder is then neither checked
    nor locked again).
    """
    from apf_mj.io import write_json_atomic, write_text_atomic
    from apf_mj.lock import output_lock

    with contextlib.nullcontext(Path(out)) if locked else output_lock(out) as out_dir:
        result = run_scenario(scenario, cache)
        write_json_atomic(out_dir / "summary.json", result.summary)  # first: the verdict
        write_text_atomic(out_dir / "model.xml", result.world.to_xml())
    return out_dir, result


def run_scenarios(scenarios: list[Scenario], cache: WorldCache | None = None) -> list[RunResult]:
    """Run each scenario in turn with one world cache (sweeps run them in parallel)."""
    cache = cache if cache is not None else WorldCache()
    return [run_scenario(s, cache) for s in scenarios]
