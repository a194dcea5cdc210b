"""Running a scenario: world, controller, closed loop and the summary.json contract.

:func:`run_scenario` is the Python API behind ``apf-mj run``; :func:`run_command` is the command
itself (validation first, then the run, then the outputs, each written atomically).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from apf_mj.errors import UsageError
from apf_mj.experiments.scenario import Scenario, load_scenario
from apf_mj.experiments.scenario.plausibility import plausibility_warnings
from apf_mj.outputs.artefacts import ArtefactOptions
from apf_mj.sim.driver import run_simulation
from apf_mj.sim.robot import RobotHandles
from apf_mj.sim.scene import World, WorldCache
from apf_mj.sim.simulation import Simulation
from apf_mj.sim.start import check_start
from apf_mj.sim.trace import Trace

__all__ = ["RunResult", "run_scenarios", "check_warnings", "unit_warnings", "run_scenario",
           "verdict_line", "run_command"]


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


def check_warnings(warnings: list[str], strict: bool, warn: Callable[[str], None]) -> None:
    """Hand each warning to ``warn``; with ``strict`` the first becomes a :class:`UsageError`."""
    for line in warnings:
        warn(f"warning: {line}")
    if strict and warnings:
        more = f" (and {len(warnings) - 1} more)" if len(warnings) > 1 else ""
        raise UsageError(f"--strict: {warnings[0]}{more}")


def run_scenario(scenario: Scenario, cache: WorldCache | None = None,
                 controller: Any = None) -> RunResult:
    """Run ``scenario`` once and measure it against ground truth.

    ``controller`` (an object with ``step(obs)``, or a callable) replaces the scenario's
    ``controller.kind``; it is reset at the start of the run.
    """
    sim = run_simulation(Simulation(scenario, controller, cache))
    return RunResult(sim.scenario, sim.world, sim.trace, sim.summary().to_dict())


def run_scenarios(scenarios: list[Scenario], cache: WorldCache | None = None) -> list[RunResult]:
    """Run each scenario in turn with one world cache (sweeps run them in parallel)."""
    cache = cache if cache is not None else WorldCache()
    return [run_scenario(s, cache) for s in scenarios]


def verdict_line(result: RunResult) -> str:
    """The one-line verdict ``apf-mj run`` prints."""
    s = result.summary
    clear = s["min_clearance_m"]
    clear_text = "n/a" if clear is None else f"{clear:.3f} m"
    head = "PASS" if result.passed else "FAIL"
    why = "" if result.passed else f" ({s['failure']['code']}: {s['failure']['text']})"
    ttg = s["time_to_goal_s"]
    return (
        f"{head} {result.scenario.name} seed {result.scenario.seed}: goal error "
        f"{s['final_goal_error_m']:.3f} m (tol {result.scenario.goal.tolerance_m} m), "
        f"clearance {clear_text}, collisions {s['collisions']}, "
        f"time {'-' if ttg is None else f'{ttg:.1f} s'}, rtf {s['real_time_factor']:.0f}x{why}"
    )


def run_command(
    scenario_path: str,
    out: str,
    seed: int | None,
    overrides: list[str],
    artefacts: ArtefactOptions | None = None,
    progress=None,
    echo: Callable[[str], None] = lambda line: None,
    warn: Callable[[str], None] = lambda line: None,
    controller: str | None = None,
    strict: bool = False,
) -> int:
    """``apf-mj run``: validate, run, write ``summary.json``, ``model.xml`` and the requested
    artefacts (MCAP log, plots, video); returns the exit status. ``controller`` (a registered
    name or ``module:Class``) replaces the scenario's controller."""
    from apf_mj.io import prepare_output_dir, write_json_atomic, write_text_atomic
    from apf_mj.outputs.artefacts import check_artefacts, write_artefacts
    from apf_mj.outputs.record import record_from_run

    artefacts = artefacts if artefacts is not None else ArtefactOptions()

    sets = list(overrides)
    if seed is not None:
        sets.append(f"seed={seed}")
    if controller is None:
        scenario = load_scenario(scenario_path, sets)
    else:
        scenario = load_scenario(scenario_path, sets, controller=controller)
    for note in getattr(scenario, "notes", ()):
        warn(note)
    cache = WorldCache()
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    check_start(scenario, world)
    check_warnings(unit_warnings(scenario, world.handles), strict, warn)
    check_artefacts(world.model, artefacts)
    out_dir = prepare_output_dir(out)
    result = run_scenario(scenario, cache)
    write_text_atomic(out_dir / "model.xml", result.world.to_xml())
    write_json_atomic(out_dir / "summary.json", result.summary)
    echo(verdict_line(result))
    try:
        write_artefacts(out_dir, record_from_run(result), artefacts, progress)
    except KeyboardInterrupt:
        warn("interrupted while writing artefacts")
        return 130
    if (result.summary["failure"] or {}).get("code") == "interrupted":
        return 130
    return 0 if result.passed else 1


