"""Dotted overrides ``dotted.key=value`` (the ``overrides`` of :func:`load_scenario`, the command
line's ``--set``), applied to the raw data before validation.

The value is read as a TOML value and, when that fails, taken as a bare string; items of an
array of tables are addressed by index (one past the last appends an item). An error caused by
an override is blamed on it (:func:`attribute`, :meth:`ScenarioError.blamed_on`): its source is
``file (overrides: dotted.key=value)``, which the command line writes ``file (--set ...)``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario.limits import (
    MAX_DEPTH,
    LimitError,
    check_nesting,
    short_key,
    toml_value,
)
from apf_mj.experiments.scenario.spec import fmt_path, got

__all__ = ["OVERRIDES", "Applied", "override_value", "apply_override", "attribute"]


#: The argument that overrides are given as (``load_scenario(path, overrides)``).
OVERRIDES = "overrides"


@dataclass(frozen=True)
class Applied:
    """One change made to the raw data: the argument that asked for it (``param``, ``"overrides"``
    or ``"controller"``) and the text it was given (``value``), the key it set, what it
    created."""

    param: str
    value: str
    key: str
    created: str | None


def override_value(text: str) -> Any:
    """The value of an override: TOML (``2``, ``"a"``, ``[0, 1]``), else the bare text.

    :class:`~apf_mj.experiments.scenario.limits.LimitError` for a value beyond the limits of
    a file (nested too deep, too long).
    """
    return toml_value(text)


def _is_index(part: str) -> bool:
    return re.fullmatch(r"[0-9]+", part) is not None


def _error(source: str, text: str, key: str, expected: str, got_: str) -> ScenarioError:
    """The error of the override ``text``, read with ``source``."""
    return ScenarioError(source, key, expected, got_).blamed_on(OVERRIDES, text, source)


def apply_override(data: dict[str, Any], text: str, source: str) -> Applied:
    """Apply one ``dotted.key=value`` override to the raw ``data`` in place."""
    key_text, sep, value_text = text.partition("=")
    parts = [p.strip() for p in key_text.split(".")]
    if not sep or not key_text.strip():
        raise _error(source, text, "", "an override dotted.key=value", got(text))
    if not all(parts):
        raise _error(source, text, short_key(key_text.strip()), "a dotted key without empty parts",
                     got(text))
    if len(parts) > MAX_DEPTH:  # the key's tables nest as deep as its parts
        raise _error(source, text, short_key(key_text.strip()),
                     f"a dotted key of at most {MAX_DEPTH} parts", f"{len(parts)} parts")
    try:
        value = override_value(value_text.strip())
        check_nesting(value, tuple(parts))
    except LimitError as err:
        raise _error(source, text, err.key or short_key(key_text.strip()), err.expected,
                     err.got) from None
    cur: Any = data
    path: list[str | int] = []
    created: str | None = None
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(cur, list):
            if not _is_index(part) or int(part) > len(cur):
                raise _error(
                    source,
                    text,
                    fmt_path(tuple(path)),
                    f"an item index from 0 to {len(cur)} ({len(cur)} appends an item)",
                    got(part),
                )
            index = int(part)
            path.append(index)
            if index == len(cur):
                cur.append(value if last else {})
                created = created or fmt_path(tuple(path))
            elif last:
                cur[index] = value
            cur = cur[index]
        elif isinstance(cur, dict):
            path.append(part)
            if last:
                cur[part] = value
            else:
                if part not in cur:
                    cur[part] = [] if _is_index(parts[i + 1]) else {}
                    created = created or fmt_path(tuple(path))
                cur = cur[part]
        else:
            raise _error(
                source,
                text,
                fmt_path(tuple(path)),
                f"a table or array to set {key_text.strip()} in",
                got(cur),
            )
    return Applied(param=OVERRIDES, value=text, key=fmt_path(tuple(path)), created=created)


def _under(key: str, prefix: str) -> bool:
    return bool(prefix) and (
        key == prefix or key.startswith(prefix + ".") or key.startswith(prefix + "[")
    )


def attribute(err: ScenarioError, applied: Sequence[Applied]) -> Applied | None:
    """The (last) change that an error is about, if any."""
    keys = [k for k in (err.key, *err.related) if k]
    for a in reversed(applied):
        for k in keys:
            if _under(k, a.key) or _under(a.key, k) or (a.created and _under(k, a.created)):
                return a
    return None
