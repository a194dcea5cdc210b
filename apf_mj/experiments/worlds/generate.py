"""Generated worlds: :func:`generate_world` (a pure function of family, index and robot),
:func:`family_worlds` and :class:`GeneratedWorld`.

World ``i`` of a family runs on the robot it is asked for, else on the family's own cycle
(:func:`robot_cycle`): ``ROBOT_CYCLE[i % 2]``, but the Jackal for ``barn``
(:data:`FAMILY_ROBOTS`).
Candidates are drawn from ``numpy.random.default_rng([crc32(family), i, attempt])`` for attempt
0, 1, ... and the first that passes the path check (with room to turn in place at the start and
the goal) is kept, so the same (family, index, robot) always gives the same world; another robot
gets the same draws, sized to it. Its duration is ``max(30, 8 OT)`` seconds rounded up to 5 s,
``OT`` the optimal time (shortest path over top speed), but for a family with its own
:class:`~apf_mj.experiments.worlds.families.Rules` (``barn``), which also set the goal's
tolerance and ``must_stop`` and the lidar's field of view.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from apf_mj.experiments.scenario import ScenarioError, scenario_from_dict
from apf_mj.experiments.worlds.assess import assess
from apf_mj.experiments.worlds.barn import barn
from apf_mj.experiments.worlds.crossings import crossings
from apf_mj.experiments.worlds.families import Draft, Rules, far, forest, gaps, slippery, traps
from apf_mj.experiments.worlds.freespace import NoPathError
from apf_mj.experiments.worlds.robots import ROBOT_CYCLE, RobotFacts, robot_facts

if TYPE_CHECKING:
    from apf_mj.sim.robots import RobotModel

__all__ = [
    "FAMILIES", "FAMILY_ROBOTS", "MAX_ATTEMPTS", "GeneratedWorld", "generate_world",
    "family_worlds", "robot_cycle", "world_duration_s"
]

#: The built-in families, in order.
FAMILIES: tuple[str, ...] = ("forest", "gaps", "traps", "far", "crossings", "slippery", "barn")
#: The robots a family's worlds run on in turn where no robot is asked for, if not
#: :data:`~apf_mj.experiments.worlds.robots.ROBOT_CYCLE`: ``barn``'s are the BARN challenge's
#: robot's, the Jackal's (its field is sized in metres, too narrow for paper A's 1.6 m castor
#: robot).
FAMILY_ROBOTS: Mapping[str, tuple[str, ...]] = MappingProxyType({"barn": ("jackal",)})
#: Candidates drawn for one world before giving up (a generator fault, not a user error).
MAX_ATTEMPTS = 200

_Builder = Callable[[np.random.Generator, RobotFacts, int], Draft]
_BUILDERS: Mapping[str, _Builder] = MappingProxyType({
    "forest": forest, "gaps": gaps, "traps": traps, "far": far, "crossings": crossings,
    "slippery": slippery, "barn": barn,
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


def robot_cycle(family: str) -> tuple[str, ...]:
    """The robots ``family``'s worlds run on in turn where no robot is asked for."""
    return FAMILY_ROBOTS.get(family, ROBOT_CYCLE)


def _check_family(family: str) -> None:
    if family not in _BUILDERS:
        raise ValueError(f"unknown world family {family!r}; known: {', '.join(FAMILIES)}")


def generate_world(family: str, index: int, robot: str | RobotModel | None = None
                   ) -> GeneratedWorld:
    """World ``index`` (>= 0) of ``family`` (one of :data:`FAMILIES`; ``ValueError``
    otherwise) for ``robot`` (a robot's name or file, or a resolved model; None: the family's
    cycle, :func:`robot_cycle`). The world's ``robot`` is the name, or a file's absolute path.

    Raises :class:`NoPathError` (a ``ValueError``) when no candidate leaves the robot a path:
    a robot too large for a family sized in metres (``barn``); ``RuntimeError`` for that fault
    of a family sized to the robot."""
    from apf_mj.sim.robots import resolve_robot

    _check_family(family)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"world index must be an integer >= 0, got {index!r}")
    index = int(index)
    if robot is None:
        cycle = robot_cycle(family)
        robot = cycle[index % len(cycle)]
    model = resolve_robot(robot)
    facts = robot_facts(model)
    name = f"{family}-{index:03d}"
    seed = zlib.crc32(family.encode("utf-8"))
    why = ""
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([seed, index, attempt])
        draft = _BUILDERS[family](rng, facts, index)
        yaw = float(rng.uniform(-math.pi, math.pi))
        rules = draft.rules
        tolerance = facts.goal_tolerance_m if rules is None else rules.tolerance_m
        data = draft.layout.scenario(name, model.name, draft.goal_xy, tolerance, yaw,
                                     draft.friction)
        _apply_rules(data, rules)
        try:  # a candidate with a point inside an obstacle is refused like one without a path
            found = assess(scenario_from_dict(data, name), turn_in_place=True)
        except (NoPathError, ScenarioError) as err:
            why = str(err)
            continue
        data["duration_s"] = (world_duration_s(found.difficulty["optimal_time_s"])
                              if rules is None else float(rules.duration_s))
        scenario_from_dict(data, name)  # still valid with its duration
        return GeneratedWorld(family, index, name, model.name, data, found.difficulty)
    text = f"{name}: no candidate of {MAX_ATTEMPTS} passed the path check (the last: {why})"
    if family in _SIZED_IN_METRES:
        raise NoPathError(f"{text}; the family is sized in metres, robot {model.label!r} may "
                          "be too large for it")
    raise RuntimeError(text)


#: The families whose worlds are not sized to the robot.
_SIZED_IN_METRES = frozenset({"barn"})


def _apply_rules(data: dict[str, Any], rules: Rules | None) -> None:
    """Write a family's own goal and sensor rules into the scenario dict (the duration is
    written once the world is kept)."""
    if rules is None:
        return
    if not rules.must_stop:
        data["goal"]["must_stop"] = False
    if rules.lidar_fov_deg is not None:
        data["sensors"] = {"lidar": {"fov_deg": float(rules.lidar_fov_deg)}}


def family_worlds(family: str, count: int, first: int = 0,
                  robot: str | RobotModel | None = None) -> list[GeneratedWorld]:
    """Worlds ``first .. first + count - 1`` of ``family``, for ``robot`` (None: the family's
    cycle)."""
    _check_family(family)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
        raise ValueError(f"world count must be an integer >= 0, got {count!r}")
    if isinstance(first, bool) or not isinstance(first, (int, np.integer)) or first < 0:
        raise ValueError(f"first world must be an integer >= 0, got {first!r}")
    return [generate_world(family, i, robot) for i in range(int(first), int(first) + int(count))]
