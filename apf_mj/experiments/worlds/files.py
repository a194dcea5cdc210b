"""Worlds as scenario files: :func:`write_world` writes one, :func:`folder_worlds` reads a
folder of a user's own scenario files as a family.

A written world is the scenario dict as TOML (through ``tomli_w``) under a comment header that
names its family, index, robot and difficulty figures; it loads with
:func:`apf_mj.experiments.scenario.load_scenario` into the scenario the dict describes.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import tomli_w

from apf_mj.experiments.scenario import scenario_from_dict
from apf_mj.experiments.scenario.load import read_scenario_file
from apf_mj.experiments.scenario.schema import DEFAULT_KIND
from apf_mj.experiments.worlds.assess import DIFFICULTY_KEYS, difficulty
from apf_mj.experiments.worlds.freespace import NoPathError
from apf_mj.experiments.worlds.generate import GeneratedWorld
from apf_mj.io import write_text_atomic

if TYPE_CHECKING:
    from apf_mj.sim.robots import RobotModel

__all__ = ["world_header", "write_world", "folder_worlds"]


def world_header(world: GeneratedWorld) -> str:
    """The comment lines a written world starts with."""
    figures = ", ".join(f"{k} = {world.difficulty[k]:g}" for k in DIFFICULTY_KEYS
                        if k in world.difficulty)
    return (f"# {world.name}: world {world.index} of the family {world.family!r} "
            f"(apf_mj.experiments.worlds), robot {world.robot}\n"
            f"# difficulty: {figures}\n\n")


def write_world(world: GeneratedWorld, folder: str | os.PathLike[str]) -> Path:
    """Write ``world`` to ``<folder>/<name>.toml`` (the folder made if need be), atomically;
    return the path."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{world.name}.toml"
    write_text_atomic(path, world_header(world) + tomli_w.dumps(world.scenario))
    return path


def _controller_table(data: Mapping[str, Any]) -> dict[str, Any] | None:
    """A file's ``[controller]`` table as a benchmark keeps it: ``kind`` (written out) and the
    parameters the file sets, without ``map``; None where it sets no parameter."""
    table = data.get("controller")
    if not isinstance(table, Mapping):
        return None
    params = {k: v for k, v in table.items() if k not in ("kind", "map")}
    if not params:
        return None
    return {"kind": table.get("kind", DEFAULT_KIND), **params}


def folder_worlds(folder: str | os.PathLike[str], robot: str | RobotModel | None = None
                  ) -> list[GeneratedWorld]:
    """The scenario files ``*.toml`` of ``folder`` as a family named after the folder, in file
    name order (index 0, 1, ...), each with the path check's difficulty figures.

    ``robot`` (a name, a file relative to the current folder, or a model; None: each file's
    own) replaces every file's ``robot``, as its name or the file's absolute path, and the
    figures are the path check's for it.

    A world's ``scenario`` is the file's own table; its ``[controller]`` table is kept where it
    holds parameters, with its ``kind`` written out (a benchmark runs that kind with them and
    any other kind with its defaults) and without ``map`` (the benchmark sets the map).

    Raises ``ValueError`` for a folder that is missing or holds no scenario file,
    :class:`apf_mj.experiments.scenario.ScenarioError` for an invalid file and
    :class:`~apf_mj.experiments.worlds.freespace.NoPathError` (naming the file) for one without a
    collision-free path among its static obstacles (its moving ones are the user's to judge:
    the timing rule that filters generated worlds is not applied).
    """
    base = Path(folder)
    if not base.is_dir():
        raise ValueError(f"{os.fspath(folder)!r}: expected a folder of scenario files")
    files = sorted(p for p in base.glob("*.toml") if p.is_file() and not p.name.startswith("."))
    if not files:
        raise ValueError(f"{os.fspath(folder)!r}: no scenario files (*.toml) in the folder")
    family = base.resolve().name
    mine = None
    if robot is not None:
        from apf_mj.sim.robots import resolve_robot

        mine = resolve_robot(robot).name
    worlds = []
    for index, file in enumerate(files):
        data = read_scenario_file(file)  # within the limits on input, read once
        if mine is not None:
            data["robot"] = mine
        scenario = scenario_from_dict(data, os.fspath(file))
        try:
            figures = difficulty(scenario, walkers=False)
        except NoPathError as err:
            raise NoPathError(f"{file}: {err}") from None
        table = _controller_table(data)
        data.pop("controller", None)
        if table is not None:
            data["controller"] = table
        worlds.append(GeneratedWorld(family, index, file.stem, scenario.robot, data, figures))
    return worlds
