"""Which scenario an episode of :class:`~apf_mj.gym.env.NavigateEnv` runs: :class:`Episodes`.

One scenario (a file, a shipped name or a :class:`~apf_mj.experiments.scenario.Scenario`), or
a generated family's worlds (:func:`~apf_mj.experiments.worlds.generate.generate_world`): the
episode of seed ``s`` runs world ``first + s % worlds`` (``first + s`` without ``worlds``), with
``s`` as its noise seed. Every scenario gets the lidar (the observation's) and the map asked
for (``"sensed"``: none, as a sensed-map benchmark runs, ``SENSED_OVERRIDES``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

from apf_mj.experiments.benchmark.plan import MAPS, SENSED_OVERRIDES

__all__ = ["Episodes"]


def _check_count(name: str, value: Any, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ValueError(f"{name}: expected an integer >= {least}, got {value!r}")
    return value


class Episodes:
    """The scenarios of an environment's episodes (see the module)."""

    def __init__(self, scenario: Any = None, family: str | None = None, robot: Any = None,
                 first: int = 0, worlds: int | None = None, map: str = "known",
                 overrides: Sequence[str] = ()) -> None:
        from apf_mj.experiments.worlds.generate import FAMILIES

        if map not in MAPS:
            raise ValueError(f"map: expected one of {', '.join(MAPS)}, got {map!r}")
        if scenario is not None and family is not None:
            raise ValueError("scenario: give a scenario or a family, not both")
        if scenario is None and family is None:
            family = "forest"
        if family is not None and family not in FAMILIES:
            raise ValueError(f"family: expected one of {', '.join(FAMILIES)}, got {family!r}")
        self.first = _check_count("first", first, 0)
        self.worlds = None if worlds is None else _check_count("worlds", worlds, 1)
        self.family = family
        self.robot = robot
        self.map = map
        self.overrides = ["sensors.lidar.enabled=true",
                          *(SENSED_OVERRIDES if map == "sensed" else ("controller.map=known",)),
                          *overrides]
        self._fixed = None if scenario is None else self._load(scenario)

    def _load(self, scenario: Any) -> Any:
        from apf_mj.experiments.scenario import load_scenario

        if isinstance(scenario, (str, os.PathLike)):
            return load_scenario(scenario, self.overrides)
        if not hasattr(scenario, "replace"):
            raise TypeError(f"scenario: expected a path or a Scenario, got {scenario!r}")
        return scenario.replace(self.overrides)

    def index(self, seed: int) -> int | None:
        """The world index of the episode of ``seed`` (None: the one scenario)."""
        if self._fixed is not None:
            return None
        return self.first + (seed % self.worlds if self.worlds is not None else seed)

    def scenario(self, index: int | None) -> Any:
        """The scenario of world ``index`` (:meth:`index`)."""
        if index is None:
            return self._fixed
        from apf_mj.experiments.scenario import scenario_from_dict
        from apf_mj.experiments.worlds.generate import generate_world

        world = generate_world(self.family, index, self.robot)
        return scenario_from_dict(world.scenario, world.name, overrides=self.overrides)

    def robots(self) -> tuple[Any, ...]:
        """The robots the episodes may run (the space's wheel speeds hold each one's)."""
        if self._fixed is not None:
            return (self._fixed.robot,)
        if self.robot is not None:
            return (self.robot,)
        from apf_mj.experiments.worlds.generate import robot_cycle

        return robot_cycle(self.family)
