"""What a benchmark runs: its worlds (generated families and folders of scenario files), written
out as scenario files, times its controllers times its seeds, and its definition file."""

from __future__ import annotations

import dataclasses
import hashlib
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from apf_mj.errors import ScenarioError, UsageError, did_you_mean
from apf_mj.experiments.scenario import Scenario, load_scenario
from apf_mj.experiments.scenario.document import build_scenario
from apf_mj.experiments.scenario.overrides import override_value
from apf_mj.experiments.sweep.grid import canonical
from apf_mj.experiments.worlds import (
    FAMILIES,
    GeneratedWorld,
    NoPathError,
    family_worlds,
    folder_worlds,
    write_world,
)
from apf_mj.io import json_ready

if TYPE_CHECKING:
    from apf_mj.sim.robots import RobotModel

__all__ = ["DEFINITION_FILE", "MAPS", "SENSED_OVERRIDES", "WORLDS_DIR", "BenchRun", "Param",
           "check_controllers", "check_map", "check_robot", "collect_worlds", "definition",
           "params_of", "parse_controllers", "parse_families", "parse_params", "plan_runs",
           "row_key_of", "run_key", "sensor_overrides"]

#: The benchmark's definition, checked when it resumes into a folder.
DEFINITION_FILE = "benchmark.json"
#: Where the worlds are written inside the output folder, one sub-folder per family.
WORLDS_DIR = "worlds"
#: Maps a benchmark can give the controllers.
MAPS: tuple[str, ...] = ("known", "sensed")
#: The overrides of a sensed-map benchmark.
SENSED_OVERRIDES: tuple[str, ...] = ("controller.map=sensed", "sensors.lidar.enabled=true")
#: The override that fits the lidar (the generated worlds leave it off).
LIDAR_ON = "sensors.lidar.enabled=true"


def sensor_overrides(controller: str, map_source: str = "known") -> list[str]:
    """The overrides a run of ``controller`` gets from the benchmark itself: the sensed map's
    (:data:`SENSED_OVERRIDES`), else the lidar where the controller declares it needs it (its
    ``sensors``, :mod:`apf_mj.control.needs`: a learned policy's, say), as the worlds leave it
    off. A controller that cannot be resolved gets none (:func:`check_controllers` says why)."""
    if map_source == "sensed":
        return list(SENSED_OVERRIDES)
    from apf_mj.control.needs import declared_sensors
    from apf_mj.control.registry import controller_spec
    from apf_mj.errors import ControllerSpecError

    try:
        needed = declared_sensors(controller_spec(controller).factory)
    except ControllerSpecError:
        return []
    return [LIDAR_ON] if "lidar" in needed else []


@dataclass(frozen=True)
class BenchRun:
    """One run of a benchmark: a world of a family, a controller, a seed."""

    family: str
    world: str
    controller: str
    seed: int
    robot: str
    path: str
    """The world's scenario file (in the output folder)."""
    difficulty: dict[str, Any]


def parse_families(text: str) -> list[str]:
    """``forest,gaps,...``: built-in family names or folders of scenario files, in order,
    without repeats."""
    items = [t.strip() for t in str(text).split(",")]
    if not str(text).strip() or not all(items):
        raise UsageError.about("families", "expected family names ({names}) or folders of "
                               "scenario files separated by commas, got {got!r}",
                               names=", ".join(FAMILIES), got=text)
    for item in items:
        if item not in FAMILIES and not Path(item).is_dir():
            why = " (a file)" if Path(item).exists() else \
                f" (no such folder){did_you_mean(item, FAMILIES)}"
            raise UsageError.about("families", "{item!r}: expected one of {names} or a folder "
                                   "of scenario files{why}", item=item,
                                   names=", ".join(FAMILIES), why=why)
    unique = list(dict.fromkeys(items))
    names: dict[str, str] = {}
    for item in unique:
        name = _family_name(item)
        if name in names:
            raise UsageError.about("families", "{item!r}: expected families of distinct "
                                   "names, got a second {name!r} (as {first!r})", item=item,
                                   name=name, first=names[name])
        names[name] = item
    return unique


def parse_controllers(text: str) -> list[str]:
    """``a,b,...``: registered names or import paths, in order, without repeats."""
    items = [t.strip() for t in str(text).split(",")]
    if not str(text).strip() or not all(items):
        raise UsageError.about("controllers", "expected controllers separated by commas "
                               "(registered names or module:Class), got {got!r}", got=text)
    return list(dict.fromkeys(_absolute(c) for c in items))


@dataclass(frozen=True)
class Param:
    """One parameter of one of a benchmark's controllers: ``NAME.key=value``."""

    controller: str
    """The controller, as :func:`parse_controllers` gives it."""
    key: str
    value: str
    """The value's text, read as an override's (TOML, else the bare text)."""

    @property
    def override(self) -> str:
        """The scenario override that sets it: ``controller.key=value``."""
        return f"controller.{self.key}={self.value}"

    @property
    def text(self) -> str:
        """``NAME.key=value``."""
        return f"{self.controller}.{self.key}={self.value}"


