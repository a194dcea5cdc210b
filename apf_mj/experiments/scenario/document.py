"""The scenario as a whole: :class:`Scenario` (the root table), its validation from a
TOML-shaped dict (:func:`build_scenario`) and its validated copies (:meth:`Scenario.replace`).

The sub-tables are in :mod:`.schema`; reading files is :mod:`.load`.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from apf_mj.control.keys import SPEC_METADATA, KeySpec
from apf_mj.control.keys import key as _key
from apf_mj.control.registry import controller_kinds, is_import_path
from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario.checks import check_obstacles, check_rates, check_sensors
from apf_mj.experiments.scenario.controller import check_kind_sensors, parse_controller
from apf_mj.experiments.scenario.dump import dump_table
from apf_mj.experiments.scenario.geometry import OBSTACLE_SHAPES
from apf_mj.experiments.scenario.limits import MAX_NAME_CHARS, LimitError, check_nesting
from apf_mj.experiments.scenario.overrides import Applied, apply_override, attribute, override_value
from apf_mj.experiments.scenario.parse import parse_table
from apf_mj.experiments.scenario.robot import check_robot, check_robot_lidar
from apf_mj.experiments.scenario.schema import (
    MAX_OBSTACLES,
    MAX_WAYPOINTS,
    SEED_MAX,
    ControllerConfig,
    Expect,
    Floor,
    Goal,
    Obstacle,
    Pose2,
    SensorConfig,
    SimConfig,
    Waypoint,
)
from apf_mj.experiments.scenario.shapes import common_keys, parse_obstacle
from apf_mj.experiments.scenario.spec import NOT_A_KEY, got
from apf_mj.sim.names import ROBOT_NAMES
from apf_mj.sim.robots import RobotModel, resolve_robot

__all__ = ["Scenario", "build_scenario", "replace_scenario"]

_REQUIRED: Any = dataclasses.MISSING


@dataclass(frozen=True)
class Scenario:
    """One validated scenario. Build it with :func:`load_scenario` or :func:`parse_scenario`.

    ``source`` (where it came from), ``notes`` and ``allow_import`` are not TOML keys and do
    not take part in ``==``.
    """

    name: str = _key(_REQUIRED, "Name of the scenario, used in reports.", nonempty=True,
                     max_chars=MAX_NAME_CHARS)
    robot: str = _key(_REQUIRED, "The robot: a built-in ("
                      + ", ".join(repr(n) for n in ROBOT_NAMES) + ", apf_mj/models/<robot>/"
                      "robot.xml) or registered name, or an MJCF robot file (a path ending in "
                      ".xml, relative to the scenario file; in an override, relative to the "
                      "current folder; docs/robots.md).", nonempty=True)
    duration_s: float = _key(
        _REQUIRED, "Simulated time after which the run ends, not reached.", gt=0, le=3600
    )
    goal: Goal = _key(_REQUIRED, "The goal.")
    seed: int = _key(0, "Seed of the sensor noise.", ge=0, le=SEED_MAX)
    start: Pose2 = _key(Pose2(), "Start pose of the robot.")
    floor: Floor = _key(Floor(), "The floor.")
    controller: ControllerConfig = field(
        default_factory=ControllerConfig,
        metadata={SPEC_METADATA: KeySpec("The controller: kind and its parameters (flat).")},
    )
    obstacles: tuple[Obstacle, ...] = _key(
        (), "Obstacles known a priori, one [[obstacles]] table each.", max_items=MAX_OBSTACLES
    )
    waypoints: tuple[Waypoint, ...] = _key(
        (),
        "Route: points reached in turn before the goal, one [[waypoints]] table each.",
        max_items=MAX_WAYPOINTS,
    )
    sim: SimConfig = _key(SimConfig(), "Simulation rates.")
    sensors: SensorConfig = _key(SensorConfig(), "Sensor models.")
    expect: Expect = _key(Expect(), "Expectations checked by the pytest plugin.")
    source: str = field(default="<string>", compare=False, metadata={NOT_A_KEY: True})
    #: What loading changed that the user should know of (one line each; see load_scenario).
    notes: tuple[str, ...] = field(default=(), compare=False, metadata={NOT_A_KEY: True})
    #: Whether ``controller.kind`` may be an import path ``module:Class`` (kept by replace).
    allow_import: bool = field(default=False, compare=False, metadata={NOT_A_KEY: True})
    #: ``robot`` resolved and checked when loaded (:attr:`robot_model`).
    resolved_robot: RobotModel | None = field(default=None, compare=False, repr=False,
                                              metadata={NOT_A_KEY: True})

    @property
    def robot_model(self) -> RobotModel:
        """The robot resolved to its MJCF file (:class:`~apf_mj.sim.robots.RobotModel`): a
        name's, or the file ``robot`` names relative to the scenario file. What a world is
        built from (``WorldCache.get(scenario.robot_model, ...)``); ``robot`` stays as given
        (``to_dict`` writes it so)."""
        if self.resolved_robot is not None:
            return self.resolved_robot
        return resolve_robot(self.robot)

    def check(self, source: str) -> None:
        """The checks that involve more than one table (run once every table is valid)."""
        check_rates(self.sim, self.duration_s, source)
        points = [("start", self.start.x_m, self.start.y_m),
                  ("goal", self.goal.x_m, self.goal.y_m)]
        points += [(f"waypoints[{j}]", w.x_m, w.y_m) for j, w in enumerate(self.waypoints)]
        check_obstacles(self.obstacles, points, source)
        check_sensors(self.sensors.lidar, self.controller, source)

    @property
    def route(self) -> tuple[tuple[float, float, float], ...]:
        """The waypoints as ``(x_m, y_m, tolerance_m)``, unset tolerances resolved to the goal's.

        The route the controller is given (the goal follows as its last target).
        """
        tol = self.goal.tolerance_m
        return tuple(
            (w.x_m, w.y_m, tol if w.tolerance_m is None else w.tolerance_m) for w in self.waypoints
        )

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario (defaults filled in) as a TOML-shaped, JSON-able dict.

        The controller table is flat (``kind`` plus the selected kind's parameters); unset
        optional keys are left out; ``source`` and ``notes`` are not included.
        """
        return dump_table(self)

    def replace(self, overrides: Sequence[str]) -> Scenario:
        """A copy with ``dotted.key=value`` overrides applied, validated as a file is.

        The copy starts from :meth:`to_dict`, where every parameter of the selected controller
        kind is written out; an override ``controller.kind=<another kind>`` therefore first
        drops them, so the new kind starts from its defaults (override its parameters after
        the kind, e.g. ``["controller.kind=distance_vector", "controller.eta=100"]``).
        """
        return replace_scenario(self, overrides)


