"""A controller given as an object, written down as the ``[controller]`` table that ran.

``run_scenario(scenario, controller=obj)`` (and a :class:`~apf_mj.sim.simulation.Simulation`
given ``controller=``) runs ``obj``, not the scenario's ``[controller]`` table, so the summary's
``scenario.controller`` records ``obj`` (:func:`controller_table`):

- ``kind``: :func:`controller_path`, ``module:qualname`` of the object's class (of a plain
  function or class given as such: its own);
- ``map``: the scenario's ``controller.map`` (what the controller was told);
- its parameters, flat as in a scenario file, where the object exposes them: a ``params``
  attribute (or property) holding a dataclass instance or a mapping of names, else the object's
  own fields where the object is itself a dataclass instance. Nothing else is guessed: an object
  that exposes neither records ``kind`` and ``map`` only.

Parameters are written as a scenario writes them: nested dataclasses as tables, tuples as
arrays, numpy values as numbers or arrays, a None at the top level left out; a value of any
other type as its ``repr`` (a text: such a run cannot be redone from the table). A controller
whose class is importable and built as ``Class(params)`` from a nested ``Params`` is redone by
``scenario_from_dict(summary["scenario"], allow_import=True)``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

__all__ = ["controller_path", "controller_params_record", "controller_table"]


def controller_path(controller: Any) -> str:
    """``module:qualname`` of ``controller``'s class (a class, or a plain function without
    ``step``: its own)."""
    cls = controller if isinstance(controller, type) else type(controller)
    if getattr(controller, "step", None) is None and callable(controller):
        cls = controller
    return f"{getattr(cls, '__module__', '?')}:{getattr(cls, '__qualname__', repr(cls))}"


def _plain(value: Any) -> Any:
    """``value`` as JSON and TOML hold it (see the module)."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _fields(value)
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items() if v is not None}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist") and hasattr(value, "dtype"):  # numpy scalars and arrays
        return value.tolist()
    return repr(value)


def _fields(obj: Any) -> dict[str, Any]:
    """A dataclass instance's fields (``init`` fields only, None left out) as plain values."""
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name, None)
        if f.init and value is not None:
            out[f.name] = _plain(value)
    return out


def controller_params_record(controller: Any) -> dict[str, Any]:
    """The parameters ``controller`` exposes, as plain values (empty when it exposes none)."""
    try:
        params = getattr(controller, "params", None)
    except Exception:  # a property that raises: nothing can be said
        params = None
    if isinstance(params, type):
        params = None
    if dataclasses.is_dataclass(params):
        return _fields(params)
    if isinstance(params, Mapping):
        return _plain(params)
    if dataclasses.is_dataclass(controller) and not isinstance(controller, type):
        return _fields(controller)
    return {}


def controller_table(controller: Any, map_source: str) -> dict[str, Any]:
    """The ``[controller]`` table of a controller given as an object: ``kind``, ``map`` and its
    parameters (see the module)."""
    params = controller_params_record(controller)
    params.pop("kind", None)
    params.pop("map", None)
    return {"kind": controller_path(controller), "map": map_source, **params}
