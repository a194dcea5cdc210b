"""Generated worlds: :func:`generate_world` (a pure function of family and index),
:func:`family_worlds` and :class:`GeneratedWorld`.

World ``i`` of a family runs on robot ``ROBOT_CYCLE[i % 2]``. Candidates are drawn from
``numpy.random.default_rng([crc32(family), i, attempt])`` for attempt 0, 1, ... and the first
that passes the path check (with room to turn in place at the start and the goal) is kept, so
the same (family, index) always gives the same world. Its duration is ``max(30, 8 OT)``
seconds rounded up to 5 s, ``OT`` the optimal time (shortest path over top speed).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from apf_mj.experiments.scenario import ScenarioError, scenario_from_dict
from apf_mj.experiments.worlds.assess import assess
from apf_mj.experiments.worlds.crossings import crossings
from apf_mj.experiments.worlds.families import Draft, far, forest, gaps, slippery, traps
from apf_mj.experiments.worlds.freespace import NoPathError
from apf_mj.experiments.worlds.robots import ROBOT_CYCLE, RobotFacts, robot_facts

__all__ = [
    "FAMILIES", "MAX_ATTEMPTS", "GeneratedWorld", "generate_world", "family_worlds",
    "world_duration_s"
]

#: The built-in families, in order.
FAMILIES: tuple[str, ...] = ("forest", "gaps", "traps", "far", "crossings", "slippery")
#: Candidates drawn for one world before giving up (a generator fault, not a user error).
MAX_ATTEMPTS = 200

_Builder = Callable[[np.random.Generator, RobotFacts, int], Draft]
_BUILDERS: Mapping[str, _Builder] = MappingProxyType({
    "forest": forest, "gaps": gaps, "traps": traps, "far": far, "crossings": crossings,
    "slippery": slippery,
})


@dataclass(frozen=True)
class GeneratedWorld:
    """One world of a family: its scenario as a TOML-shaped dict (no ``[controller]`` table,
    but for a folder family's file that sets parameters: :func:`~apf_mj.experiments.worlds.
    files.folder_worlds`) and its difficulty figures (``narrowest_gap_m``, ``shortest_path_m``,
    ``path_ratio``, ``optimal_time_s``)."""

    family: str
    index: int
    name: str
    """``<family>-<index, three digits>`` for a generated world, the file's stem for a folder's."""
    robot: str
    scenario: dict[str, Any]
    difficulty: dict[str, float]


def world_duration_s(optimal_time_s: float) -> float:
    """``max(30, 8 optimal_time_s)`` rounded up to a multiple of 5 s."""
    return float(5 * math.ceil(max(30.0, 8.0 * optimal_time_s) / 5.0 - 1e-9))


def _check_family(family: str) -> None:
    if family not in _BUILDERS:
        raise ValueError(f"unknown world family {family!r}; known: {', '.join(FAMILIES)}")


def generate_world(family: str, index: int) -> GeneratedWorld:
    """World ``index`` (>= 0) of ``family`` (one of :data:`FAMILIES`; ``ValueError``
    otherwise)."""
    _check_family(family)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"world index must be an integer >= 0, got {index!r}")
    index = int(index)
    robot = ROBOT_CYCLE[index % len(ROBOT_CYCLE)]
    facts = robot_facts(robot)
    name = f"{family}-{index:03d}"
    seed = zlib.crc32(family.encode("utf-8"))
    why = ""
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([seed, index, attempt])
        draft = _BUILDERS[family](rng, facts, index)
        yaw = float(rng.uniform(-math.pi, math.pi))
        data = draft.layout.scenario(name, robot, draft.goal_xy, facts.goal_tolerance_m, yaw,
                                     draft.friction)
        try:  # a candidate with a point inside an obstacle is refused like one without a path
            found = assess(scenario_from_dict(data, name), turn_in_place=True)
        except (NoPathError, ScenarioError) as err:
            why = str(err)
            continue
        data["duration_s"] = world_duration_s(found.difficulty["optimal_time_s"])
        scenario_from_dict(data, name)  # still valid with its duration
        return GeneratedWorld(family, index, name, robot, data, found.difficulty)
    raise RuntimeError(f"{name}: no candidate of {MAX_ATTEMPTS} passed the path check (the last: "
                       f"{why})")


def family_worlds(family: str, count: int, first: int = 0) -> list[GeneratedWorld]:
    """Worlds ``first .. first + count - 1`` of ``family``."""
    _check_family(family)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
        raise ValueError(f"world count must be an integer >= 0, got {count!r}")
    if isinstance(first, bool) or not isinstance(first, (int, np.integer)) or first < 0:
        raise ValueError(f"first world must be an integer >= 0, got {first!r}")
    return [generate_world(family, i) for i in range(int(first), int(first) + int(count))]
