"""The controller's gains as Foxglove parameters (``apf-mj view --foxglove``): :class:`LiveGains`.

Each numeric parameter of the scenario's controller (a field of its parameter dataclass whose
type is a number, with its range from :func:`apf_mj.control.keys.key`) is a parameter named by
its scenario key, ``controller.k_att``; one left unset shows its value for the robot. A value
set from a client is validated as ``--set`` is (``Scenario.replace(["controller.k_att=2.5"])``,
the same :class:`~apf_mj.errors.ScenarioError`) and the controller is built from the new
scenario: a value either fails (:attr:`GainChange.refused` says why, the old value stays) or is
the running controller's from the next tick on (the stream swaps the law between ticks,
:mod:`apf_mj.tools.foxglove_live`). Thread-safe: the server's thread sets, the loop's takes.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any

from apf_mj.control.factory import make_controller
from apf_mj.control.interface import RobotInfo
from apf_mj.errors import ScenarioError, short_repr
from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.scenario.controller import controller_params
from apf_mj.experiments.scenario.spec import hints, key_fields, unwrap_optional
from apf_mj.tools.viewer_state import parameter_value

__all__ = ["GainChange", "LiveGains", "numeric_keys"]


def numeric_keys(scenario: Scenario) -> dict[str, type]:
    """The numeric parameters of ``scenario``'s controller: scenario key (``controller.k_att``)
    to its number type (``float`` or ``int``), in the dataclass's order; none for a kind
    without a parameter dataclass."""
    try:
        params = controller_params(scenario.controller)
    except Exception:  # a kind whose parameters have no defaults: nothing to tune
        return {}
    if params is None:
        return {}
    kinds = hints(type(params))
    out: dict[str, type] = {}
    for f, _spec in key_fields(type(params)):
        kind, _ = unwrap_optional(kinds.get(f.name))
        if kind in (float, int):
            out[f"controller.{f.name}"] = kind
    return out


@dataclass(frozen=True)
class GainChange:
    """One value a client set, accepted or refused."""

    key: str
    """The scenario key, ``controller.k_att``."""
    value: Any
    """The value as the client sent it."""
    received_tick: int
    """The tick the run was at (the next one to be stepped) when it came."""
    refused: str | None = None
    """Why it was refused (one line: the scenario's validation), or None: accepted."""
    old: float | int | None = None
    """The value before (and after, when refused)."""
    version: int = 0
    """The :attr:`LiveGains.version` it made (0 when refused)."""


class LiveGains:
    """The controller's numeric parameters, their current values and the changes a client asked
    for (see the module). ``scenario`` is the current one (the base with the changes so far);
    ``robot`` resolves the values left unset."""

    def __init__(self, scenario: Scenario, robot: RobotInfo | None = None) -> None:
        self._lock = threading.Lock()
        self.scenario = scenario
        self.robot = robot
        self.kinds = numeric_keys(scenario)
        self.version = 0
        """Counts the accepted changes: the loop swaps the controller when it moves."""
        self.changes: list[GainChange] = []
        """Every value set so far, in order."""
        self._built: Any = None

    @property
    def keys(self) -> tuple[str, ...]:
        """The parameters' names (scenario keys)."""
        return tuple(self.kinds)

    def value(self, key: str) -> float | int | None:
        """The current value of ``key`` (None where it cannot be resolved here)."""
        params = controller_params(self.scenario.controller)
        value = parameter_value(params, key.split(".", 1)[1], self.robot)
        if math.isnan(value):
            return None
        return int(value) if self.kinds[key] is int else float(value)

    def values(self, keys: list[str] | tuple[str, ...] | None = None
               ) -> list[tuple[str, float | int | None]]:
        """``(key, value)`` of each of ``keys`` that is a parameter (all of them: None or
        empty)."""
        with self._lock:
            wanted = self.keys if not keys else [k for k in keys if k in self.kinds]
            return [(k, self.value(k)) for k in wanted]

    def set(self, key: str, value: Any, tick: int) -> GainChange:
        """Validate ``value`` for ``key`` as ``--set`` does, and build the controller with it;
        the :class:`GainChange` (accepted or refused, with the reason)."""
        with self._lock:
            old = self.value(key) if key in self.kinds else None
            refused = None
            if key not in self.kinds:
                names = ", ".join(self.kinds) or "none"
                refused = f"{key}: not a numeric parameter of the controller (they are: {names})"
            else:
                try:
                    scenario = self.scenario.replace([f"{key}={value!r}"])
                    built = make_controller(scenario)
                except ScenarioError as err:
                    refused = f"{err.key or key}: expected {err.expected}, got {err.got}"
                except Exception as err:  # the law's constructor refused it
                    refused = f"{key}: the controller refused {short_repr(value)}: " \
                        f"{type(err).__name__}: {err}"
                else:
                    self.scenario = scenario
                    self._built = built
                    self.version += 1
            change = GainChange(key, value, tick, refused, old,
                                0 if refused is not None else self.version)
            self.changes.append(change)
            return change

    def current(self) -> tuple[int, Scenario, Any]:
        """The version, the scenario and the controller built with the latest accepted change
        (None before the first), read together, for the loop to swap in."""
        with self._lock:
            return self.version, self.scenario, self._built
