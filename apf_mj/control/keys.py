"""Declaring a key of a scenario table (or of a controller's parameters) with its constraints.

A key is a dataclass field whose metadata carries a :class:`KeySpec` (description and range);
:func:`key` declares one. The scenario parser reads the field's type annotation for the key's
type and the spec for its accepted values; a field declared without :func:`key` is accepted too
(any finite value of its annotated type).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["KeySpec", "key", "SPEC_METADATA", "key_spec"]

#: Key of the :class:`KeySpec` in a dataclass field's metadata.
SPEC_METADATA = "apf_mj.control.keys.spec"


@dataclass(frozen=True)
class KeySpec:
    """Constraints and description of one scenario key (kept in the field's metadata)."""

    doc: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[str, ...] = ()
    nonempty: bool = False
    min_items: int | None = None
    max_items: int | None = None
    unique: bool = False
    max_chars: int | None = None


def key(
    default: Any,
    doc: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple[str, ...] = (),
    nonempty: bool = False,
    min_items: int | None = None,
    max_items: int | None = None,
    unique: bool = False,
    max_chars: int | None = None,
) -> Any:
    """Declare a scenario key: a dataclass field carrying its description and constraints.

    The field's type annotation gives the key's type; ``gt``/``ge``/``lt``/``le`` bound numbers
    (and the items of number arrays, the coordinates of point arrays), ``choices`` lists accepted
    strings, ``min_items``/``max_items`` bound array lengths (an array with ``min_items`` is left
    out of :meth:`Scenario.to_dict` while empty, since it cannot be written empty), ``unique``
    forbids repeated array items, ``max_chars`` bounds a string's length (the scenario's own
    bound applies where it is not given).
    """
    spec = KeySpec(
        doc=doc,
        gt=gt,
        ge=ge,
        lt=lt,
        le=le,
        choices=choices,
        nonempty=nonempty,
        min_items=min_items,
        max_items=max_items,
        unique=unique,
        max_chars=max_chars,
    )
    return field(default=default, metadata={SPEC_METADATA: spec})


def key_spec(f: Any) -> KeySpec:
    """The :class:`KeySpec` of a dataclass field (a bare one for a field declared without
    :func:`key`, described by its name)."""
    spec = f.metadata.get(SPEC_METADATA)
    return spec if spec is not None else KeySpec(doc="")