#: The ``[controller]`` keys that a benchmark sets itself (its controllers and its map).
_OWN_KEYS = ("kind", "map")


def parse_params(params: Sequence[str], controllers: Sequence[str]) -> list[Param]:
    """``NAME.key=value`` texts, each a parameter of the controller NAME (one of
    ``controllers``, as :func:`parse_controllers` gives them; a file path may be relative),
    in order; each key once per controller. Only the form is checked here, the keys and
    values by :func:`check_controllers`."""
    if isinstance(params, str):
        raise UsageError.about("params", "expected a list of NAME.key=value texts, got the "
                               "str {got!r}", got=params)
    found: list[Param] = []
    for text in params:
        if not isinstance(text, str):
            raise UsageError.about("params", "expected a NAME.key=value text, got {got!r}",
                                   got=text)
        head, sep, value = text.partition("=")
        name, dot, key = head.strip().rpartition(".")
        if not sep or not dot or not name or not key.strip():
            raise UsageError.about("params", "expected NAME.key=value with NAME one of the "
                                   "{controllers} ({names}), got {got!r}", value=text,
                                   names=", ".join(controllers), got=text)
        controller, key = _absolute(name.strip()), key.strip()
        if controller not in controllers:
            raise UsageError.about("params", "expected NAME.key=value with NAME one of the "
                                   "{controllers} ({names}), got {got!r}{hint}", value=text,
                                   names=", ".join(controllers), got=name.strip(),
                                   hint=did_you_mean(name.strip(), controllers))
        if key in _OWN_KEYS:
            raise UsageError.about("params", "expected a parameter of {name!r}, got {key!r}: "
                                   "the benchmark sets the kind ({controllers}) and the map "
                                   "({map_source})", value=text, name=controller, key=key)
        if any(p.controller == controller and p.key == key for p in found):
            raise UsageError.about("params", "expected each parameter once, got {key!r} of "
                                   "{name!r} twice", value=text, key=key, name=controller)
        found.append(Param(controller, key, value.strip()))
    return found


def params_of(params: Sequence[Param], controller: str) -> list[str]:
    """The scenario overrides of ``controller``'s parameters (``controller.key=value``)."""
    return [p.override for p in params if p.controller == controller]


def _absolute(controller: str) -> str:
    """A ``path/to/file.py:Class`` controller with its path made absolute (so that the rerun
    commands work from the output folder); other names as they are."""
    path, sep, cls = controller.rpartition(":")
    if sep and path.endswith(".py"):
        return f"{os.path.abspath(path)}:{cls}"
    return controller


def check_robot(robot: str | os.PathLike[str] | RobotModel | None) -> RobotModel | None:
    """The robot every world is for (None: each family's own), resolved (a file relative to
    the current folder) and a file held to the robot contract; a one-line
    :class:`UsageError` about ``robot`` (a :class:`~apf_mj.errors.RobotModelError` naming the
    file and the element) otherwise."""
    if robot is None:
        return None
    from apf_mj.sim.robot_contract import check_robot_file
    from apf_mj.sim.robots import BUILT_IN, resolve_robot

    model = resolve_robot(robot, where="robot")
    if model.source not in (BUILT_IN, "registered"):  # those are checked already
        check_robot_file(model.path, model.shown)
    return model


def _worlds(family: str, count: int, first: int, robot: RobotModel | None = None
            ) -> list[GeneratedWorld]:
    if family in FAMILIES:
        try:
            return family_worlds(family, count, first, robot)
        except NoPathError as err:  # a robot too large for a family sized in metres
            raise UsageError.about("robot", "{why}", why=str(err)) from None
    try:
        worlds = folder_worlds(family, robot)
    except ValueError as err:  # the message names the folder or the file
        raise UsageError(str(err)) from None
    if not worlds:
        raise UsageError(f"{family}: expected scenario files (*.toml) in the folder, got none")
    return worlds[first:first + count]


def _family_name(family: str) -> str:
    return family if family in FAMILIES else Path(family).resolve().name


def collect_worlds(families: Sequence[str], count: int, first: int = 0,
                   robot: RobotModel | None = None
                   ) -> tuple[list[tuple[str, GeneratedWorld]], str]:
    """Every family's worlds ``first .. first + count - 1`` as ``(family name, world)`` and
    the worlds' digest, each for ``robot`` (None: the family's own robots, a folder's files
    their own); nothing is written."""
    worlds: list[tuple[str, GeneratedWorld]] = []
    digest = hashlib.sha256()
    for family in families:
        name = _family_name(family)
        for world in _worlds(family, count, first, robot):
            digest.update(canonical(json_ready(world.scenario)).encode())
            worlds.append((name, world))
    return worlds, digest.hexdigest()


