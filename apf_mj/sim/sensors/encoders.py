# cython: annotation_typing=False
"""Wheel encoders: integer counts in a signed register that wraps (XL430: 4096 per revolution;
a robot's motor gives its own, :attr:`apf_mj.sim.motors.Motor.counts_per_rev`).

Compiled by Cython where the extension is built (types in ``encoders.pxd``).
"""

from __future__ import annotations

import math

from cython.cimports.libc.math import floor

__all__ = ["COUNTS_PER_REV", "wrap_counts", "count_delta", "encoder_counts"]

#: Encoder resolution of the XL430 (counts per wheel revolution), the default.
COUNTS_PER_REV: int = 4096
_TWO_PI: float = 2.0 * math.pi


def wrap_counts(counts: int, bits: int) -> int:
    """Wrap an unbounded count into a signed register of ``bits`` bits (8 to 62)."""
    half = 1
    half <<= bits - 1  # 2 ** (bits - 1), in a 64-bit integer where compiled
    full = half << 1
    r = (counts + half) % full
    if r < 0:  # C's remainder keeps the dividend's sign; the register's does not
        r += full
    return r - half


def count_delta(new: int, old: int, bits: int) -> int:
    """Signed change from ``old`` to ``new`` register values, correct across wrap-around."""
    return wrap_counts(new - old, bits)


def encoder_counts(angle_rad: float, bits: int, offset_counts: int = 0,
                   counts_per_rev: int = COUNTS_PER_REV) -> int:
    """The register value of an encoder of ``counts_per_rev`` counts per revolution whose wheel
    has turned ``angle_rad`` since zero: the floor of the angle in counts (the last edge
    passed) plus the register's value at zero."""
    edges = int(floor(angle_rad * (counts_per_rev / _TWO_PI)))
    return wrap_counts(edges + offset_counts, bits)
