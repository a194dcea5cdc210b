"""The built-in control laws as data: a kind's name to the ``module:Class`` that implements it.

Only strings, no import of a law: the registry (:mod:`apf_mj.control.registry`) imports a law's
module the first time its name is looked up, and the parameter dataclass is the class's nested
``Params``. The order is the order in which the kinds are listed.
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["BUILTIN_LAWS"]

#: Built-in ``controller.kind`` names to ``module:Class`` (read-only).
BUILTIN_LAWS: MappingProxyType[str, str] = MappingProxyType({
    "apf_force": "apf_mj.control.controllers.apf_force:ApfForceController",
    "distance_vector": "apf_mj.control.controllers.distance_vector:DistanceVectorController",
    "apf_robust": "apf_mj.control.controllers.apf_robust:ApfRobustController",
    "dwa": "apf_mj.control.controllers.dwa:DwaController",
})