def build_scenario(
    data: Any,
    source: str,
    overrides: Sequence[str],
    *,
    allow_import: bool = False,
    applied: Sequence[Applied] = (),
    notes: tuple[str, ...] = (),
    known_robot: tuple[str, RobotModel] | None = None,
) -> Scenario:
    """Apply ``overrides`` to ``data``, validate it and build the scenario.

    ``applied`` are changes already made to ``data`` (:func:`load_scenario`'s ``controller``),
    blamed like overrides. ``known_robot``: a ``robot`` text already resolved and checked for
    this ``source`` and its model (:meth:`Scenario.replace`: the file is not checked again).
    """
    if isinstance(overrides, str):
        raise TypeError("overrides must be a sequence of 'dotted.key=value' strings, not a str")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", "a table of scenario keys", got(data))
    try:
        check_nesting(data)  # before anything walks it recursively
    except LimitError as err:
        raise err.scenario_error(source) from None
    raw: dict[str, Any] = copy.deepcopy(dict(data))
    applied = [*applied, *(apply_override(raw, text, source) for text in overrides)]
    raw.setdefault("controller", {})  # parsed when absent too: the loader fills the parameters
    special = {ControllerConfig: functools.partial(parse_controller, allow_import=allow_import),
               Obstacle: parse_obstacle}
    try:
        scenario: Scenario = parse_table(Scenario, raw, (), source, special=special)
        scenario.check(source)
        check_kind_sensors(scenario, source)
        if known_robot is not None and known_robot[0] == scenario.robot:
            robot = known_robot[1]
        else:
            typed = any(change.key == "robot" for change in applied)  # --set robot=PATH
            robot = check_robot(scenario.robot, source, typed)  # last: it may compile the file
        if scenario.sensors.lidar.enabled:
            check_robot_lidar(robot, source)
    except ScenarioError as err:
        change = attribute(err, applied)
        if change is None:
            raise
        raise ScenarioError(source, err.key, err.expected, err.got).blamed_on(
            change.param, change.value, source) from None
    return dataclasses.replace(scenario, source=source, notes=notes, allow_import=allow_import,
                               resolved_robot=robot)


def _peek(text: str) -> Any:
    """An override's value, or None where it is beyond the limits (its override says so)."""
    try:
        return override_value(text.strip())
    except LimitError:
        return None


def replace_scenario(scenario: Scenario, overrides: Sequence[str]) -> Scenario:
    """:meth:`Scenario.replace`: ``scenario`` with ``overrides`` applied, validated anew.

    An override ``controller.kind=<another kind>`` first drops the parameters of the old kind
    (``controller.map`` stays); ``obstacles.<i>.shape=<another shape>`` first drops the keys of
    obstacle i's old shape that the new one does not take (``x_m``, ``y_m`` and ``height_m``
    stay).
    """
    data = scenario.to_dict()
    if not isinstance(overrides, str):
        kind_seen = False
        shapes = {i: o.shape for i, o in enumerate(scenario.obstacles)}
        for text in overrides:
            key, sep, value = text.partition("=")
            key = key.strip()
            if not sep:
                continue
            if key == "controller.kind" and not kind_seen:
                kind_seen = True
                kind = _peek(value)
                if kind != scenario.controller.kind and isinstance(kind, str) and (
                    kind in controller_kinds() or is_import_path(kind)
                ):
                    data["controller"] = {"kind": scenario.controller.kind,
                                          "map": scenario.controller.map}
            match = re.fullmatch(r"obstacles\.([0-9]+)\.shape", key)
            if match and int(match.group(1)) in shapes:
                index, shape = int(match.group(1)), _peek(value)
                old = shapes[index]
                if shape != old and shape in OBSTACLE_SHAPES:
                    item = data["obstacles"][index]
                    data["obstacles"][index] = {k: item[k] for k in common_keys(old, shape)
                                                if k in item}
                    shapes[index] = shape
    allow = scenario.allow_import or is_import_path(scenario.controller.kind)
    known = None if scenario.resolved_robot is None else (scenario.robot,
                                                           scenario.resolved_robot)
    return build_scenario(
        data, scenario.source, overrides, allow_import=allow, notes=scenario.notes,
        known_robot=known,
    )
