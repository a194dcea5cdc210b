"""What a key is: its dataclass field, :class:`~apf_mj.control.keys.KeySpec` and type, and the words
the messages use for keys, values and what a key accepts."""

from __future__ import annotations

import dataclasses
import functools
import types
from collections.abc import Mapping
from dataclasses import MISSING
from types import MappingProxyType
from typing import Any, Union, get_args, get_origin, get_type_hints

from apf_mj.control.keys import KeySpec, key_spec
from apf_mj.errors import short_repr

__all__ = [
    "NOT_A_KEY", "PathT", "fmt_path", "got", "num", "key_fields", "has_default", "default_of",
    "hints", "unwrap_optional", "is_point", "fixed_length", "range_text", "what", "point_what",
    "in_range"
]

#: Metadata flag of a dataclass field that is not a scenario key (``Scenario.source``, ...).
NOT_A_KEY = "apf_mj.experiments.scenario.not_a_key"
#: Longest ``repr`` of a value quoted in an error message.
MAX_REPR = 80

PathT = tuple[str | int, ...]


def fmt_path(path: PathT) -> str:
    """``("obstacles", 2, "x_m")`` -> ``"obstacles[2].x_m"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else part
    return out


def got(value: Any) -> str:
    """A value as the ``got`` of a message (its ``repr``, shortened)."""
    return short_repr(value, MAX_REPR)


def num(x: float) -> str:
    """A number as messages write it (``2`` for ``2.0``)."""
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def key_fields(cls: type) -> list[tuple[dataclasses.Field[Any], KeySpec]]:
    """The fields of a dataclass that are scenario keys, with their specs.

    Every field set by ``__init__`` is a key except those marked :data:`NOT_A_KEY`; a field
    declared without :func:`apf_mj.control.keys.key` gets a bare spec.
    """
    return [
        (f, key_spec(f))
        for f in dataclasses.fields(cls)
        if f.init and not f.metadata.get(NOT_A_KEY)
    ]


def has_default(f: dataclasses.Field[Any]) -> bool:
    """True for a field with a default (value or factory): an optional key."""
    return f.default is not MISSING or f.default_factory is not MISSING


def default_of(f: dataclasses.Field[Any]) -> Any:
    """A field's default value (:data:`dataclasses.MISSING` for a required key)."""
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return MISSING


@functools.lru_cache(maxsize=256)
def hints(cls: type) -> Mapping[str, Any]:
    """The resolved type hints of a dataclass (resolved once, read-only)."""
    return MappingProxyType(get_type_hints(cls))


def unwrap_optional(hint: Any) -> tuple[Any, bool]:
    """``X | None`` -> ``(X, True)``; any other hint -> ``(hint, False)``."""
    if get_origin(hint) in (Union, types.UnionType):
        args = [a for a in get_args(hint) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return hint, False


def is_point(hint: Any) -> bool:
    """``tuple[float, float]``: a fixed-length ``[x_m, y_m]`` pair (an item of a point array)."""
    return get_origin(hint) is tuple and get_args(hint) == (float, float)


def fixed_length(hint: Any) -> int | None:
    """The length of a fixed-length tuple hint (``tuple[int, int]``: 2), None for ``X, ...``."""
    args = get_args(hint)
    return None if len(args) == 2 and args[1] is Ellipsis else len(args)


def range_text(spec: KeySpec) -> str:
    """A spec's bounds in words (``> 0 and <= 10``)."""
    parts = []
    if spec.gt is not None:
        parts.append(f"> {num(spec.gt)}")
    if spec.ge is not None:
        parts.append(f">= {num(spec.ge)}")
    if spec.lt is not None:
        parts.append(f"< {num(spec.lt)}")
    if spec.le is not None:
        parts.append(f"<= {num(spec.le)}")
    return " and ".join(parts)


def point_what(spec: KeySpec) -> str:
    """What an ``[x_m, y_m]`` pair accepts, in words."""
    bounds = range_text(spec)
    return "an [x_m, y_m] pair of finite numbers" + (f" {bounds}" if bounds else "")


_NOUNS = {int: "integers", float: "finite numbers", str: "strings", bool: "booleans"}


def _array_what(hint: Any, spec: KeySpec) -> str:
    item = get_args(hint)[0]
    bounds = range_text(spec)
    if dataclasses.is_dataclass(item):
        text = "an array of tables"
    elif is_point(item):
        text = "an array of [x_m, y_m] pairs of finite numbers" + (f" {bounds}" if bounds else "")
    else:
        size = fixed_length(hint)
        text = "an array of " + ("" if size is None else f"{size} ")
        text += ("distinct " if spec.unique else "") + _NOUNS[item]
        text += f" {bounds}" if bounds else ""
    counts = []
    if spec.min_items is not None:
        counts.append(f"at least {spec.min_items}")
    if spec.max_items is not None:
        counts.append(f"at most {spec.max_items}")
    if counts:
        text += f" ({', '.join(counts)})"
    return text


def what(hint: Any, spec: KeySpec) -> str:
    """What a key accepts, in words (the 'expected ...' of error messages)."""
    hint, _ = unwrap_optional(hint)
    if get_origin(hint) is tuple:
        return _array_what(hint, spec)
    if dataclasses.is_dataclass(hint):
        return "a table"
    if spec.choices:
        return "one of " + ", ".join(repr(c) for c in spec.choices)
    if hint is bool:
        return "true or false"
    if hint is str:
        text = "a non-empty string" if spec.nonempty else "a string"
        return text if spec.max_chars is None else f"{text} of at most {spec.max_chars} characters"
    base = {float: "a finite number", int: "an integer"}[hint]
    bounds = range_text(spec)
    return f"{base} {bounds}" if bounds else base


def in_range(value: float, spec: KeySpec) -> bool:
    """True when ``value`` keeps the spec's bounds."""
    return not (
        (spec.gt is not None and not value > spec.gt)
        or (spec.ge is not None and not value >= spec.ge)
        or (spec.lt is not None and not value < spec.lt)
        or (spec.le is not None and not value <= spec.le)
    )
