"""Building a scenario's controller from its ``[controller]`` table (kind and parameters)."""

from __future__ import annotations

from typing import Any

from apf_mj.control.registry import controller_spec

__all__ = ["make_controller", "build_controller"]


def make_controller(scenario: Any) -> Any:
    """A new controller of the scenario's ``controller.kind``, built from its parameters."""
    return controller_spec(scenario.controller.kind).build(scenario.controller.params)


class _Unbuilt:
    """Stands for a controller whose construction raised: the run fails at its start."""

    def __init__(self, error: Exception) -> None:
        self.error = error

    def reset(self, task: Any) -> None:
        raise RuntimeError(f"could not be built: {type(self.error).__name__}: {self.error}")

    def step(self, obs: Any) -> Any:  # pragma: no cover - reset fails first
        raise self.error


def build_controller(scenario: Any) -> Any:
    """:func:`make_controller`, or where the constructor raises a stand-in whose run fails at
    its start with ``controller_error`` (the controller's fault is its run's)."""
    try:
        return make_controller(scenario)
    except Exception as err:  # the user's constructor: the run's fault, not the testbed's
        return _Unbuilt(err)
