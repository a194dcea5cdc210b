"""Generated world families for a navigation benchmark, and the path check that keeps them
feasible (``docs/worlds.md``).

A world is a pure function of (family, index, robot) (:func:`generate_world`), kept only if the
robot's footprint has a collision-free path from start to goal, and carries its difficulty
figures (:func:`difficulty`); :func:`write_world` writes it as an ordinary scenario file and
:func:`folder_worlds` reads a folder of a user's own scenario files as a family.

Modules: :mod:`.robots` (what the worlds need of a robot model), :mod:`.freespace` (the grid
path check), :mod:`.walkers` (the timing rule for moving obstacles), :mod:`.assess` (a
scenario's figures), :mod:`.layout` (a world under construction), :mod:`.families`,
:mod:`.crossings` and :mod:`.barn` (the generators), :mod:`.generate` (families, indices and
robots), :mod:`.files`.
"""

from __future__ import annotations

from apf_mj.experiments.worlds.assess import DIFFICULTY_KEYS, difficulty
from apf_mj.experiments.worlds.files import folder_worlds, write_world
from apf_mj.experiments.worlds.freespace import NoPathError
from apf_mj.experiments.worlds.generate import (
    FAMILIES,
    GeneratedWorld,
    family_worlds,
    generate_world,
)

__all__ = [
    "FAMILIES", "DIFFICULTY_KEYS", "GeneratedWorld", "NoPathError", "difficulty",
    "family_worlds", "folder_worlds", "generate_world", "write_world"
]
