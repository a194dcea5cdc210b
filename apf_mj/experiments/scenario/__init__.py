"""Scenario files: the TOML schema of a run, its validation with one-line messages
(:class:`ScenarioError`) and dotted ``--set`` overrides. The keys and rules are in
``docs/scenario-keys.md``.

Modules: :mod:`.schema` (the tables as frozen dataclasses), :mod:`.spec` (keys and their words),
:mod:`.parse` (values and tables), :mod:`.controller` (``[controller]`` and the registry),
:mod:`.checks` (cross-field checks), :mod:`.geometry` and :mod:`.shapes` (the obstacles'
shapes: their keys, outlines and parsing), :mod:`.overrides`, :mod:`.dump`
(:meth:`Scenario.to_dict`), :mod:`.document` (:class:`Scenario`, the root table, and its
validation as a whole), :mod:`.load` (the entry points) and :mod:`.describe`.
"""

from __future__ import annotations

from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario.describe import describe_keys
from apf_mj.experiments.scenario.document import Scenario
from apf_mj.experiments.scenario.load import load_scenario, parse_scenario, scenario_from_dict
from apf_mj.experiments.scenario.schema import (
    HEADING_SOURCES,
    MAX_PHYSICS_STEPS,
    ControllerConfig,
    Expect,
    Floor,
    Goal,
    LidarConfig,
    Obstacle,
    Pose2,
    SensorConfig,
    SimConfig,
    Waypoint,
)

__all__ = [
    "MAX_PHYSICS_STEPS", "HEADING_SOURCES", "ControllerConfig", "Expect", "Floor", "Goal",
    "LidarConfig", "Obstacle", "Pose2", "Scenario", "ScenarioError", "SensorConfig", "SimConfig",
    "Waypoint", "describe_keys", "load_scenario", "parse_scenario", "scenario_from_dict"
]
