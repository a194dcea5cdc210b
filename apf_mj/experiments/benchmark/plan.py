"""What a benchmark runs: its worlds (generated families and folders of scenario files), written
out as scenario files, times its controllers times its seeds, and its definition file."""

from __future__ import annotations

import dataclasses
import hashlib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apf_mj.errors import ScenarioError, UsageError, did_you_mean
from apf_mj.experiments.scenario import Scenario, load_scenario, scenario_from_dict
from apf_mj.experiments.sweep.grid import canonical
from apf_mj.experiments.worlds import (
    FAMILIES,
    GeneratedWorld,
    family_worlds,
    folder_worlds,
    write_world,
)
from apf_mj.io import json_ready

__all__ = ["DEFINITION_FILE", "MAPS", "SENSED_OVERRIDES", "WORLDS_DIR", "BenchRun",
           "check_controllers", "check_map", "collect_worlds", "definition",
           "parse_controllers", "parse_families", "plan_runs", "row_key_of", "run_key"]

#: The benchmark's definition, checked when it resumes into a folder.
DEFINITION_FILE = "benchmark.json"
#: Where the worlds are written inside the output folder, one sub-folder per family.
WORLDS_DIR = "worlds"
#: Maps a benchmark can give the controllers.
MAPS: tuple[str, ...] = ("known", "sensed")
#: The overrides of a sensed-map benchmark.
SENSED_OVERRIDES: tuple[str, ...] = ("controller.map=sensed", "sensors.lidar.enabled=true")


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


def _absolute(controller: str) -> str:
    """A ``path/to/file.py:Class`` controller with its path made absolute (so that the rerun
    commands work from the output folder); other names as they are."""
    path, sep, cls = controller.rpartition(":")
    if sep and path.endswith(".py"):
        return f"{os.path.abspath(path)}:{cls}"
    return controller


def _worlds(family: str, count: int, first: int) -> list[GeneratedWorld]:
    if family in FAMILIES:
        return family_worlds(family, count, first)
    try:
        worlds = folder_worlds(family)
    except ValueError as err:  # the message names the folder or the file
        raise UsageError(str(err)) from None
    if not worlds:
        raise UsageError(f"{family}: expected scenario files (*.toml) in the folder, got none")
    return worlds[first:first + count]


def _family_name(family: str) -> str:
    return family if family in FAMILIES else Path(family).resolve().name


def collect_worlds(families: Sequence[str], count: int, first: int = 0
                   ) -> tuple[list[tuple[str, GeneratedWorld]], str]:
    """Every family's worlds ``first .. first + count - 1`` as ``(family name, world)`` and
    the worlds' digest; nothing is written."""
    worlds: list[tuple[str, GeneratedWorld]] = []
    digest = hashlib.sha256()
    for family in families:
        name = _family_name(family)
        for world in _worlds(family, count, first):
            digest.update(canonical(json_ready(world.scenario)).encode())
            worlds.append((name, world))
    return worlds, digest.hexdigest()


def check_controllers(controllers: Sequence[str], world: GeneratedWorld) -> None:
    """Each controller is one a scenario accepts (a :class:`ScenarioError` names the first
    that is not), checked on ``world`` before anything is written."""
    for controller in controllers:
        data = {**world.scenario, "controller": {"kind": controller}}
        try:
            scenario_from_dict(data, "controllers", allow_import=True)
        except ScenarioError as err:
            raise err.blamed_on("controllers", controller) from None


def plan_runs(
    worlds: Sequence[tuple[str, GeneratedWorld]], controllers: Sequence[str],
    seeds: Sequence[int], out_dir: Path, map_source: str = "known",
) -> tuple[list[BenchRun], list[Scenario]]:
    """Write every world into ``out_dir/worlds/<family>/`` and list the runs and their
    scenarios (world-major: family, world, controller, seed)."""
    overrides = SENSED_OVERRIDES if map_source == "sensed" else ()
    runs: list[BenchRun] = []
    scenarios: list[Scenario] = []
    for name, world in worlds:
        path = os.fspath(write_world(world, out_dir / WORLDS_DIR / name))
        for controller in controllers:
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
               seeds: Sequence[int], map_source: str, digest: str, first: int = 0
               ) -> dict[str, Any]:
    """The benchmark's definition as ``benchmark.json`` holds it."""
    return {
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
                     "map", "worlds_digest"],
    }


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