def _benchmark_table(world: GeneratedWorld, controller: str) -> dict[str, Any]:
    """The ``[controller]`` table a run of ``controller`` on ``world`` starts from: the world's
    own where it names that kind (a folder family's file), else ``{kind = controller}``."""
    table = world.scenario.get("controller")
    if isinstance(table, Mapping) and table.get("kind") == controller:
        return dict(table)
    return {"kind": controller}


def check_controllers(controllers: Sequence[str], world: GeneratedWorld,
                      params: Sequence[Param] = (), map_source: str = "known") -> None:
    """Each controller is one a scenario accepts, with its ``params`` (a :class:`ScenarioError`
    names the first that is not, blamed on the controller or on the parameter), checked on
    ``world`` (with :func:`sensor_overrides`) before anything is written."""
    for controller in controllers:
        data = {**world.scenario, "controller": _benchmark_table(world, controller)}
        mine = [p for p in params if p.controller == controller]
        own = sensor_overrides(controller, map_source)
        try:
            build_scenario(data, "controllers", own, allow_import=True)
        except ScenarioError as err:
            raise err.blamed_on("controllers", controller) from None
        if not mine:
            continue
        try:
            build_scenario(data, "params", [*own, *(p.override for p in mine)],
                           allow_import=True)
        except ScenarioError as err:
            blame = err.blame[2] if err.blame is not None else None
            param = next((p for p in mine if p.override == blame), mine[-1])
            raise err.blamed_on("params", param.text) from None


def plan_runs(
    worlds: Sequence[tuple[str, GeneratedWorld]], controllers: Sequence[str],
    seeds: Sequence[int], out_dir: Path, map_source: str = "known",
    params: Sequence[Param] = (),
) -> tuple[list[BenchRun], list[Scenario]]:
    """Write every world into ``out_dir/worlds/<family>/`` and list the runs and their
    scenarios (world-major: family, world, controller, seed); each controller with its
    ``params`` (after a folder family's own ``[controller]`` keys for its kind)."""
    runs: list[BenchRun] = []
    scenarios: list[Scenario] = []
    for name, world in worlds:
        path = os.fspath(write_world(world, out_dir / WORLDS_DIR / name))
        for controller in controllers:
            overrides = [*sensor_overrides(controller, map_source),
                         *params_of(params, controller)]
            base = load_scenario(path, overrides, controller=controller)
            for seed in seeds:
                runs.append(BenchRun(name, world.name, controller, seed, world.robot, path,
                                     dict(world.difficulty)))
                scenarios.append(dataclasses.replace(base, seed=seed))  # seeds checked before
    return runs, scenarios


def check_map(map_source: str) -> None:
    """``map_source`` is one of :data:`MAPS`."""
    if map_source not in MAPS:
        raise UsageError.about("map_source", "expected one of {maps}, got {got!r}",
                               maps=", ".join(MAPS), got=map_source)


def definition(families: Sequence[str], controllers: Sequence[str], count: int,
               seeds: Sequence[int], map_source: str, digest: str, first: int = 0,
               params: Sequence[Param] = (), robot: RobotModel | None = None
               ) -> dict[str, Any]:
    """The benchmark's definition as ``benchmark.json`` holds it (``params`` as ``{controller:
    {key: value}}``, left out where there are none; ``robot`` the name, or a file's absolute
    path, of the robot every world is for, left out where each family has its own)."""
    spec = {
        "version": 1,
        "kind": "benchmark",
        "families": [_family_name(f) for f in families],
        "controllers": list(controllers),
        "worlds": count,
        "first_world": first,
        "seeds": list(seeds),
        "map": map_source,
        "worlds_digest": digest,
        "compared": ["kind", "families", "controllers", "worlds", "first_world", "seeds",
                     "map", "robot", "worlds_digest", "params"],
    }
    if robot is not None:
        spec["robot"] = robot.name
    if params:
        table: dict[str, dict[str, Any]] = {}
        for p in params:
            table.setdefault(p.controller, {})[p.key] = json_ready(override_value(p.value))
        spec["params"] = table
    return spec


def run_key(run: BenchRun) -> tuple[str, int]:
    """A run's identity in ``results.jsonl``."""
    return row_key_of(dataclasses.asdict(run))


def row_key_of(row: Any) -> tuple[str, int]:
    """A results row's identity (``KeyError``/``TypeError`` for a row that has none)."""
    if not all(isinstance(row[k], str) for k in ("family", "world", "controller")):
        raise TypeError("a benchmark row names its family, world and controller")
    if not isinstance(row["seed"], int):
        raise TypeError("a benchmark row has an integer seed")
    return canonical({"family": row["family"], "world": row["world"],
                      "controller": row["controller"]}), row["seed"]
