"""The ``[controller]`` table: ``kind`` looked up in :mod:`apf_mj.control.registry`, ``map`` (for
any kind), the table's other keys filling that kind's parameter dataclass.

A parameter field declared with :func:`apf_mj.control.keys.key` carries its description and range; a
plain field is accepted too: its type from the annotation (float, int, bool, str, a tuple of
those, ``X | None``), any finite value, its dataclass default (none: a required key).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator, Mapping
from typing import Any, get_args, get_origin

from apf_mj.control import registry
from apf_mj.control.keys import KeySpec
from apf_mj.control.needs import EXPECTED, declared_sensors
from apf_mj.errors import ControllerSpecError, ScenarioError, Worded, did_you_mean
from apf_mj.experiments.scenario.checks import check_needed_sensors
from apf_mj.experiments.scenario.limits import MAX_STRING_CHARS
from apf_mj.experiments.scenario.parse import check_keys, parse_scalar, parse_table
from apf_mj.experiments.scenario.schema import DEFAULT_KIND, ControllerConfig
from apf_mj.experiments.scenario.spec import (
    PathT,
    fmt_path,
    got,
    hints,
    is_point,
    key_fields,
    unwrap_optional,
)

__all__ = [
    "ParamsError", "param_fields", "kind_names", "known_kinds", "kinds_text", "controller_params",
    "parse_controller", "check_kind_sensors"
]

_SCALARS = (float, int, bool, str)
_PARAM_TYPES = "parameters of type float, int, bool, str, a tuple of those or X | None"
#: Where an import path is accepted: a phrase the command line says its own way.
_IMPORT_ONLY = "an import path is accepted only {import_path_from}"
_IMPORT_FROM = {"import_path_from": "from a controller argument or with allow_import=True"}

Fields = list[tuple[dataclasses.Field[Any], KeySpec]]

#: The table's keys that are not parameters of the kind (a parameter of that name is shadowed).
_OWN_KEYS: tuple[str, ...] = ("kind", "map")


class ParamsError(Exception):
    """A parameter dataclass the scenario cannot read (an annotation of an unsupported type)."""


def _supported(hint: Any) -> bool:
    base, _ = unwrap_optional(hint)
    if base in _SCALARS:
        return True
    if get_origin(base) is not tuple:
        return False
    args = get_args(base)
    if len(args) == 2 and args[1] is Ellipsis:
        return args[0] in _SCALARS or is_point(args[0])
    return bool(args) and args[0] in _SCALARS and all(a is args[0] for a in args)


def param_fields(cls: type) -> Fields:
    """The keys of a parameter dataclass (:class:`ParamsError` for one it cannot read)."""
    try:
        types_of = hints(cls)
    except Exception as err:  # a user's annotations that do not resolve
        raise ParamsError(
            f"{cls.__qualname__}: annotations that do not resolve ({type(err).__name__}: {err})"
        ) from None
    fields = key_fields(cls)
    for f, _ in fields:
        if not _supported(types_of[f.name]):
            raise ParamsError(f"{cls.__qualname__}.{f.name}: {types_of[f.name]!r}")
    return fields


def kind_names() -> tuple[str, ...]:
    """Every registered kind, the built-ins first, then the others in registration order."""
    return registry.controller_kinds()


def controller_params(config: ControllerConfig) -> Any:
    """``config.params``, or where None the defaults of its kind (from the registry; a
    :class:`TypeError` for a kind whose parameters have no defaults)."""
    if config.params is not None:
        return config.params
    return registry.controller_spec(config.kind).default_params()


def known_kinds(
    kinds: Iterable[str] | None = None,
) -> Iterator[tuple[str, type | None, Fields]]:
    """Every registered kind (or each of ``kinds``) whose parameters can be read: its name,
    parameter dataclass (None without parameters) and keys, built-ins first."""
    for name in kind_names() if kinds is None else kinds:
        try:
            params = registry.controller_spec(name).params
            fields = [] if params is None else param_fields(params)
        except (ControllerSpecError, ParamsError):
            continue
        yield name, params, fields


def kinds_text(kinds: tuple[str, ...], allow_import: bool = False) -> str:
    """``one of 'apf_force', 'distance_vector'`` (``or an import path`` where allowed)."""
    text = "one of " + ", ".join(repr(k) for k in kinds)
    return text + " or an import path module:Class" if allow_import else text


def _kind(
    raw: Mapping[Any, Any], kind_path: str, source: str, allow_import: bool
) -> registry.ControllerSpec:
    """``controller.kind`` checked against the registry; returns its spec."""
    kind = raw.get("kind", DEFAULT_KIND)
    kinds = kind_names()
    if isinstance(kind, str) and len(kind) > MAX_STRING_CHARS:  # before any lookup or import
        raise ScenarioError(source, kind_path,
                            f"a controller kind of at most {MAX_STRING_CHARS} characters",
                            f"a string of {len(kind)} characters")
    if isinstance(kind, str) and registry.is_import_path(kind):
        if not allow_import:
            raise ScenarioError(
                source,
                kind_path,
                Worded("a registered controller kind ({kinds}); " + _IMPORT_ONLY, _IMPORT_FROM,
                       kinds=kinds_text(kinds)),
                got(kind),
            )
    elif not isinstance(kind, str) or kind not in kinds:
        raise ScenarioError(source, kind_path, kinds_text(kinds, allow_import),
                            got(kind) + did_you_mean(kind, kinds))
    try:
        return registry.controller_spec(kind, kind_path)
    except ControllerSpecError as err:
        text = str(err).removeprefix(kind_path).lstrip(": ").replace("\n", " ")
        expected = (
            "an importable controller (module:Class)"
            if registry.is_import_path(kind)
            else "a controller kind that loads"
        )
        raise ScenarioError(source, kind_path, expected, text) from None


def parse_controller(
    raw: Any, path: PathT, source: str, *, allow_import: bool = False
) -> ControllerConfig:
    """Validate the ``[controller]`` table; ``allow_import``: ``kind`` may be ``module:Class``."""
    if not isinstance(raw, Mapping):
        raise ScenarioError(source, fmt_path(path), "a table", got(raw))
    kind_path = fmt_path((*path, "kind"))
    spec = _kind(raw, kind_path, source, allow_import)
    try:
        own_fields = [] if spec.params is None else param_fields(spec.params)
    except ParamsError as err:
        raise ScenarioError(source, kind_path, f"a controller with {_PARAM_TYPES}", str(err)) \
            from None
    map_field, map_spec = {f.name: (f, sp) for f, sp in key_fields(ControllerConfig)}["map"]
    source_map = map_field.default
    if "map" in raw:
        source_map = parse_scalar(str, map_spec, raw["map"], (*path, "map"), source)
    rest = {k: v for k, v in raw.items() if k not in _OWN_KEYS}
    own = {f.name for f, _ in own_fields}
    for k in rest:
        if k in own:
            continue
        others = [
            name
            for name, _, fields in known_kinds()
            if name != spec.name and k in {f.name for f, _ in fields}
        ]
        if others:
            accepted = ", ".join([*_OWN_KEYS, *(f.name for f, _ in own_fields)])
            err = ScenarioError(
                source,
                fmt_path((*path, k)),
                f"one of the keys of kind {spec.name!r}: {accepted}",
                f"{k!r}, a key of kind " + " and ".join(repr(o) for o in others),
            )
            err.related = (kind_path,)
            raise err
    if spec.params is None:
        check_keys(rest, list(_OWN_KEYS), path, source)
        return ControllerConfig(spec.name, None, source_map)
    try:
        params = parse_table(spec.params, rest, path, source, extra_keys=_OWN_KEYS)
    except (TypeError, ValueError) as err:  # the parameter dataclass's own checks
        raise ScenarioError(
            source,
            fmt_path(path),
            f"parameters that {spec.params.__qualname__} accepts",
            f"{type(err).__name__}: {err}".replace("\n", " "),
        ) from None
    return ControllerConfig(spec.name, params, source_map)


def check_kind_sensors(scenario: Any, source: str) -> None:
    """The sensors that ``scenario``'s ``controller.kind`` declares it needs (its class's
    ``sensors``, :mod:`apf_mj.control.needs`) are fitted in the scenario."""
    kind = scenario.controller.kind
    try:
        needed = declared_sensors(registry.controller_spec(kind).factory, "controller.kind")
    except ControllerSpecError as err:
        declared = ("sensors = " + got(err.declared) if hasattr(err, "declared")
                    else str(err).removeprefix("controller.kind: "))
        raise ScenarioError(source, "controller.kind", f"a controller that declares {EXPECTED}",
                            declared) from None
    check_needed_sensors(scenario.sensors, needed, f"controller.kind {kind!r}", source)
