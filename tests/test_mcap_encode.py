"""The rows encoder of the MCAP log: each row's bytes are protobuf's own serialisation of the
message filled field by field, defaults, signs and long varints included."""

from __future__ import annotations

import math

import numpy as np
import pytest
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Log_pb2 import Log

from apf_mj.outputs.mcap_encode import encode_rows

_LONG = "c" * 200  # a submessage longer than 127 bytes: a two-byte length
_SPECIAL = [0.0, -0.0, math.nan, math.inf, -math.inf, 5e-324, 1.0, -2.5]


def _doubles(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random doubles, a third of them special (zeros of both signs, non-finite, subnormal)."""
    out = rng.normal(size=n) * 10.0 ** rng.integers(-8, 8, size=n)
    pick = rng.random(n) < 0.33
    out[pick] = rng.choice(_SPECIAL, size=int(pick.sum()))
    return out


def _filled(seconds: int, nanos: int, xyz: list[float], wxyz: list[float]) -> bytes:
    """The message of one row, filled as the log did before the rows encoder."""
    message = FrameTransforms()
    tf = message.transforms.add(parent_frame_id="world", child_frame_id="base_link")
    tf.timestamp.seconds, tf.timestamp.nanos = seconds, nanos
    tf.translation.x, tf.translation.y, tf.translation.z = xyz
    tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z = wxyz
    other = message.transforms.add(parent_frame_id="", child_frame_id=_LONG)
    other.timestamp.seconds = seconds
    other.rotation.w = 1.0
    other.translation.y = xyz[1]
    return message.SerializeToString()


def test_rows_are_protobufs_own_serialisation() -> None:
    rng = np.random.default_rng(7)
    n = 2000
    seconds = rng.choice([0, 1, 127, 128, 16383, 16384, 2**40, -1], size=n)
    nanos = rng.choice([0, 1, 20_000_000, 268_435_456, 999_999_999, -5], size=n)
    columns = [_doubles(rng, n) for _ in range(7)]
    stamp = {"seconds": seconds, "nanos": nanos}
    rows = encode_rows(FrameTransforms.DESCRIPTOR, {"transforms": [
        {"timestamp": stamp, "parent_frame_id": "world", "child_frame_id": "base_link",
         "translation": {"x": columns[0], "y": columns[1], "z": columns[2]},
         "rotation": {"w": columns[3], "x": columns[4], "y": columns[5], "z": columns[6]}},
        {"timestamp": {"seconds": seconds}, "parent_frame_id": "", "child_frame_id": _LONG,
         "translation": {"y": columns[1]}, "rotation": {"w": 1.0}},
    ]}, n)
    assert len(rows) == n
    for i, row in enumerate(rows):
        values = [float(c[i]) for c in columns]
        assert row == _filled(int(seconds[i]), int(nanos[i]), values[:3], values[3:]), i


def test_long_messages_strings_and_enums() -> None:
    n = 5
    text = "x" * 300  # a length that takes two varint bytes
    rows = encode_rows(Log.DESCRIPTOR, {"name": "apf", "message": text,
                                        "level": np.array([0, 1, 2, 3, 4])}, n)
    for i, row in enumerate(rows):
        assert row == Log(name="apf", message=text, level=i).SerializeToString()
    assert encode_rows(Log.DESCRIPTOR, {}, 3) == [b""] * 3


def test_unknown_fields_are_refused() -> None:
    with pytest.raises(KeyError, match="no fields"):
        encode_rows(Log.DESCRIPTOR, {"nope": 1.0}, 2)
