"""Protobuf messages of many rows at once: the wire bytes of one message per trace row, built
with numpy instead of a Python loop that fills and serialises a message per row.

A message's fields are given per row (a numpy column, or one value for every row) under the
names of its protobuf descriptor; :func:`encode_rows` lays out every row's encoding in a byte
matrix and keeps, per row, the bytes that ``SerializeToString`` writes (proto3: a scalar at its
default, all bits zero, is left out; a submessage given is always written, empty or not), in
field-number order, so that each row's bytes are those of the message filled field by field.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from google.protobuf.descriptor import Descriptor, FieldDescriptor

__all__ = ["encode_rows", "field_header"]

_VARINT_TYPES = frozenset({
    FieldDescriptor.TYPE_INT32, FieldDescriptor.TYPE_INT64, FieldDescriptor.TYPE_UINT32,
    FieldDescriptor.TYPE_UINT64, FieldDescriptor.TYPE_ENUM, FieldDescriptor.TYPE_BOOL,
})
_FIXED_TYPES = {FieldDescriptor.TYPE_DOUBLE: ("<f8", 1), FieldDescriptor.TYPE_FLOAT: ("<f4", 5)}


class _Bytes:
    """Per-row byte strings under construction: byte columns side by side, which of each row's
    bytes are kept (None: all of them) and how many that is per row."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.parts: list[tuple[np.ndarray, np.ndarray | None, np.ndarray | int]] = []

    def add(self, data: np.ndarray, keep: np.ndarray | None = None,
            size: np.ndarray | int | None = None) -> None:
        """Columns ``data`` of which each row keeps ``keep`` (``size`` bytes, counted if not
        given)."""
        if size is None:
            size = data.shape[1] if keep is None else keep.sum(axis=1)
        self.parts.append((data, keep, size))

    def extend(self, other: _Bytes) -> None:
        self.parts.extend(other.parts)

    def constant(self, data: bytes, present: np.ndarray | None = None) -> None:
        """The same bytes in every row (or in the ``present`` ones)."""
        if data:
            row = np.broadcast_to(np.frombuffer(data, dtype=np.uint8), (self.n, len(data)))
            if present is None:
                self.add(row, None, len(data))
            else:
                keep = np.broadcast_to(present[:, None], row.shape)
                self.add(row, keep, present * len(data))

    def lengths(self) -> np.ndarray:
        """The kept bytes per row."""
        total = np.zeros(self.n, dtype=np.int64)
        for _, _, size in self.parts:
            total += size
        return total

    def rows(self) -> list[bytes]:
        """Each row's kept bytes."""
        if not self.parts:
            return [b""] * self.n
        data = np.concatenate([d for d, _, _ in self.parts], axis=1)
        if all(k is None for _, k, _ in self.parts):
            flat = data.tobytes()
            width = data.shape[1]
            return [flat[i:i + width] for i in range(0, self.n * width, width)]
        keep = np.concatenate(
            [np.ones(d.shape, dtype=bool) if k is None else k for d, k, _ in self.parts], axis=1)
        flat = data[keep].tobytes()
        ends = np.cumsum(self.lengths()).tolist()
        return [flat[a:b] for a, b in zip([0, *ends[:-1]], ends, strict=True)]


def _varint(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The varint encodings of ``values`` (int64, negatives as their 64-bit two's complement)
    as bytes, a mask of the bytes each one takes, as wide as the longest, and their count."""
    u = np.asarray(values).astype(np.int64).view(np.uint64)
    width = 1
    while width < 10 and np.any(u >> np.uint64(7 * width)):
        width += 1
    shifts = np.arange(width, dtype=np.uint64) * np.uint64(7)
    groups = (u[:, None] >> shifts) & np.uint64(0x7F)
    size = np.ones(len(u), dtype=np.int64)
    for k in range(1, width):
        size += (u >> np.uint64(7 * k)) > 0
    keep = np.arange(width) < size[:, None]
    more = np.arange(width) < (size - 1)[:, None]
    data = (groups | (more.astype(np.uint64) << np.uint64(7))).astype(np.uint8)
    return data, keep, size


def _varint_of(value: int) -> bytes:
    """The varint encoding of one non-negative integer."""
    out = bytearray()
    while value > 0x7F:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def _key(number: int, wire: int) -> bytes:
    return _varint_of((number << 3) | wire)


def field_header(number: int, length: int) -> bytes:
    """The key and length that come before a length-delimited field (a string, a submessage)
    of ``length`` bytes."""
    key = (number << 3) | 2
    if key < 0x80 and length < 0x80:
        return bytes((key, length))
    return _varint_of(key) + _varint_of(length)


def _column(value: Any, n: int, dtype: str) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=dtype), (n,))


def _message(descriptor: Descriptor, values: Mapping[str, Any], n: int) -> _Bytes:
    """The encoding of one message per row, ``values`` its fields by name."""
    unknown = set(values) - set(descriptor.fields_by_name)
    if unknown:
        raise KeyError(f"{descriptor.full_name} has no fields {sorted(unknown)}")
    out = _Bytes(n)
    for field in sorted(descriptor.fields, key=lambda f: f.number):
        if field.name not in values:
            continue
        value = values[field.name]
        kind = field.type
        if kind == FieldDescriptor.TYPE_MESSAGE:
            for item in value if field.is_repeated else (value,):
                body = _message(field.message_type, item, n)
                out.constant(_key(field.number, 2))
                out.add(*_varint(body.lengths()))
                out.extend(body)
        elif field.is_repeated:
            raise TypeError(f"{descriptor.full_name}.{field.name}: repeated scalars")
        elif kind == FieldDescriptor.TYPE_STRING:
            text = str(value).encode()
            if text:
                out.constant(_key(field.number, 2) + _varint_of(len(text)) + text)
        elif kind in _FIXED_TYPES:
            dtype, wire = _FIXED_TYPES[kind]
            column = np.ascontiguousarray(_column(value, n, dtype))
            raw = column.view(np.uint8).reshape(n, -1)
            present = column.view(f"u{raw.shape[1]}") != 0  # all bits: -0.0 is written
            out.constant(_key(field.number, wire), present)
            out.add(raw, np.broadcast_to(present[:, None], raw.shape), present * raw.shape[1])
        elif kind in _VARINT_TYPES:
            column = _column(value, n, "int64")
            if kind == FieldDescriptor.TYPE_INT32 or kind == FieldDescriptor.TYPE_ENUM:
                column = column.astype(np.int32).astype(np.int64)
            present = column != 0
            data, keep, size = _varint(column)
            out.constant(_key(field.number, 0), present)
            out.add(data, keep & present[:, None], size * present)
        else:
            raise TypeError(f"{descriptor.full_name}.{field.name}: unsupported type {kind}")
    return out


def encode_rows(descriptor: Descriptor, values: Mapping[str, Any], n: int) -> list[bytes]:
    """The serialised message of ``descriptor`` for each of ``n`` rows.

    ``values`` maps field names to a column of ``n`` values or one value for all rows (a
    number or a string), to a mapping for a submessage, or to a sequence of mappings for a
    repeated submessage (as many entries in every row); a field left out is not written.
    """
    return _message(descriptor, values, n).rows()
