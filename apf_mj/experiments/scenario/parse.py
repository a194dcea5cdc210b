"""Validating TOML values and tables against a schema dataclass, with one-line messages."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, get_args, get_origin

from apf_mj.control.keys import KeySpec
from apf_mj.errors import ScenarioError, did_you_mean
from apf_mj.experiments.scenario.limits import MAX_ITEMS, MAX_STRING_CHARS, short_key
from apf_mj.experiments.scenario.spec import (
    PathT,
    fixed_length,
    fmt_path,
    got,
    has_default,
    hints,
    in_range,
    is_point,
    key_fields,
    point_what,
    unwrap_optional,
    what,
)

__all__ = ["Special", "parse_table", "parse_value", "parse_scalar", "check_keys"]

#: Parsers of particular table types (``{ControllerConfig: ...}``): ``(raw, path, source)``.
Special = Mapping[Any, Callable[[Any, PathT, str], Any]]


def parse_scalar(hint: Any, spec: KeySpec, value: Any, path: PathT, source: str) -> Any:
    """A bool, string, integer or finite number of the spec's range (an int for a float)."""

    def fail() -> ScenarioError:
        return ScenarioError(source, fmt_path(path), what(hint, spec), got(value))

    if hint is bool:
        if not isinstance(value, bool):
            raise fail()
        return value
    if hint is str:
        if not isinstance(value, str):
            raise fail()
        most = MAX_STRING_CHARS if spec.max_chars is None else spec.max_chars
        if len(value) > most:  # before anything reads it
            bounded = dataclasses.replace(spec, max_chars=most)
            raise ScenarioError(source, fmt_path(path), what(hint, bounded),
                                f"a string of {len(value)} characters")
        if spec.nonempty and not value.strip():
            raise fail()
        if spec.choices and value not in spec.choices:
            raise fail()
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise fail()
    if hint is int:
        if not isinstance(value, int):
            raise fail()
        number: float = value
    else:
        try:
            number = float(value)
        except OverflowError:
            raise fail() from None
        if not math.isfinite(number):
            raise fail()
    if not in_range(number, spec):
        raise fail()
    return number


def check_keys(raw: Mapping[Any, Any], accepted: Sequence[str], path: PathT, source: str) -> None:
    """An unknown key is an error listing the accepted ones (and the nearest)."""
    for k in raw:
        if k in accepted:
            continue
        raise ScenarioError(
            source,
            short_key(fmt_path((*path, str(k)))),
            "one of the keys " + ", ".join(accepted),
            f"unknown key {got(k)}{did_you_mean(k, accepted)}",
        )


def parse_table(
    cls: type,
    raw: Any,
    path: PathT,
    source: str,
    extra_keys: Sequence[str] = (),
    special: Special | None = None,
) -> Any:
    """Validate a TOML table against dataclass ``cls`` and build it."""
    if not isinstance(raw, Mapping):
        what_text = "a table of scenario keys" if not path else "a table"
        raise ScenarioError(source, fmt_path(path), what_text, got(raw))
    types_of = hints(cls)
    specs = key_fields(cls)
    check_keys(raw, [*extra_keys, *(f.name for f, _ in specs)], path, source)
    values: dict[str, Any] = {}
    for f, spec in specs:
        sub = (*path, f.name)
        if f.name in raw:
            values[f.name] = parse_value(types_of[f.name], spec, raw[f.name], sub, source, special)
        elif not has_default(f):
            what_text = what(types_of[f.name], spec)
            raise ScenarioError(source, fmt_path(sub), f"{what_text} (required)", "nothing")
    return cls(**values)


def parse_value(
    hint: Any, spec: KeySpec, value: Any, path: PathT, source: str, special: Special | None = None
) -> Any:
    """One key's value: a table, an array, a scalar or (for ``X | None``) None."""
    hint_base, optional = unwrap_optional(hint)
    if optional and value is None:
        return None
    if special and hint_base in special:
        return special[hint_base](value, path, source)
    if dataclasses.is_dataclass(hint_base):
        return parse_table(hint_base, value, path, source, special=special)  # type: ignore[arg-type]
    if get_origin(hint_base) is tuple:
        return _parse_array(hint_base, spec, value, path, source, special)
    return parse_scalar(hint_base, spec, value, path, source)


def _parse_point(spec: KeySpec, value: Any, path: PathT, source: str) -> tuple[float, float]:
    """An ``[x_m, y_m]`` pair of finite numbers within the spec's bounds."""
    ok = isinstance(value, (list, tuple)) and len(value) == 2
    if ok:
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                ok = False
                break
            try:
                number = float(v)
            except OverflowError:
                ok = False
                break
            if not (math.isfinite(number) and in_range(number, spec)):
                ok = False
                break
    if not ok:
        raise ScenarioError(source, fmt_path(path), point_what(spec), got(value))
    return float(value[0]), float(value[1])


def _parse_array(
    hint: Any, spec: KeySpec, value: Any, path: PathT, source: str, special: Special | None
) -> tuple[Any, ...]:
    item = get_args(hint)[0]
    size = fixed_length(hint)
    if not isinstance(value, (list, tuple)) or (size is not None and len(value) != size):
        got_text = f"{len(value)} items" if isinstance(value, (list, tuple)) else got(value)
        raise ScenarioError(source, fmt_path(path), what(hint, spec), got_text)
    most = spec.max_items if spec.max_items is not None else MAX_ITEMS  # before any item
    if size is None and len(value) > most:
        bounded = dataclasses.replace(spec, max_items=most)
        raise ScenarioError(source, fmt_path(path), what(hint, bounded), f"{len(value)} items")
    if spec.min_items is not None and len(value) < spec.min_items:
        noun = "point" if is_point(item) else "item"
        count = "one" if spec.min_items == 1 else str(spec.min_items)
        plural = "" if spec.min_items == 1 else "s"
        raise ScenarioError(
            source,
            fmt_path(path),
            f"at least {count} {noun}{plural} (leave the key out for none)",
            f"{len(value)} items" if value else "an empty array",
        )
    if special and item in special:
        items = tuple(special[item](v, (*path, i), source) for i, v in enumerate(value))
    elif dataclasses.is_dataclass(item):
        items = tuple(
            parse_table(item, v, (*path, i), source, special=special)  # type: ignore[arg-type]
            for i, v in enumerate(value)
        )
    elif is_point(item):
        items = tuple(_parse_point(spec, v, (*path, i), source) for i, v in enumerate(value))
    else:
        items = tuple(parse_scalar(item, spec, v, (*path, i), source) for i, v in enumerate(value))
    if spec.unique:
        seen: set[Any] = set()
        for i, v in enumerate(items):
            if v in seen:
                raise ScenarioError(
                    source,
                    fmt_path((*path, i)),
                    f"a value not already in {fmt_path(path)}",
                    f"{got(v)} again",
                )
            seen.add(v)
    return items
