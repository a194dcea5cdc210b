"""Every scenario key with its default and description (:func:`describe_keys`, ``apf-mj keys``)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable
from dataclasses import MISSING
from typing import TYPE_CHECKING, Any, NamedTuple, get_args, get_origin

from apf_mj.control.keys import KeySpec
from apf_mj.experiments.scenario.controller import kind_names, kinds_text, known_kinds
from apf_mj.experiments.scenario.document import Scenario
from apf_mj.experiments.scenario.schema import ControllerConfig
from apf_mj.experiments.scenario.spec import default_of, hints, key_fields, unwrap_optional, what

if TYPE_CHECKING:
    from apf_mj.control.interface import RobotInfo

__all__ = ["describe_keys", "ResolvedDefault", "resolved_defaults"]

Row = tuple[str, str, str]


class ResolvedDefault(NamedTuple):
    """A controller key whose default is unset, and what it is for one robot."""

    kind: str
    key: str
    """The key's name in the ``[controller]`` table."""
    value: Any
    """Its value for the robot, or None where the law resolves it only during a run (or its
    parameters have no ``for_robot``)."""


def _default_text(f: dataclasses.Field[Any]) -> str:
    value = default_of(f)
    if value is MISSING:
        return "(required)"
    if value is None:
        return "(unset)"
    if dataclasses.is_dataclass(value):
        return "(table)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return json.dumps(list(value))
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def _doc(cls: type, f: dataclasses.Field[Any], spec: KeySpec) -> str:
    """A key's description; a field declared without a description is named."""
    return spec.doc or f"Parameter {f.name} of {cls.__qualname__}."


def _describe(cls: type, prefix: str, rows: list[Row], kinds: tuple[str, ...] | None) -> None:
    types_of = hints(cls)
    for f, spec in key_fields(cls):
        key = f"{prefix}.{f.name}" if prefix else f.name
        doc = _doc(cls, f, spec)
        hint, _ = unwrap_optional(types_of[f.name])
        if hint is ControllerConfig:
            rows.append((key, _default_text(f), doc))
            _describe_controller(key, rows, kinds)
        elif dataclasses.is_dataclass(hint):
            rows.append((key, _default_text(f), doc))
            _describe(hint, key, rows, kinds)  # type: ignore[arg-type]
        elif get_origin(hint) is tuple and dataclasses.is_dataclass(get_args(hint)[0]):
            rows.append((key, _default_text(f), f"{doc} Expected: {what(hint, spec)}."))
            _describe(get_args(hint)[0], key + "[]", rows, kinds)
        else:
            rows.append((key, _default_text(f), f"{doc} Expected: {what(hint, spec)}."))


def _describe_controller(prefix: str, rows: list[Row], kinds: tuple[str, ...] | None) -> None:
    own = {f.name: (f, s) for f, s in key_fields(ControllerConfig)}
    kind_field, kind_spec = own["kind"]
    expected = kinds_text(kind_names() if kinds is None else kinds)
    rows.append(
        (f"{prefix}.kind", _default_text(kind_field), f"{kind_spec.doc} Expected: {expected}.")
    )
    map_field, map_spec = own["map"]
    rows.append((f"{prefix}.map", _default_text(map_field),
                 f"{map_spec.doc} Expected: {what(str, map_spec)}."))
    # a key shared by several kinds is listed once (dotted keys are unique)
    entries: dict[str, list[tuple[str, str, str]]] = {}
    for kind, params, _ in known_kinds(kinds):
        if params is None:
            continue
        kind_rows: list[Row] = []
        _describe(params, prefix, kind_rows, kinds)
        for key, default, text in kind_rows:
            entries.setdefault(key, []).append((kind, default, text))
    for key, per_kind in entries.items():
        names = " or ".join(f'"{kind}"' for kind, _, _ in per_kind)
        if len({(default, text) for _, default, text in per_kind}) == 1:
            _, default, text = per_kind[0]
            rows.append((key, default, f"(kind = {names}) {text}"))
        else:
            text = " ".join(f'(kind = "{k}", default {d}) {t}' for k, d, t in per_kind)
            rows.append((key, "(per kind)", text))


def describe_keys(kinds: Iterable[str] | None = None) -> list[Row]:
    """Every scenario key as ``(dotted key, default, description)``, in schema order.

    Defaults are written as in TOML (``0.1``, ``"gyro"``, ``true``, ``[]``), or ``(required)``,
    ``(unset)`` (optional, not checked when absent) and ``(table)``. Keys of array-of-table
    items are written ``obstacles[].x_m``. Controller parameters are listed for every kind whose
    parameters can be read (built-ins first), each description starting with
    ``(kind = "<kind>")``; a key several kinds share is listed once. Descriptions end with the
    accepted values.

    ``kinds``: the controller kinds to list and describe (default: every registered one, the
    installed entry points included); ``describe_keys(BUILTIN_LAWS)`` is what
    docs/scenario-keys.md holds, whatever else is installed.
    """
    rows: list[Row] = []
    _describe(Scenario, "", rows, None if kinds is None else tuple(kinds))
    return rows


def resolved_defaults(robot: RobotInfo, kinds: Iterable[str] | None = None
                      ) -> list[ResolvedDefault]:
    """Every controller key left unset by default, as it resolves for ``robot`` (a
    :class:`~apf_mj.control.interface.RobotInfo`): through the parameters' ``for_robot(robot)``
    (the built-in laws scale their defaults with the robot, :mod:`apf_mj.control.scaling`),
    kind by kind in :func:`describe_keys`' order; ``kinds`` as there."""
    rows: list[ResolvedDefault] = []
    for kind, params, fields in known_kinds(None if kinds is None else tuple(kinds)):
        if params is None:
            continue
        try:
            defaults = params()
        except Exception:  # parameters without defaults for every key: nothing to resolve
            continue
        unset = [f.name for f, _ in fields if getattr(defaults, f.name) is None]
        resolve = getattr(defaults, "for_robot", None)
        resolved = resolve(robot) if unset and callable(resolve) else defaults
        rows += [ResolvedDefault(kind, name, getattr(resolved, name)) for name in unset]
    return rows
