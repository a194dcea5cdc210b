"""apf-mj: a physics-based testbed in MuJoCo for potential-field navigation of wheeled robots.

``apf_mj.load_scenario`` and ``apf_mj.run_scenario``; ``apf_mj.Simulation``, stepped a tick at a
time (``apf_mj.run_simulation`` drives it with a controller); the controller interface
(``Controller``, ``Observation``, ``Command``, ``Task``) and ``apf_mj.register_controller``;
robots of one's own by file (a scenario's ``robot = "my_robot.xml"``) or ``apf_mj.register_robot``;
``apf_mj.sweep`` and ``apf_mj.experiments.benchmark.benchmark`` (over the worlds of
``apf_mj.generate_world``) are the entry points; see the README. Submodules are imported on
first use, so ``import apf_mj`` is cheap. A robot's wheel motor is an ``apf_mj.Motor``
(``docs/motors.md``); ``apf_mj.register_motor`` adds one's own."""

from __future__ import annotations

import importlib
import os
from typing import Any

from apf_mj._sources import prefer_sources

# Headless rendering through EGL unless the user chose otherwise; must precede MuJoCo's GL setup.
os.environ.setdefault("MUJOCO_GL", "egl")
# APF_MJ_INTERPRETED=1 runs the compiled modules' own .py files (apf_mj/_sources.py)
prefer_sources()

__version__ = "0.1.0"

__all__ = [
    "__version__", "load_scenario", "run_scenario", "run_scenarios", "sweep", "drive",
    "Observation", "Command", "Controller", "Task", "Pose", "Target", "MapObstacle", "Scan",
    "RobotInfo", "register_controller", "controller_kinds", "controller_spec", "register_robot",
    "robot_names", "RobotModel", "Scenario",
    "ScenarioError", "RunResult", "generate_world", "GeneratedWorld", "FAMILIES", "Simulation",
    "Step", "Summary", "run_simulation", "make_controller", "LoopConfig", "Monitor",
    "Motor", "register_motor", "motor_names", "StudioSession",
]

_LAZY = {
    "load_scenario": ("apf_mj.experiments.scenario", "load_scenario"),
    "Scenario": ("apf_mj.experiments.scenario", "Scenario"),
    "ScenarioError": ("apf_mj.errors", "ScenarioError"),
    "run_scenario": ("apf_mj.experiments.runner", "run_scenario"),
    "run_scenarios": ("apf_mj.experiments.runner", "run_scenarios"),
    "RunResult": ("apf_mj.experiments.runner", "RunResult"),
    "drive": ("apf_mj.tools.drive", "drive"),
    "Simulation": ("apf_mj.sim.simulation", "Simulation"),
    "StudioSession": ("apf_mj.studio.session", "StudioSession"),
    "Step": ("apf_mj.sim.simulation", "Step"),
    "Summary": ("apf_mj.sim.summary", "Summary"),
    "run_simulation": ("apf_mj.sim.driver", "run_simulation"),
    "LoopConfig": ("apf_mj.sim.config", "LoopConfig"),
    "Monitor": ("apf_mj.sim.monitors", "Monitor"),
    "make_controller": ("apf_mj.control.factory", "make_controller"),
    "register_controller": ("apf_mj.control.registry", "register_controller"),
    "controller_kinds": ("apf_mj.control.registry", "controller_kinds"),
    "controller_spec": ("apf_mj.control.registry", "controller_spec"),
    "register_robot": ("apf_mj.sim.robots", "register_robot"),
    "robot_names": ("apf_mj.sim.robots", "robot_names"),
    "RobotModel": ("apf_mj.sim.robots", "RobotModel"),
    "generate_world": ("apf_mj.experiments.worlds", "generate_world"),
    "GeneratedWorld": ("apf_mj.experiments.worlds", "GeneratedWorld"),
    "FAMILIES": ("apf_mj.experiments.worlds", "FAMILIES"),
    "Motor": ("apf_mj.sim.motors", "Motor"),
    "register_motor": ("apf_mj.sim.motors", "register_motor"),
    "motor_names": ("apf_mj.sim.motors", "motor_names"),
    **{name: ("apf_mj.control.interface", name) for name in (
        "Observation", "Command", "Controller", "Task", "Pose", "Target", "MapObstacle",
        "Scan", "RobotInfo")},
}


def __getattr__(name: str) -> Any:
    """A public name, imported on its first use and then kept as a plain attribute of the
    package (so ``apf_mj.Command(...)`` in a controller's step costs no import machinery)."""
    if name == "sweep":
        # the package itself: calling it runs apf_mj.experiments.sweep.sweep(...)
        value = importlib.import_module("apf_mj.experiments.sweep")
    elif name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
    else:
        raise AttributeError(f"module 'apf_mj' has no attribute {name!r}")
    globals()[name] = value
    return value
