"""The built-in control laws, one per module.

``apf_force`` is paper B's force field with vortex escape (:mod:`.apf_force`),
``distance_vector`` paper A's distance vectors (:mod:`.distance_vector`), ``apf_robust`` the
papers' field with the literature's fixes (:mod:`.apf_robust`), ``dwa`` Fox et al.'s dynamic
window approach (:mod:`.dwa`, the reference that is no potential field). They implement
:class:`apf_mj.Controller` like any user's controller; the registry knows them by name from
:data:`apf_mj.control.builtins.BUILTIN_LAWS`. The names below are imported on first use, each
from its own module only, so that importing one law does not import the others.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from apf_mj.control.builtins import BUILTIN_LAWS

if TYPE_CHECKING:
    from apf_mj.control.controllers.apf_force import ApfForceController, ApfForceParams
    from apf_mj.control.controllers.apf_robust import ApfRobustController, ApfRobustParams
    from apf_mj.control.controllers.distance_vector import (
        DistanceVectorController,
        DistanceVectorParams,
    )
    from apf_mj.control.controllers.dwa import DwaController, DwaParams

__all__ = ["ApfForceController", "ApfForceParams", "ApfRobustController", "ApfRobustParams",
           "DistanceVectorController", "DistanceVectorParams", "DwaController", "DwaParams",
           "BUILTIN"]

_MODULES = {
    "ApfForceController": "apf_force", "ApfForceParams": "apf_force",
    "ApfRobustController": "apf_robust", "ApfRobustParams": "apf_robust",
    "DistanceVectorController": "distance_vector", "DistanceVectorParams": "distance_vector",
    "DwaController": "dwa", "DwaParams": "dwa",
}


def _builtin() -> dict[str, type]:
    """Built-in kinds and their classes (imports every law)."""
    out: dict[str, type] = {}
    for name, path in BUILTIN_LAWS.items():
        module, _, attr = path.partition(":")
        out[name] = getattr(importlib.import_module(module), attr)
    return out


def __getattr__(name: str) -> Any:
    if name == "BUILTIN":
        return _builtin()
    if name in _MODULES:
        module = importlib.import_module(f"{__name__}.{_MODULES[name]}")
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
