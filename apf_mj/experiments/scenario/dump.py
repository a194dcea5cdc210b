"""A scenario as a TOML-shaped, JSON-able dict (:meth:`Scenario.to_dict`)."""

from __future__ import annotations

import dataclasses
from typing import Any

from apf_mj.experiments.scenario.controller import controller_params
from apf_mj.experiments.scenario.geometry import SHAPE_KEYS
from apf_mj.experiments.scenario.schema import ControllerConfig, Obstacle
from apf_mj.experiments.scenario.spec import key_fields

__all__ = ["dump_table", "dump_value"]


def dump_value(value: Any) -> Any:
    """A value as TOML writes it: tables as dicts, tuples as lists, the controller flat, an
    obstacle with its shape's keys only (a controller's ``params=None`` as its kind's
    defaults)."""
    if isinstance(value, ControllerConfig):
        filled = controller_params(value)
        params = {} if filled is None else dump_table(filled)
        return {"kind": value.kind, "map": value.map, **params}
    if isinstance(value, Obstacle):  # only its shape's keys
        table = dump_table(value)
        return {k: table[k] for k in SHAPE_KEYS[value.shape] if k in table}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dump_table(value)
    if isinstance(value, tuple):
        return [dump_value(v) for v in value]
    return value


def dump_table(obj: Any) -> dict[str, Any]:
    """A dataclass of keys as a dict: plain values first, then tables (as TOML writes them).

    Unset optional keys (None) and empty arrays that cannot be written empty are left out.
    """
    plain: dict[str, Any] = {}
    tables: dict[str, Any] = {}
    for f, spec in key_fields(type(obj)):
        value = getattr(obj, f.name)
        if value is None or (spec.min_items and value == ()):
            continue
        dumped = dump_value(value)
        is_table = isinstance(dumped, dict) or (
            isinstance(dumped, list) and bool(dumped) and isinstance(dumped[0], dict)
        )
        (tables if is_table else plain)[f.name] = dumped
    return {**plain, **tables}
