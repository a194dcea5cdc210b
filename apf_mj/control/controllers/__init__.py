"""The built-in control laws, one per module, each registered by name.

``apf_force`` is paper B's force field with vortex escape (:mod:`.apf_force`),
``distance_vector`` paper A's distance vectors (:mod:`.distance_vector`), ``dwa`` Fox et al.'s
dynamic window approach (:mod:`.dwa`, the reference that is no potential field). They
implement :class:`apf_mj.Controller` like any user's controller and reach the registry through
:func:`register_builtins`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from apf_mj.control.controllers.apf_force import ApfForceController, ApfForceParams
from apf_mj.control.controllers.apf_robust import ApfRobustController, ApfRobustParams
from apf_mj.control.controllers.distance_vector import (
    DistanceVectorController,
    DistanceVectorParams,
)
from apf_mj.control.controllers.dwa import DwaController, DwaParams

if TYPE_CHECKING:
    from apf_mj.control.registry import ControllerRegistry

__all__ = ["ApfForceController", "ApfForceParams", "ApfRobustController", "ApfRobustParams",
           "DistanceVectorController",
           "DistanceVectorParams", "DwaController", "DwaParams", "BUILTIN", "register_builtins"]

#: Built-in kinds and their classes (the parameter dataclass is each class's ``Params``).
BUILTIN: dict[str, type] = {
    "apf_force": ApfForceController,
    "distance_vector": DistanceVectorController,
    "apf_robust": ApfRobustController,
    "dwa": DwaController,
}


def register_builtins(registry: ControllerRegistry) -> None:
    """Register the built-in laws in ``registry``."""
    for name, cls in BUILTIN.items():
        registry.register(name, cls, source="built-in", replace=True)
